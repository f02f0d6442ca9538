"""gcs_scripts/mission.py flies a QGroundControl .plan and a QGC WPL 110 file against `sitl`."""
import subprocess
import sys

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


@pytest.mark.parametrize("plan", ["square.plan", "triangle.waypoints"])
def test_mission_script_flies_the_plan(tmp_path, plan):
    s = Sitl(tmp_path, speedup=0)
    try:
        r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / "mission.py"),
                            str(REPO / "gcs_scripts" / "examples" / plan),
                            "--connect", f"udpin:127.0.0.1:{s.gcs_port}"],
                           capture_output=True, text=True, timeout=240)
        print(r.stdout)
        assert r.returncode == 0, r.stdout + r.stderr
        assert "download matches" in r.stdout
        assert "PASS: mission complete, landed and disarmed" in r.stdout
        n = 6 if plan.endswith(".plan") else 5
        for seq in range(1, n):
            assert f"reached item {seq}" in r.stdout
    finally:
        assert s.stop() == 0


def test_plan_file_parsers(tmp_path):
    from gcs_scripts.plan_files import PlanFileError, read_any, read_wpl, write_wpl
    items = read_any(REPO / "gcs_scripts" / "examples" / "triangle.waypoints")[0]
    assert [i.command for i in items] == [16, 22, 16, 16, 21]
    assert read_wpl(write_wpl(items)) == items
    plans = read_any(REPO / "gcs_scripts" / "examples" / "square.plan")
    assert [i.command for i in plans[0]] == [16, 22, 16, 16, 16, 20]
    for bad in ("", "QGC WPL 110\n1 2 3\n", '{"fileType": "Plan", "mission": {"items": '
                '[{"type": "ComplexItem"}]}}', "{oops"):
        p = tmp_path / "bad.plan"
        p.write_text(bad)
        with pytest.raises(PlanFileError):
            read_any(p)
