"""gcs_scripts/params.py against the harness: get, set (accepted / rejected), export, import."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from autopilot.params import files

ROOT = Path(__file__).resolve().parents[2]


def run(harness, *args):
    r = subprocess.run([sys.executable, str(ROOT / "gcs_scripts" / "params.py"),
                        "--connect", f"udpout:127.0.0.1:{harness.port()}", "--timeout", "5",
                        *args], capture_output=True, text=True, timeout=60)
    return r.returncode, r.stdout + r.stderr


def test_cli_get_set_export_import(harness, tmp_path):
    p = harness.params
    rc, out = run(harness, "get", "WPNAV_SPEED", "RTL_ALT")
    assert rc == 0 and "WPNAV_SPEED = 500 (REAL32, index " in out and "RTL_ALT = " in out
    assert "type 9" not in out
    rc, out = run(harness, "get", "WPNAV_SPEED", "NO_SUCH_PARAM")
    assert rc == 1 and "WPNAV_SPEED = 500" in out and "NO_SUCH_PARAM: unknown" in out
    rc, out = run(harness, "set", "WPNAV_SPEED", "725")
    assert rc == 0 and "WPNAV_SPEED = 725 (REAL32, index " in out and p.get("WPNAV_SPEED") == 725
    rc, out = run(harness, "set", "ANGLE_MAX", "99999")
    assert rc == 1 and "out of range" in out and p.get("ANGLE_MAX") == 3000
    rc, out = run(harness, "set", "NO_SUCH_PARAM", "1")
    assert rc == 1
    for fmt, name in (("mavproxy", "x.parm"), ("qgc", "x.params")):
        rc, out = run(harness, "export", str(tmp_path / name), "--format", fmt)
        assert rc == 0 and f"Received {len(p)}/{len(p)}" in out, out
        pf = files.read_file(tmp_path / name)
        assert pf.format == fmt and not pf.errors and len(pf.values) == len(p)
        assert pf.values["WPNAV_SPEED"] == 725
    (tmp_path / "in.parm").write_text("WPNAV_SPEED 640\nRTL_ALT 2500\nANGLE_MAX 1\ngarbage\n")
    rc, out = run(harness, "import", str(tmp_path / "in.parm"))
    assert rc == 1 and "ANGLE_MAX: FAILED" in out and "Set 2/3" in out
    assert p.get("WPNAV_SPEED") == 640 and p.get("RTL_ALT") == 2500
    rc, out = run(harness, "import", str(tmp_path / "x.params"))       # the QGC export
    assert rc == 0 and p.get("WPNAV_SPEED") == 725
