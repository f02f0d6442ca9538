"""Where airframes are found: the shipped package data, $SITL_PARAMS_DIR, a path, `inherit:`."""
import os
from pathlib import Path

import pytest

import sitl
from autopilot.params.store import load_schema
from sitl.airframe import AirframeError, airframe_path, available_airframes, load_airframe
from sitl.paths import AIRFRAMES_DIR, SCHEMA_DIR, airframe_dirs

SHIPPED = {"os4", "os4x", "biotetra", "biotetra_ideal", "biotetra_rtk"}


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def test_shipped_data_lives_inside_the_sitl_package():
    pkg = Path(sitl.__file__).parent
    assert AIRFRAMES_DIR == pkg / "params" / "airframes" and AIRFRAMES_DIR.is_dir()
    assert SCHEMA_DIR == pkg / "params" / "schema"
    assert SHIPPED <= set(available_airframes())
    assert "AHRS_EKF_TYPE" in load_schema()
    assert load_airframe("os4").source_path == str(AIRFRAMES_DIR / "os4.yaml")


def test_sitl_params_dir_adds_a_users_airframes_before_the_shipped(tmp_path, monkeypatch):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    _write(a / "mine.yaml", "inherit: os4\nmass_kg: 0.6\n")
    _write(b / "os4.yaml", "inherit: os4x\nname: os4\n")        # replaces the shipped os4
    monkeypatch.setenv("SITL_PARAMS_DIR", f"{a}{os.pathsep}{b}")
    assert airframe_dirs() == [a, b, AIRFRAMES_DIR]
    assert {"mine"} | SHIPPED <= set(available_airframes())
    mine = load_airframe("mine")
    assert mine.mass_kg == 0.6 and mine.source_path == str(a / "mine.yaml")
    # b/os4.yaml inherits os4x (shipped); the name os4 now means b's file
    assert airframe_path("os4") == b / "os4.yaml"
    assert load_airframe("os4").rotors == load_airframe("os4x").rotors
    assert load_airframe("os4").rotors != load_airframe(str(AIRFRAMES_DIR / "os4.yaml")).rotors


def test_a_path_to_a_yaml_file_inherits_from_its_neighbour_then_the_shipped(tmp_path, monkeypatch):
    monkeypatch.delenv("SITL_PARAMS_DIR", raising=False)
    monkeypatch.chdir(tmp_path.parent)               # relative lookups do not depend on the cwd
    _write(tmp_path / "base.yaml", "inherit: os4\nmass_kg: 0.7\n")
    child = _write(tmp_path / "child.yaml", "inherit: base\ndescription: a child\n")
    af = load_airframe(str(child))
    assert af.mass_kg == 0.7 and af.description == "a child"
    assert af.inertia_kg_m2 == load_airframe("os4").inertia_kg_m2
    rel = _write(tmp_path / "rel.yaml", "inherit: base.yaml\n")       # a relative file name
    assert load_airframe(str(rel)).mass_kg == 0.7


def test_unknown_airframe_lists_what_exists_and_where_it_looked(tmp_path, monkeypatch):
    monkeypatch.setenv("SITL_PARAMS_DIR", str(tmp_path))
    with pytest.raises(AirframeError) as e:
        load_airframe("nope")
    msg = str(e.value)
    assert "unknown airframe 'nope'" in msg and "os4x" in msg
    assert str(tmp_path) in msg and str(AIRFRAMES_DIR) in msg and "\n" not in msg
    with pytest.raises(AirframeError, match="airframe file not found: .*missing.yaml"):
        load_airframe(str(tmp_path / "missing.yaml"))
