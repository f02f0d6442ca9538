"""Shared helpers for the real-client tests: a `sitl` subprocess with several MAVLink links, a
passive pymavlink observer (sim time, ground truth from the vehicle's own telemetry), waits with
both a sim-time and a wall-time limit, and a MAVProxy subprocess driven through its stdin."""
from __future__ import annotations

import itertools
import math
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
M = mavutil.mavlink

# Instances 60..99 are reserved for this folder (tests/sitl uses 11..50). Start at a pid-dependent
# offset so two concurrent runs of this suite are unlikely to pick the same one, and skip any
# instance whose physics port (9002 + 10 N) is taken.
_instances = itertools.cycle(range(60, 100))
for _ in range(os.getpid() % 40):
    next(_instances)


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _udp_port_free(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return False
    return True


def next_instance() -> int:
    for _ in range(40):
        n = next(_instances)
        if _udp_port_free(9002 + 10 * n):
            return n
    raise RuntimeError("no free sitl instance in 60..99")


class Sitl:
    """A running `sitl` launcher with one `udpout` link per port in `ports`."""

    def __init__(self, tmp: Path, ports: list[int], speedup: float = 0, extra=()):
        self.instance = next_instance()
        self.sysid = 1 + self.instance
        self.state_dir = tmp / f"state-{self.instance}"
        cmd = [sys.executable, "-m", "sitl.launcher", "--speedup", str(speedup),
               "--instance", str(self.instance), "--state-dir", str(self.state_dir)]
        for p in ports:
            cmd += ["--mavlink", f"udpout:127.0.0.1:{p}"]
        cmd += list(extra)
        self.out_path = tmp / f"sitl-{self.instance}.log"
        self._out = open(self.out_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT, cwd=REPO)

    def output(self) -> str:
        self._out.flush()
        return self.out_path.read_text()

    def stop(self, timeout: float = 15.0) -> int:
        """SIGTERM, wait, return the exit code (kill and fail if it does not stop)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
                raise AssertionError("sitl did not stop within the timeout after SIGTERM")
        if not self._out.closed:
            self._out.close()
        return self.proc.returncode


class Observer:
    """A passive pymavlink station on its own link: never sends unless asked. Tracks sim time
    (time_boot_ms), the last message of each type and every STATUSTEXT."""

    def __init__(self, port: int):
        self.m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=251,
                                            source_component=191)
        self.sysid: int | None = None
        self.last: dict[str, object] = {}
        self.t_sim = 0.0
        self.texts: list[str] = []
        self.params: dict[str, float] = {}     # every PARAM_VALUE seen, by name

    def connect(self, timeout: float = 30.0, sitl: Sitl | None = None) -> None:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if sitl is not None and sitl.proc.poll() is not None:
                raise AssertionError(f"sitl exited early:\n{sitl.output()[-2000:]}")
            hb = self.m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None and hb.get_srcComponent() == 1:
                self.sysid = hb.get_srcSystem()
                self._note(hb)
                return
        raise AssertionError("observer: no heartbeat from sitl")

    def _note(self, msg) -> None:
        t = msg.get_type()
        if t == "BAD_DATA" or msg.get_srcSystem() != self.sysid:
            return
        self.last[t] = msg
        if hasattr(msg, "time_boot_ms"):
            self.t_sim = max(self.t_sim, msg.time_boot_ms / 1000.0)
        if t == "STATUSTEXT":
            self.texts.append(msg.text)
        elif t == "PARAM_VALUE":
            self.params[msg.param_id] = msg.param_value

    def pump(self, timeout: float = 0.02) -> None:
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        while msg is not None:
            self._note(msg)
            msg = self.m.recv_match(blocking=False)

    # -- what the vehicle says about itself ------------------------------------------------
    def heartbeat(self):
        return self.last.get("HEARTBEAT")

    def armed(self) -> bool:
        hb = self.heartbeat()
        return bool(hb and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    def mode(self) -> int | None:
        hb = self.heartbeat()
        return hb.custom_mode if hb else None

    def rel_alt(self) -> float:
        return self.last["GLOBAL_POSITION_INT"].relative_alt / 1000.0

    def ned(self) -> tuple[float, float, float]:
        lp = self.last["LOCAL_POSITION_NED"]
        return (lp.x, lp.y, lp.z)

    def landed_state(self) -> int | None:
        e = self.last.get("EXTENDED_SYS_STATE")
        return e.landed_state if e else None

    def prearm_ok(self) -> bool:
        s = self.last.get("SYS_STATUS")
        return bool(s and s.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)

    def read_param(self, name: str, tries: int = 5) -> float:
        """The vehicle's value of `name`, asked for with PARAM_REQUEST_READ on this link."""
        for _ in range(tries):
            self.params.pop(name, None)
            self.m.mav.param_request_read_send(self.sysid, 1, name.encode(), -1)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.0:
                self.pump(0.05)
                if name in self.params:
                    return self.params[name]
        raise AssertionError(f"no PARAM_VALUE for {name} on the observer link")

    def close(self) -> None:
        self.m.close()


def wait_for(cond, what: str, obs: Observer | None = None, sim_s: float = 60.0,
             wall_s: float = 60.0, poll: float = 0.05, diag=None):
    """Poll `cond()` until true; fail after `sim_s` of simulated time (needs `obs`) or `wall_s`
    of wall time, whichever comes first. Exceptions from `cond` count as "not yet"."""
    if obs is not None:
        obs.pump(0.0)          # drain the backlog first, or a stale t_sim eats the sim budget
    t0, w0 = (obs.t_sim if obs else 0.0), time.monotonic()
    last_exc = None
    while True:
        if obs is not None:
            obs.pump(poll)
        else:
            time.sleep(poll)
        try:
            v = cond()
            if v:
                return v
        except (KeyError, AttributeError, TypeError, ValueError) as e:
            last_exc = e
        if (obs is not None and obs.t_sim - t0 > sim_s) or time.monotonic() - w0 > wall_s:
            extra = f"; last error {last_exc!r}" if last_exc else ""
            if obs is not None:
                extra += f"; vehicle said {obs.texts[-6:]}"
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
               obs: Observer | None = None) -> re.Match:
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
