"""The acceptance flight: gcs_scripts/takeoff_land.py against `sitl`, at --speedup 0 and 1."""
import subprocess
import sys

import pytest

from tests.sitl.conftest import REPO, Sitl

pytestmark = pytest.mark.sitl


@pytest.mark.parametrize("speedup", [0, 1])
def test_takeoff_hover_fly_land(tmp_path, speedup):
    s = Sitl(tmp_path, speedup=speedup)
    try:
        r = subprocess.run([sys.executable, str(REPO / "gcs_scripts" / "takeoff_land.py"),
                            "--connect", f"udpin:127.0.0.1:{s.gcs_port}", "--alt", "10",
                            "--hold", "10", "--distance", "50", "--tolerance", "0.2",
                            "--estimator", "truth"],
                           capture_output=True, text=True, timeout=240)
        print(r.stdout)
        assert r.returncode == 0, r.stdout + r.stderr + s.output()
        assert "PASS: hover error" in r.stdout
        assert "landed and disarmed" in r.stdout
    finally:
        assert s.stop() == 0
