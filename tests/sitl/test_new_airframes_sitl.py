"""Issue #9's acceptance flights for the airframes added with YAML only (hexa, octox, tri):
gcs_scripts/takeoff_land.py over MAVLink against `sitl --airframe NAME --speedup 0`, on the
vehicle's default estimator (the EKF), within the foundation's 0.2 m hover tolerance (the same
arguments as the os4 acceptance flight in test_takeoff_land_script.py)."""
import re
import subprocess
import sys

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


@pytest.mark.parametrize("airframe", ["hexa", "octox", "tri"])
def test_takeoff_hover_fly_land_ekf(tmp_path, airframe):
    s = Sitl(tmp_path, airframe=airframe, speedup=0)
    try:
        r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / "takeoff_land.py"),
                            "--connect", f"udpin:127.0.0.1:{s.gcs_port}", "--alt", "10",
                            "--hold", "10", "--distance", "50", "--tolerance", "0.2",
                            "--estimator", "vehicle"],
                           capture_output=True, text=True, timeout=240)
        print(r.stdout)
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert "PASS: hover error" in r.stdout
        assert "landed and disarmed" in r.stdout
        m = re.search(r"hover error ([0-9.]+) m", r.stdout)
        assert m and float(m.group(1)) <= 0.2, r.stdout
    finally:
        assert s.stop() == 0
