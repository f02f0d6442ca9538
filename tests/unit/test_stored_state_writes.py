"""A write that fails leaves memory and file as they were (params, missions)."""
from __future__ import annotations

import pytest

from autopilot.mission.items import MissionItem
from autopilot.mission.store import MissionStore
from autopilot.params import store as store_mod
from autopilot.params.store import ParamStore, load_schema


def _fail(*_a, **_k):
    raise OSError(28, "No space left on device")


def test_param_set_whose_save_fails_keeps_the_old_value(tmp_path, monkeypatch):
    p = ParamStore(load_schema(), storage_path=tmp_path / "params.parm")
    assert p.set("WPNAV_SPEED", 750.0) == (True, "")
    before = (tmp_path / "params.parm").read_bytes()
    heard = []
    p.on_change(lambda n, v: heard.append(n))
    monkeypatch.setattr(store_mod, "atomic_write_text", _fail)
    with pytest.raises(OSError):
        p.set("WPNAV_SPEED", 900.0)
    assert p.get("WPNAV_SPEED") == 750.0 and heard == []
    assert (tmp_path / "params.parm").read_bytes() == before


def _wp(seq, z=10.0):
    return MissionItem(seq, 6, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, -353632620, 1491652370, z, 0)


def test_mission_replace_whose_save_fails_keeps_the_old_plan(tmp_path, monkeypatch):
    import autopilot.mission.store as ms
    st = MissionStore(tmp_path)
    old_id = st.replace(0, [_wp(0), _wp(1)])
    before = (tmp_path / "mission.json").read_bytes()
    monkeypatch.setattr(ms, "atomic_write_text", _fail)
    with pytest.raises(OSError):
        st.replace(0, [_wp(0, 20.0)])
    assert st.count(0) == 2 and st.plan_id(0) == old_id
    assert (tmp_path / "mission.json").read_bytes() == before
    assert MissionStore(tmp_path).items(0) == st.items(0)


def test_subnormal_value_refused_not_cast_to_zero():
    import struct
    p = ParamStore(load_schema())
    p.set("FENCE_ENABLE", 1)
    bytewise_one = struct.unpack("<f", struct.pack("<i", 1))[0]         # 1.4e-45
    ok, why = p.set("FENCE_ENABLE", bytewise_one)
    assert not ok and "subnormal" in why and p.get("FENCE_ENABLE") == 1
    assert p.set("FENCE_ENABLE", 0.0) == (True, "")                      # a real zero is fine
