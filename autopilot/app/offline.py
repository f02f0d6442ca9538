"""Closed loop in one process, without sockets: simbridge's Simulator + the autopilot pipeline.

For unit tests of control laws and for tuning; the real product always runs two processes.
"""
from __future__ import annotations

from autopilot.app.loop import Autopilot, AutopilotOptions
from autopilot.app.sensor_frame import parse_state
from sitl.airframe import Airframe
from sitl.geo import DEFAULT_HOME, GeoOrigin


class OfflineLoop:
    def __init__(self, airframe: Airframe, home: GeoOrigin = DEFAULT_HOME, seed: int = 0,
                 params: dict | None = None):
        from simbridge.simulator import Simulator
        self.sim = Simulator(airframe, home, seed)
        self.ap = Autopilot(airframe, home, AutopilotOptions(mavlink_urls=()))
        for k, v in (params or {}).items():
            ok, why = self.ap.params.set(k, v, persist=False)
            if not ok:
                raise ValueError(why)
        self.ap.frame_rate = int(self.ap.params["SCHED_LOOP_RATE"])
        self.frame = None
        self.n = 0
        self.out = self.ap.allocator.idle(0.0, False)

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

    @property
    def commander(self):
        return self.ap.commander
