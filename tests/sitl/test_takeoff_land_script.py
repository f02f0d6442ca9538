"""The acceptance flight: gcs_scripts/takeoff_land.py against `sitl`, at --speedup 0 and 1, on the
vehicle's default estimator (the EKF)."""
import subprocess
import sys

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


@pytest.mark.parametrize("speedup,estimator,tolerance", [
    # the foundation's acceptance, 0.2 m, on truth and on the default EKF. EKF: the estimate
    # moves with each 5 Hz GPS correction and the controller follows; measured 0.127-0.130 m
    # (8 runs). Truth: 0.025-0.028 m. The error is taken from the vehicle's take-off point
    # (its POSITION_TARGET_LOCAL_NED); from the last LOCAL_POSITION_NED before NAV_TAKEOFF it
    # was 0.23 m in some runs, the EKF estimate moving a decimetre at ~1 s after boot
    (0, "truth", "0.2"), (1, "truth", "0.2"), (0, "vehicle", "0.2"), (1, "vehicle", "0.2")])
def test_takeoff_hover_fly_land(tmp_path, speedup, estimator, tolerance):
    s = Sitl(tmp_path, speedup=speedup)
    try:
        r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / "takeoff_land.py"),
                            "--connect", f"udpin:127.0.0.1:{s.gcs_port}", "--alt", "10",
                            "--hold", "10", "--distance", "50", "--tolerance", tolerance,
                            "--estimator", estimator],
                           capture_output=True, text=True, timeout=240)
        print(r.stdout)
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert "PASS: hover error" in r.stdout
        assert "landed and disarmed" in r.stdout
    finally:
        assert s.stop() == 0


def test_twice_then_a_mission_on_one_sitl(tmp_path):
    """Issue #17, the README's commands one after another on one sitl (takeoff_land.py twice,
    then mission.py with the example plan that has fence and rally items). Item 1: after a run lands, the vehicle is in LAND, where the pre-arm checks fail
    ("Mode not armable"); the next run (takeoff_land, then mission.py) switches to GUIDED first
    and flies again on the same sitl."""
    s = Sitl(tmp_path, speedup=0)
    url = f"udpin:127.0.0.1:{s.gcs_port}"
    runs = [("takeoff_land", "--connect", url, "--alt", "5", "--hold", "3", "--distance", "5")] * 2
    runs.append(("mission", str(REPO / "gcs_scripts" / "examples" / "square_fence_rally.plan"),
                 "--connect", url))
    try:
        for k, (name, *args) in enumerate(runs, 1):
            r = subprocess.run([sys.executable, "-m", f"gcs_scripts.{name}", *args],
                               capture_output=True, text=True, timeout=240, cwd=REPO)
            print(f"run {k} ({name}):", r.stdout)
            assert r.returncode == 0, f"run {k}: " + r.stdout + r.stderr + s.output()
            if name == "takeoff_land":
                assert "PASS: hover error" in r.stdout
                assert "landed and disarmed" in r.stdout
            else:
                assert "PASS: mission complete, landed and disarmed" in r.stdout
                assert "uploaded 5 fence items" in r.stdout         # the example's fence
                assert "uploaded 1 rally items" in r.stdout         # and rally point
    finally:
        assert s.stop() == 0
