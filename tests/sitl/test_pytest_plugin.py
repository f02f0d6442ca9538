"""The pytest plugin as a user meets it: a test file of their own, run by pytest with the plugin
(`-p sitl.pytest_plugin`, what the `pytest11` entry point does for an installed pysitl): the
marker configures the vehicle, a script under test flies on the second link, and a failing test's
report carries the vehicle's output and logs (copied with --sitl-log-dir)."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest

from sitl.testing import REPO

USER_TESTS = '''
import subprocess, sys
import pytest

@pytest.mark.sitl_vehicle(params={"WPNAV_SPEED": 321}, seed=5)
def test_marker_params_and_a_script_on_the_second_link(sitl_vehicle):
    assert sitl_vehicle.read_param("WPNAV_SPEED") == 321
    r = subprocess.run([sys.executable, "-m", "gcs_scripts.takeoff_land", "--connect",
                        sitl_vehicle.sitl.url(1), "--alt", "2", "--hold", "1",
                        "--distance", "1", "--tolerance", "0.5", "--json-out", "fig.json"],
                       capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stdout
    import json
    assert json.load(open("fig.json"))["landed"] is True

def test_fails_on_purpose(sitl_vehicle):
    sitl_vehicle.pump(0.5)
    assert sitl_vehicle.armed(), "the vehicle is not armed (this test fails on purpose)"
'''


@pytest.mark.sitl
def test_user_test_file_with_the_plugin(tmp_path):
    (tmp_path / "test_mine.py").write_text(USER_TESTS)
    logs = tmp_path / "artifacts"
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "pytest", "-p", "sitl.pytest_plugin", "-q",
                        "-p", "no:cacheprovider", f"--sitl-log-dir={logs}", "test_mine.py"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=400, env=env)
    out = r.stdout + r.stderr
    assert "1 failed, 1 passed" in out, out
    # the failing test's report: STATUSTEXTs, launcher output, log listing
    assert "this test fails on purpose" in out
    assert "launcher output" in out and "sitl: os4" in out, out
    assert ".flight" in out and ".tlog" in out, out
    # copied for CI artifacts, for the failing test only
    copied = list(logs.rglob("*.flight"))
    assert len(copied) == 1 and "test_fails_on_purpose" in str(copied[0]), copied
    assert list(logs.rglob("sitl.log"))
