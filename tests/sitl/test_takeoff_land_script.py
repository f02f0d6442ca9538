"""The acceptance flight: gcs_scripts/takeoff_land.py against `sitl`, at --speedup 0 and 1, on the
vehicle's default estimator (the EKF)."""
import subprocess
import sys

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


@pytest.mark.parametrize("speedup,estimator,tolerance", [
    (0, "truth", "0.2"), (1, "truth", "0.2"),      # the foundation's acceptance: 0.2 m on truth
    # the default EKF: the estimate moves with each 5 Hz GPS correction and the controller
    # follows; measured 0.23 m max over the 10 s hover at --speedup 0 (0.125 m in another run)
    (0, "vehicle", "0.3"), (1, "vehicle", "0.3")])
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
