"""Parameter store: schema validity, validated writes, atomic persistence."""
import math

import pytest

from autopilot.params.store import ParamStore, load_schema


def test_schema_is_complete_and_valid():
    metas = load_schema()
    assert len(metas) > 40
    for m in metas.values():
        assert len(m.name) <= 16 and m.description and m.min <= m.default <= m.max


def test_bad_values_are_rejected_and_leave_the_value(tmp_path):
    s = ParamStore(load_schema(), storage_path=tmp_path / "params.parm")
    before = s["ANGLE_MAX"]
    for bad in (math.nan, math.inf, 1e9, "abc", 1234.5):
        ok, why = s.set("ANGLE_MAX", bad)
        assert not ok and why
        assert s["ANGLE_MAX"] == before
    assert s.set("NO_SUCH_PARAM", 1)[0] is False


def test_values_persist_atomically(tmp_path):
    path = tmp_path / "params.parm"
    s = ParamStore(load_schema(), storage_path=path)
    assert s.set("WPNAV_SPEED", 800.0) == (True, "")
    assert "WPNAV_SPEED 800.0" in path.read_text()
    assert not list(tmp_path.glob(".params.parm.*"))        # no temp file left behind
    s2 = ParamStore(load_schema(), storage_path=path)
    assert s2["WPNAV_SPEED"] == 800.0


def test_corrupt_storage_never_crashes(tmp_path):
    path = tmp_path / "params.parm"
    path.write_text("WPNAV_SPEED nan\nANGLE_MAX 99999999\ngarbage\nRTL_ALT 2000\n")
    s = ParamStore(load_schema(), storage_path=path)
    assert s["RTL_ALT"] == 2000 and s["WPNAV_SPEED"] == s.default("WPNAV_SPEED")
    assert len(s.load_warnings) == 3


def test_airframe_override_out_of_range_is_an_error():
    with pytest.raises(ValueError):
        ParamStore(load_schema(), {"ANGLE_MAX": 1})
