"""Rotor-failure detection from rotor-speed feedback, for every airframe (a pipeline stage).

A rotor is taken as failed when, armed, its measured speed stays below half its command for
TILT_FAIL_TIME while the command is above 1.5 x the minimum flight speed (MOT_SPIN_MIN). The
allocation then commands it to spin-arm idle; it is taken back once its speed follows that
command (within 20 %) for 5 x TILT_FAIL_TIME. Disarming forgets detections. Failures told by
MAV_CMD_INJECT_FAILURE (the commander's `actuator_failures`) are added as they are.
Output: `ActuatorFeedback` (measured values + failed / detected / suspected rotor sets).
"""
from __future__ import annotations

from autopilot.types import ActuatorFeedback, SensorFrame

_EMPTY: frozenset[int] = frozenset()


class RotorFailureDetector:
    param_prefixes = ("TILT_FAIL_", "MOT_SPIN_MIN")

    def __init__(self, max_speed_rad_s: tuple[float, ...], spin_min: float = 0.15):
        self.n = len(max_speed_rad_s)
        self.w_max = tuple(max_speed_rad_s)
        self.detect = True
        self.fail_time_s = 0.1
        self.w_min = tuple(spin_min * w for w in self.w_max)
        self.detected: set[int] = set()
        self._under_since: list[float | None] = [None] * self.n
        self._recover_since: list[float | None] = [None] * self.n
        self._told: frozenset[int] = _EMPTY
        self._quiet = True                   # nothing detected, nothing under-performing
        self._idx = range(self.n)
        self._thr = tuple(1.5 * w for w in self.w_min)

    def configure(self, params) -> None:
        self.detect = bool(params["TILT_FAIL_DETECT"])
        self.fail_time_s = float(params["TILT_FAIL_TIME"])
        self.w_min = tuple(float(params["MOT_SPIN_MIN"]) * w for w in self.w_max)
        self._thr = tuple(1.5 * w for w in self.w_min)

    def update(self, frame: SensorFrame, commanded_rad_s: tuple[float, ...],
               told: frozenset[int], armed: bool) -> ActuatorFeedback:
        """Fold in this frame's rotor speeds against last step's commands."""
        if told and told != self._told:
            told = frozenset(int(i) for i in told if 0 <= int(i) < self.n)
        self._told = told
        meas = frame.rotor_speed_rad_s
        suspected = _EMPTY
        if self._quiet and self.detect and armed and len(meas) >= self.n \
                and len(commanded_rad_s) >= self.n:
            thr = self._thr
            for i in self._idx:                # the usual case: every rotor follows its command
                c = commanded_rad_s[i]
                if c > thr[i] and meas[i] < 0.5 * c:
                    break
            else:
                return ActuatorFeedback(frame.time_s, meas, frame.servo_angle_rad, told)
        if not (self.detect and armed) or len(meas) < self.n or len(commanded_rad_s) < self.n:
            if not armed:
                self.detected.clear()
                self._under_since = [None] * self.n
        else:
            t = frame.time_s
            for i in range(self.n):
                cmd, m = commanded_rad_s[i], meas[i]
                if i in self.detected:
                    if cmd > 0 and abs(m - cmd) < 0.2 * cmd:
                        if self._recover_since[i] is None:
                            self._recover_since[i] = t
                        elif t - self._recover_since[i] >= 5 * self.fail_time_s:
                            self.detected.discard(i)
                            self._recover_since[i] = None
                    else:
                        self._recover_since[i] = None
                    continue
                if cmd > self._thr[i] and m < 0.5 * cmd:
                    if self._under_since[i] is None:
                        self._under_since[i] = t
                    elif t - self._under_since[i] >= self.fail_time_s:
                        self.detected.add(i)
                        self._under_since[i] = None
                else:
                    self._under_since[i] = None
            if any(s is not None for s in self._under_since):
                suspected = frozenset(i for i, s in enumerate(self._under_since) if s is not None)
        self._quiet = not self.detected and all(u is None for u in self._under_since)
        detected = frozenset(self.detected) if self.detected else _EMPTY
        return ActuatorFeedback(frame.time_s, meas, frame.servo_angle_rad,
                                told | detected if detected else told, detected, suspected)
