"""Whole-SITL fixtures: start the `sitl` launcher as a subprocess and talk to it over UDP."""
from __future__ import annotations

import itertools
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
_instances = itertools.count(11 + (os.getpid() % 40))


def next_instance() -> int:
    """The next `--instance` number whose physics port (9002 + 10 N) is free now: a sitl left
    over from an interrupted run, or one started with a fixed --instance, would otherwise make
    simbridge exit at once ("cannot bind")."""
    while True:
        n = next(_instances)
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            try:
                s.bind(("127.0.0.1", 9002 + 10 * n))
            except OSError:
                continue
        return n


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Sitl:
    """A running `sitl` process; stop() sends SIGTERM and returns the exit code."""

    def __init__(self, tmp: Path, speedup: float = 0, extra=(), airframe: str = "os4"):
        self.instance = next_instance()
        self.gcs_port = free_udp_port()
        self.state_dir = tmp / f"state-{self.instance}"
        cmd = [sys.executable, "-m", "sitl.launcher", "--airframe", airframe,
               "--speedup", str(speedup), "--instance", str(self.instance),
               "--mavlink", f"udpout:127.0.0.1:{self.gcs_port}", "--state-dir", str(self.state_dir),
               *extra]
        self.out_path = tmp / f"sitl-{self.instance}.log"
        self._out = open(self.out_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT, cwd=REPO)

    def output(self) -> str:
        self._out.flush()
        return self.out_path.read_text()

    def stop(self, sig=signal.SIGTERM, timeout: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)
                raise AssertionError("sitl did not stop within the timeout")
        self._out.close()
        return self.proc.returncode


class Gcs:
    """A pymavlink ground station listening for the vehicle, with sim-time waits."""

    def __init__(self, port: int):
        self.m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=250,
                                            source_component=190)
        self.last: dict[str, object] = {}
        self.t_sim = 0.0
        self.texts: list[str] = []
        self.acks: list = []

    def connect(self, timeout: float = 30.0):
        hb = self.m.wait_heartbeat(timeout=timeout)
        assert hb is not None, "no heartbeat from sitl"
        return hb

    def _note(self, msg) -> None:
        t = msg.get_type()
        if t == "BAD_DATA" or (self.m.target_system and msg.get_srcSystem() != self.m.target_system):
            return
        self.last[t] = msg
        if hasattr(msg, "time_boot_ms"):
            self.t_sim = max(self.t_sim, msg.time_boot_ms / 1000.0)
        if t == "STATUSTEXT":
            self.texts.append(msg.text)
        elif t == "COMMAND_ACK":
            self.acks.append(msg)

    def pump(self, timeout: float = 0.05) -> None:
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        while msg is not None:
            self._note(msg)
            msg = self.m.recv_match(blocking=False)

    def wait(self, cond, sim_s: float = 30.0, wall_s: float = 120.0, what: str = "condition"):
        t0, w0 = self.t_sim, time.monotonic()
        while True:
            self.pump()
            try:
                if cond():
                    return
            except (KeyError, AttributeError, TypeError):
                pass
            if self.t_sim - t0 > sim_s or time.monotonic() - w0 > wall_s:
                raise AssertionError(f"timed out waiting for {what}; texts: {self.texts[-5:]}")

    def command(self, cmd: int, *p, timeout: float = 3.0):
        p = list(p) + [0.0] * (7 - len(p))
        self.acks.clear()
        self.m.mav.command_long_send(self.m.target_system, 1, cmd, 0, *p)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            self.pump()
            for a in self.acks:
                if a.command == cmd:
                    return a
        raise AssertionError(f"no COMMAND_ACK for {cmd}")

    def heartbeat(self):
        return self.last.get("HEARTBEAT")

    def send_heartbeat(self) -> None:
        """A ground station's HEARTBEAT (arms the vehicle's GCS failsafe)."""
        self.m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS,
                                  mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def set_param(self, name: str, value: float) -> None:
        for _ in range(5):
            self.m.mav.param_set_send(self.m.target_system, 1, name.encode(), float(value), 9)
            t0 = time.monotonic()
            while time.monotonic() - t0 < 1.0:
                self.pump()
                pv = self.last.get("PARAM_VALUE")
                if pv is not None and pv.param_id == name and abs(pv.param_value - value) < 1e-6:
                    return
        raise AssertionError(f"PARAM_SET {name}={value} not confirmed")

    def armed(self) -> bool:
        hb = self.heartbeat()
        return bool(hb and hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)

    def mode(self) -> int | None:
        hb = self.heartbeat()
        return hb.custom_mode if hb else None

    def pos(self):
        lp = self.last["LOCAL_POSITION_NED"]
        return (lp.x, lp.y, lp.z)

    def prearm_ok(self) -> bool:
        s = self.last.get("SYS_STATUS")
        return bool(s and s.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK)

    def set_rate(self, msg_id: int, hz: float) -> None:
        a = self.command(mavutil.mavlink.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz)
        assert a.result == 0

    def takeoff(self, alt: float) -> None:
        self.wait(self.prearm_ok, what="pre-arm ok")
        assert self.command(176, 1, 4).result == 0                   # DO_SET_MODE GUIDED
        self.wait(lambda: self.mode() == 4, what="GUIDED")
        assert self.command(400, 1).result == 0                      # arm
        assert self.command(22, 0, 0, 0, math.nan, 0, 0, alt).result == 0
        self.wait(lambda: abs(-self.pos()[2] - alt) < 0.3, sim_s=40, what="take-off altitude")

    def close(self) -> None:
        self.m.close()


@pytest.fixture()
def sitl_factory(tmp_path):
    running: list[Sitl] = []
    gcss: list[Gcs] = []

    def make(speedup: float = 0, extra=(), airframe: str = "os4"):
        s = Sitl(tmp_path, speedup, extra, airframe)
        running.append(s)
        g = Gcs(s.gcs_port)
        gcss.append(g)
        g.connect()
        g.set_rate(mavutil.mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        return s, g

    yield make
    for g in gcss:
        g.close()
    for s in running:
        if s.proc.poll() is None:
            s.stop()
