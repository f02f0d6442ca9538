"""End to end: MAVProxy against a real `sitl` downloads all parameters by FTP (param.pck)."""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from autopilot.params.store import ParamStore, load_schema
from sitl.testing import SitlProcess

MAVPROXY = shutil.which("mavproxy.py") or str(Path(sys.executable).with_name("mavproxy.py"))


def _stop(proc):
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(3)
            return
        except subprocess.TimeoutExpired:
            continue


@pytest.mark.skipif(not Path(MAVPROXY).exists(), reason="MAVProxy not installed")
def test_mavproxy_receives_all_parameters_by_ftp(tmp_path):
    n = len(ParamStore(load_schema()))
    sitl = SitlProcess(tmp_path, speedup=1)
    port = sitl.gcs_port
    log = tmp_path / "mavproxy.log"
    with open(log, "w") as out:
        mp = subprocess.Popen([sys.executable, MAVPROXY, "--master", f"udpin:127.0.0.1:{port}",
                               "--nowait", "--non-interactive", "--state-basedir",
                               str(tmp_path / "mp")], cwd=tmp_path, stdout=out,
                              stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                              start_new_session=True)
    try:
        deadline = time.monotonic() + 40
        text = ""
        while time.monotonic() < deadline:
            text = log.read_text(errors="replace")
            if "parameters (ftp)" in text or "Received" in text and "parameters" in text:
                break
            time.sleep(0.2)
        m = re.search(r"Received (\d+) parameters( \(ftp\))?", text)
        assert m is not None, text[-2000:]
        assert int(m.group(1)) == n and m.group(2), text[-2000:]
    finally:
        _stop(mp)
        sitl.stop()
