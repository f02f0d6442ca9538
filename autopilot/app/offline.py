"""Closed loop in one process, without sockets: simbridge's Simulator + the autopilot pipeline.

For unit tests of control laws and for tuning; the real product always runs two processes.
"""
from __future__ import annotations

from autopilot.app.loop import Autopilot, AutopilotOptions
from autopilot.app.sensor_frame import parse_state
from autopilot.vehicle_api import MavResult
from sitl.airframe import Airframe
from sitl.geo import DEFAULT_HOME, GeoOrigin


class OfflineLoop:
    """wind: a simbridge WindConfig (default calm); faults: `--fault` specs ("gps.mode=lost@30")
    scheduled in simulated time; state_dir: where the autopilot writes its logs (.flight, ...)
    and reads params.parm, as `sitl --state-dir` (None: no files). `close()` flushes the logs."""

    def __init__(self, airframe: Airframe, home: GeoOrigin = DEFAULT_HOME, seed: int = 0,
                 params: dict | None = None, wind=None, faults=(), state_dir=None):
        from simbridge.faults import parse_fault_arg
        from simbridge.simulator import Simulator
        self.sim = Simulator(airframe, home, seed, wind=wind)
        for spec in faults:
            self.sim.faults.add_scheduled(*parse_fault_arg(spec))
        self.ap = Autopilot(airframe, home, AutopilotOptions(mavlink_urls=(),
                                                             state_dir=state_dir))
        for k, v in (params or {}).items():
            ok, why = self.ap.params.set(k, v, persist=False)
            if not ok:
                raise ValueError(why)
        self.ap.frame_rate = int(self.ap.params["SCHED_LOOP_RATE"])
        self.frame = None
        self.n = 0
        self.out = self.ap.out

    def step(self):
        state = self.sim.step_frame(self.out.pwm_us, self.ap.frame_rate)
        self.n += 1
        self.frame = parse_state(state, self.n)
        self.out = self.ap.step(self.frame)
        return self.frame

    def run_for(self, seconds: float, each=None):
        t_end = (self.frame.time_s if self.frame else 0.0) + seconds
        while True:
            f = self.step()
            if each is not None:
                each(f, self)
            if f.time_s >= t_end - 1e-9:
                return f

    def guided_takeoff(self, alt_m: float, settle_s: float):
        """GUIDED, arm, NAV_TAKEOFF to alt_m above home, then run settle_s: how most flight
        tests start. Raises RuntimeError with the commander's reason if a step is refused."""
        c = self.commander
        for step in (lambda: c.set_mode(c.modes.roles.guided), c.arm, lambda: c.takeoff(alt_m)):
            r = step()
            if r.result != MavResult.ACCEPTED:
                raise RuntimeError(r.reason or f"refused: {r.result!r}")
        return self.run_for(settle_s)

    def close(self) -> None:
        self.ap.logs.close()
        if self.ap._events:
            self.ap._events.close()

    @property
    def commander(self):
        return self.ap.commander
