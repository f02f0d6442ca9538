"""Shared helpers for the real-client tests: a `sitl` subprocess with several MAVLink links
(sitl.testing.SitlProcess), a passive pymavlink observer (the ground-station client,
gcs_scripts.client.Vehicle, on its own link: sim time, ground truth from the vehicle's own
telemetry), waits with both a sim-time and a wall-time limit, and a MAVProxy subprocess driven
through its stdin."""
from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from gcs_scripts.client import M, Vehicle, WaitTimeout
from sitl.testing import REPO, SitlProcess, free_udp_port

Sitl = SitlProcess

__all__ = ["M", "MavProxy", "REPO", "Sitl", "free_udp_port", "horiz_dist_m",
           "mavproxy_script", "observer", "offset_latlon", "wait_for"]


def observer(port: int) -> Vehicle:
    """A passive station on its own link (never sends unless asked): the client, listening."""
    return Vehicle(f"udpin:127.0.0.1:{port}", source_system=251, source_component=191,
                   diagnose=True)


def wait_for(cond, what: str, obs: Vehicle | None = None, sim_s: float = 60.0,
             wall_s: float = 60.0, poll: float = 0.05, diag=None):
    """Poll `cond()` until true; fail after `sim_s` of simulated time (needs `obs`) or `wall_s`
    of wall time, whichever comes first. Exceptions from `cond` count as "not yet"."""
    if obs is not None:
        try:
            return obs.wait(cond, what=what, sim_s=sim_s, wall_s=wall_s, poll=poll, diag=diag)
        except WaitTimeout as exc:
            raise AssertionError(f"timed out waiting for {exc}") from exc
    w0 = time.monotonic()
    last_exc = None
    while True:
        time.sleep(poll)
        try:
            v = cond()
            if v:
                return v
        except (KeyError, AttributeError, TypeError, ValueError) as e:
            last_exc = e
        if time.monotonic() - w0 > wall_s:
            extra = f"; last error {last_exc!r}" if last_exc else ""
            if diag is not None:
                extra += f"; {diag()}"
            raise AssertionError(f"timed out waiting for {what}{extra}")


def offset_latlon(lat: float, lon: float, north_m: float, east_m: float) -> tuple[float, float]:
    """Flat-earth offset, good to millimetres over tens of metres."""
    r = 6378137.0
    return (lat + math.degrees(north_m / r),
            lon + math.degrees(east_m / (r * math.cos(math.radians(lat)))))


def horiz_dist_m(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    r = 6378137.0
    dn = math.radians(lat2 - lat1) * r
    de = math.radians(lon2 - lon1) * r * math.cos(math.radians(lat1))
    return math.hypot(dn, de)


# ---------------------------------------------------------------------------------------------
# MAVProxy
# ---------------------------------------------------------------------------------------------

def mavproxy_script() -> Path:
    """mavproxy.py installed next to the interpreter running the tests."""
    p = Path(sys.executable).parent / "mavproxy.py"
    if not p.exists():
        import shutil
        found = shutil.which("mavproxy.py")
        if not found:
            raise FileNotFoundError("mavproxy.py not found next to sys.executable or on PATH")
        p = Path(found)
    return p


_PROMPT = re.compile(r"^(?:[A-Z_0-9()]+> )+")


class MavProxy:
    """MAVProxy as a subprocess in its own process group, fed commands on stdin (interactive
    mode reads typed commands from a pipe), its output collected by a reader thread."""

    def __init__(self, cwd: Path, master_port: int, extra=()):
        cmd = [sys.executable, str(mavproxy_script()), "--master", f"udpin:127.0.0.1:{master_port}",
               "--nowait", *extra]
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, cwd=cwd, env=env, text=True,
                                     bufsize=1, start_new_session=True)
        self.pgid = self.proc.pid            # start_new_session: pid == pgid
        self.lines: list[str] = []
        self._lock = threading.Lock()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            line = _PROMPT.sub("", line.rstrip("\n"))
            with self._lock:
                self.lines.append(line)

    def mark(self) -> int:
        with self._lock:
            return len(self.lines)

    def output(self, since: int = 0) -> str:
        with self._lock:
            return "\n".join(self.lines[since:])

    def send(self, command: str) -> int:
        """Type a command; returns the output mark from before it, for `expect(since=...)`."""
        mark = self.mark()
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()
        return mark

    def expect(self, pattern: str, since: int = 0, timeout: float = 20.0,
               obs: Vehicle | None = None) -> re.Match:
        rx = re.compile(pattern, re.MULTILINE)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            m = rx.search(self.output(since))
            if m:
                return m
            if self.proc.poll() is not None:
                break
            if obs is not None:
                obs.pump(0.05)
            else:
                time.sleep(0.05)
        raise AssertionError(f"MAVProxy output never matched {pattern!r}; output since mark:\n"
                             f"{self.output(since)[-3000:]}")

    def close(self, timeout: float = 5.0) -> None:
        """End the whole process group: MAVProxy forks helpers and ignores SIGTERM."""
        if self.proc.poll() is None:
            try:
                self.proc.stdin.write("exit\n")
                self.proc.stdin.flush()
            except (BrokenPipeError, ValueError, OSError):
                pass
        for sig, wait in ((signal.SIGTERM, 1.0), (signal.SIGKILL, timeout)):
            try:
                os.killpg(self.pgid, sig)
            except ProcessLookupError:
                break
            t0 = time.monotonic()
            while time.monotonic() - t0 < wait:
                self.proc.poll()                 # reap our child, else its zombie stays in the group
                try:
                    os.killpg(self.pgid, 0)
                except ProcessLookupError:
                    break
                time.sleep(0.05)
        try:
            self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            pass
        try:
            self.proc.stdin.close()
        except (BrokenPipeError, OSError):
            pass

    def group_alive(self) -> bool:
        self.proc.poll()
        try:
            os.killpg(self.pgid, 0)
        except ProcessLookupError:
            return False
        return True
