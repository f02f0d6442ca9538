"""`sitl --log-level` reaches both processes."""
import subprocess
from pathlib import Path

import pytest

pytestmark = pytest.mark.sitl


def _child_args(pid: int) -> list[list[str]]:
    kids = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout.split()
    return [Path(f"/proc/{k}/cmdline").read_bytes().decode().split("\0") for k in kids]


def test_log_level_is_passed_to_both_children(sitl_factory):
    s, g = sitl_factory(speedup=1, extra=("--log-level", "warning"))
    kids = _child_args(s.proc.pid)
    assert sorted(a[2] for a in kids) == ["autopilot.cli", "simbridge.cli"]
    for a in kids:
        i = a.index("--log-level")
        assert a[i + 1] == "warning"
    out = s.output()
    assert s.stop() == 0
    assert "listening on" not in out                 # simbridge's INFO line is held back


def test_default_log_level_shows_info(sitl_factory):
    s, g = sitl_factory(speedup=1)
    out = s.output()
    assert s.stop() == 0
    assert "simbridge: os4 listening on udp 127.0.0.1:" in out
