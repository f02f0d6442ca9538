"""A user's own airframe file flies: by name from $SITL_PARAMS_DIR, or as --airframe PATH.yaml."""
import pytest

pytestmark = pytest.mark.sitl

HEAVY = "inherit: os4\nname: heavy\ndescription: os4 with a 10% heavier battery\nmass_kg: {mass}\n"


def test_airframe_by_name_from_sitl_params_dir(tmp_path, monkeypatch, sitl_factory):
    mine = tmp_path / "airframes"
    mine.mkdir()
    (mine / "heavy.yaml").write_text(HEAVY.format(mass=0.2585))
    monkeypatch.setenv("SITL_PARAMS_DIR", str(mine))          # inherited by sitl and its children
    s, g = sitl_factory(airframe="heavy")
    assert "sitl: heavy (os4 with a 10% heavier battery)" in s.output()
    g.takeoff(2.0)


def test_airframe_as_a_path_inheriting_its_neighbour(tmp_path, monkeypatch, sitl_factory):
    monkeypatch.delenv("SITL_PARAMS_DIR", raising=False)
    (tmp_path / "heavy.yaml").write_text(HEAVY.format(mass=0.2585))
    child = tmp_path / "heavier.yaml"
    child.write_text("inherit: heavy\nname: heavier\nmass_kg: 0.26\n")
    s, g = sitl_factory(airframe=str(child))
    assert "sitl: heavier (os4 with a 10% heavier battery)" in s.output()
    g.takeoff(2.0)
