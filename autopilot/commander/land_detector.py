"""Land detection from the estimate and the controller's demand (ArduCopter-like).

Landed when the vehicle wants to go down (or holds idle thrust), its thrust demand is well below
hover, and its vertical speed and acceleration are small, for `hold_s` of simulated time.
"""
from __future__ import annotations


class LandDetector:
    def __init__(self, hold_s: float = 1.0, vz_max: float = 0.25, thrust_frac_max: float = 0.8,
                 accel_max: float = 1.5):
        self.hold_s = hold_s
        self.vz_max = vz_max
        self.thrust_frac_max = thrust_frac_max
        self.accel_max = accel_max
        self._since: float | None = None

    def reset(self) -> None:
        self._since = None

    def update(self, time_s: float, vz_ned: float, az_ned: float, thrust_over_weight: float,
               descent_intended: bool) -> bool:
        cond = (descent_intended and abs(vz_ned) < self.vz_max
                and thrust_over_weight < self.thrust_frac_max and abs(az_ned) < self.accel_max)
        if not cond:
            self._since = None
            return False
        if self._since is None:
            self._since = time_s
        return time_s - self._since >= self.hold_s
