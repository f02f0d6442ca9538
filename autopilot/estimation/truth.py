"""`truth` estimator: passes the simulator's true state through (for reproducing the papers)."""
from __future__ import annotations

from autopilot.estimation.base import Estimator
from autopilot.types import Estimate, SensorFrame
from sitl.geometry import G


class TruthEstimator(Estimator):
    name = "truth"

    def update(self, frame: SensorFrame) -> Estimate:
        w, x, y, z = frame.q_ned_frd
        fx, fy, fz = frame.accel_true_frd_m_s2
        # kinematic acceleration in NED = R f + g  (f: specific force in body)
        ax = (1 - 2 * (y * y + z * z)) * fx + 2 * (x * y - w * z) * fy + 2 * (x * z + w * y) * fz
        ay = 2 * (x * y + w * z) * fx + (1 - 2 * (x * x + z * z)) * fy + 2 * (y * z - w * x) * fz
        az = 2 * (x * z - w * y) * fx + 2 * (y * z + w * x) * fy + (1 - 2 * (x * x + y * y)) * fz + G
        return Estimate(time_s=frame.time_s, pos_ned_m=frame.pos_ned_m, vel_ned_m_s=frame.vel_ned_m_s,
                        q_ned_frd=frame.q_ned_frd, omega_frd_rad_s=frame.gyro_true_frd_rad_s,
                        accel_ned_m_s2=(ax, ay, az))
