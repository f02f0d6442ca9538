"""MAVProxy's `signing setup PASSPHRASE` against our vehicle (issue #15 item 5): the key it sends
(SHA-256 of the passphrase) is taken and stored for the link, and MAVProxy's signed commands and
parameter writes are then accepted (while unsigned ones are dropped: tests/protocol/
test_signing_matrix.py). In-process GcsService (no physics needed), MAVProxy as a subprocess."""
from __future__ import annotations

import hashlib
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from gcs_harness import Harness

from autopilot.mavlink import signing

MAVPROXY = shutil.which("mavproxy.py") or str(Path(sys.executable).with_name("mavproxy.py"))
PASS = "harden2-signing"


def _until(cond, timeout, what, log):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return
        time.sleep(0.05)
    raise AssertionError(f"{what} within {timeout} s; MAVProxy said:\n"
                         + log.read_text(errors="replace")[-2000:])


@pytest.mark.skipif(not Path(MAVPROXY).exists(), reason="MAVProxy not installed")
def test_mavproxy_signing_setup(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    h.gcs.signing_store = signing.SigningStore(tmp_path)
    log = tmp_path / "mavproxy.log"
    out = open(log, "w")
    mp = subprocess.Popen([sys.executable, MAVPROXY, "--master", f"udpout:127.0.0.1:{h.port()}",
                           "--target-system", "1", "--nowait", "--state-basedir",
                           str(tmp_path / "mp")], cwd=tmp_path, stdout=out,
                          stderr=subprocess.STDOUT, stdin=subprocess.PIPE, text=True,
                          start_new_session=True, env={**os.environ, "MAVLINK20": "1"})
    try:
        def say(cmd):
            mp.stdin.write(cmd + "\n")
            mp.stdin.flush()
        _until(lambda: "Detected vehicle 1:1" in log.read_text(errors="replace"), 20,
               "MAVProxy connected", log)
        say(f"signing setup {PASS}")
        key = hashlib.sha256(PASS.encode()).digest()
        _until(lambda: h.gcs.links[0].signing_key == key, 10, "the key taken", log)
        assert signing.SigningStore(tmp_path).get(h.gcs.links[0].url) == key     # persisted
        say("param set SIM_WIND_SPD 2.5")
        _until(lambda: h.params.get("SIM_WIND_SPD") == 2.5, 10, "a signed PARAM_SET", log)
        say("arm throttle")
        _until(lambda: h.vehicle.called("arm"), 10, "a signed ARM", log)
    finally:
        try:
            os.killpg(mp.pid, signal.SIGTERM)
            mp.wait(5)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            os.killpg(mp.pid, signal.SIGKILL)
        out.close()
        h.stop()
