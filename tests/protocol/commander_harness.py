"""Protocol-test harness with the real Commander behind GcsService (no controller, no physics).

A background thread steps the Commander in sim time (DT per step, several steps per wall
millisecond) with a kinematic vehicle that follows the setpoint through a first-order lag, and
services the MAVLink links between steps, as autopilot/app/loop.py does. Every Setpoint is kept
(`setpoints`), so a test can check what the controller would have been given. The Commander's
wall clock is `clock` (monotonic + `wall_offset`): advancing the offset times out streams.
"""
from __future__ import annotations

import collections
import os
import threading
import time

os.environ["MAVLINK20"] = "1"

from autopilot.commander.commander import Commander  # noqa: E402
from autopilot.mavlink.gcs import GcsService  # noqa: E402
from autopilot.mission.store import MissionStore  # noqa: E402
from autopilot.params.store import ParamStore, load_schema  # noqa: E402
from autopilot.types import Estimate, SensorFrame, SetpointKind  # noqa: E402
from autopilot.vehicle_api import CopterMode, MavResult  # noqa: E402
from sitl.airframe import load_airframe  # noqa: E402
from sitl.geo import DEFAULT_HOME  # noqa: E402

from gcs_harness import SYSID  # noqa: E402
from sitl.geometry import G

DT = 1.0 / 250.0
TAU_S = 0.2                 # kinematic vehicle: position lag behind the setpoint


class CommanderHarness:
    def __init__(self, tmp_path, airframe: str = "biotetra", steps_per_ms: int = 2,
                 capabilities=None):
        """`capabilities`: the VehicleCapabilities to give the Commander and GcsService
        (default: from the airframe)."""
        self.af = load_airframe(airframe)
        self.params = ParamStore(load_schema(), self.af.parameters,
                                 storage_path=tmp_path / "params.parm")
        self.wall_offset = 0.0
        self.missions = MissionStore()
        self.commander = Commander(self.af, self.params, DEFAULT_HOME, "truth",
                                   wall_clock=self.clock, missions=self.missions,
                                   capabilities=capabilities)
        self.sent: list[dict] = []                    # physics control datagrams
        self.commander.physics_control = self.sent.append
        self.gcs = GcsService(["udpin:127.0.0.1:0"], SYSID, self.af, self.params,
                              self.commander, missions=self.missions,
                              capabilities=self.commander.caps)
        self.commander.gcs_heartbeat_wall = self.gcs.last_gcs_heartbeat_wall
        self.setpoints: collections.deque = collections.deque(maxlen=20000)
        self.lock = threading.RLock()
        self.steps_per_ms = steps_per_ms
        self.t = 0.0
        self.n = 0
        self.pos, self.vel, self.q = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
        self._stop = threading.Event()
        self.exc: BaseException | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def clock(self) -> float:
        return time.monotonic() + self.wall_offset

    def port(self) -> int:
        return self.gcs.links[0].local_address()[1]

    # -- the loop ------------------------------------------------------------------------------
    def _step(self) -> None:
        self.t += DT
        self.n += 1
        f = SensorFrame(self.t, self.n, (0.0, 0.0, 0.0), (0.0, 0.0, -9.8), self.pos, self.vel,
                        self.q, (0.0, 0.0, 0.0), (0.0, 0.0, -9.8), battery_voltage_v=16.4)
        est = Estimate(self.t, self.pos, self.vel, self.q, (0.0, 0.0, 0.0))
        sp = self.commander.update(f, est, {"attitude": True, "position": True, "gps": True},
                                   self.af.mass_kg * G, DT)
        self.setpoints.append(sp)
        if sp.kind == SetpointKind.POSITION:
            k = DT / TAU_S
            new = tuple(min(0.0, p + v * DT + (s - p) * k) if i == 2 else p + v * DT + (s - p) * k
                        for i, (p, v, s) in enumerate(zip(self.pos, sp.vel_ned_m_s,
                                                          sp.pos_ned_m)))
            self.vel = tuple((a - b) / DT for a, b in zip(new, self.pos))
            self.pos = new
        if sp.q_ned_frd is not None:
            self.q = sp.q_ned_frd

    def _run(self) -> None:
        try:
            while not self._stop.is_set():
                with self.lock:
                    for _ in range(self.steps_per_ms):
                        self._step()
                    cm = self.commander
                    while cm.messages:
                        sev, text = cm.messages.popleft()
                        self.gcs.statustext(sev, text)
                    self.gcs.service(cm.status())
                time.sleep(0.001)
        except BaseException as exc:
            self.exc = exc

    def stop(self) -> None:
        self._stop.set()
        self.thread.join(2)
        self.gcs.close()
        assert self.exc is None, f"harness loop raised {self.exc!r}"
        assert self.gcs.errors == 0, self.gcs.last_error

    # -- helpers ---------------------------------------------------------------------------------
    def call(self, fn):
        """Run fn(commander) between two loop steps."""
        with self.lock:
            return fn(self.commander)

    def hover(self, alt: float = 5.0, timeout_s: float = 20.0) -> None:
        def go(c):
            assert c.set_mode(CopterMode.GUIDED).result == MavResult.ACCEPTED
            assert c.arm().result == MavResult.ACCEPTED
            assert c.takeoff(alt).result == MavResult.ACCEPTED
        self.call(go)
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            with self.lock:
                c = self.commander
                if not c.landed and abs(self.pos[2] + alt) < 0.05 and c.shaper.reached(0.05):
                    return
            time.sleep(0.01)
        raise AssertionError(f"no hover at {alt} m: pos {self.pos}, landed {c.landed}")

    def since(self, t: float) -> list:
        with self.lock:
            return [sp for sp in self.setpoints if sp.time_s > t]
