"""Estimator replay: feed a recorded sensor log through parse_state and a fresh estimator.

The sensor log (NNN.sensors.jsonl) holds the physics' JSON state lines exactly as received, so
replaying it reproduces the flight's estimates bit for bit (same parser, same floats, same
order) as long as the estimator is built with the same parameters and was not swapped or
re-tuned mid-flight. Use it to tune or debug an estimator offline:

    ests = replay_estimator("logs/003.sensors.jsonl",
                            lambda: ComplementaryEstimator(origin, params))
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Iterator

from autopilot.app.sensor_frame import parse_state
from sitl.jsonlink import decode_state


def iter_sensor_frames(sensor_log_path) -> Iterator:
    """Yield a SensorFrame per recorded state line (blank/garbled lines skipped)."""
    with open(Path(sensor_log_path), "rb") as f:
        for i, line in enumerate(f):
            if not line.strip():
                continue
            try:
                d = decode_state(line)
            except Exception:
                continue
            fc = d.get("frame_count")
            yield parse_state(d, int(fc) if fc is not None else i)


def replay_estimator(sensor_log_path, estimator_factory: Callable[[], object]) -> list:
    """Run a fresh `estimator_factory()` over the log; return its Estimate per frame."""
    est = estimator_factory()
    update = est.update
    return [update(fr) for fr in iter_sensor_frames(sensor_log_path)]


class OfflineRecorder:
    """Log an autopilot.app.offline.OfflineLoop run exactly like the two-process path would.

    Each step: the simulator's state dict is encoded to the JSON bytes simbridge would send
    (sitl.jsonlink.encode_state), logged with `logs.sensor_line`, decoded again and parsed -
    so the autopilot sees the same floats a replay of the sensor log sees. The pipeline's
    outputs (the estimate after every estimate stage - CoM reference, airspeed -, setpoint,
    wrench) are captured where the loop hands them to its own log (Autopilot._record, wrapped
    on the instance, restored by `detach()`), then `logs.frame(...)` is called.
    """

    def __init__(self, loop, logs):
        self.loop = loop
        self.logs = logs
        self.last: dict = {}
        ap = loop.ap
        orig = ap._record

        def record(frame, est, sp, wrench, out, status, _orig=orig):
            self.last.update(est=est, sp=sp, wrench=wrench)
            return _orig(frame, est, sp, wrench, out, status)
        ap._record = record
        self._attached = True

    def detach(self) -> None:
        if self._attached:
            try:
                del self.loop.ap._record
            except AttributeError:
                pass
        self._attached = False

    def step(self):
        from sitl.jsonlink import encode_state
        L, ap, logs = self.loop, self.loop.ap, self.logs
        state = L.sim.step_frame(L.out.pwm_us, ap.frame_rate)
        raw = encode_state(state)
        logs.sensor_line(raw)
        L.n += 1
        d = decode_state(raw)
        fc = d.get("frame_count")
        frame = L.frame = parse_state(d, int(fc) if fc is not None else L.n)
        L.out = out = ap.step(frame)
        c = ap.commander
        last = self.last
        logs.frame(frame, last["est"], last["sp"], last["wrench"], out, ap.status, c.mode,
                   c.armed, ap.controller.last_attitude_target, ap.estimator)
        return frame

    def run_for(self, seconds: float, each=None):
        L = self.loop
        t_end = (L.frame.time_s if L.frame else 0.0) + seconds
        while True:
            f = self.step()
            if each is not None:
                each(f, L)
            if f.time_s >= t_end - 1e-9:
                return f
