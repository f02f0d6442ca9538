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


def test_twice_on_one_sitl(tmp_path):
    """Issue #17 item 1: after the first run lands, the vehicle is in LAND (pre-arm fails there:
    "Mode not armable"); the second run switches to GUIDED first and flies again."""
    s = Sitl(tmp_path, speedup=0)
    try:
        for run in (1, 2):
            r = subprocess.run([sys.executable, "-m", "gcs_scripts.takeoff_land",
                                "--connect", f"udpin:127.0.0.1:{s.gcs_port}", "--alt", "5",
                                "--hold", "3", "--distance", "5"],
                               capture_output=True, text=True, timeout=240, cwd=REPO)
            print(f"run {run}:", r.stdout)
            assert r.returncode == 0, f"run {run}: " + r.stdout + r.stderr + s.output()
            assert "PASS: hover error" in r.stdout
            assert "landed and disarmed" in r.stdout
    finally:
        assert s.stop() == 0
