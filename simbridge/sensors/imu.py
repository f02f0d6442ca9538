"""IMU: gyro = body rates, accelerometer = specific force R^T (a_ned - g_ned), g_ned = (0,0,g).

Each sample (one per frame) adds white noise (std gyro_noise / accel_noise per sample) and a bias:
a seeded constant (std gyro_bias / accel_bias) plus a slow random walk whose density is
bias / sqrt(3600 s), i.e. the bias wanders by about its own size in an hour.
Fault (simbridge.faults): gyro/accel bias steps added to the outputs while the fault is set.
"""
from __future__ import annotations

import math


class Imu:
    def __init__(self, sensors: dict, normals):
        self._n = normals
        self.gyro_noise = sensors.get("gyro_noise_rad_s", 0.0)
        self.accel_noise = sensors.get("accel_noise_m_s2", 0.0)
        self.gyro_bias0 = sensors.get("gyro_bias_rad_s", 0.0)
        self.accel_bias0 = sensors.get("accel_bias_m_s2", 0.0)
        self.gyro_rw = sensors.get("gyro_bias_rw_rad_s_sqrt_s", self.gyro_bias0 / 60.0)
        self.accel_rw = sensors.get("accel_bias_rw_m_s2_sqrt_s", self.accel_bias0 / 60.0)
        self.faults = None            # simbridge.faults.FaultState (set by the Simulator)
        self.reset()

    def reset(self) -> None:
        n = self._n
        self.gyro_bias = [self.gyro_bias0 * n() for _ in range(3)]
        self.accel_bias = [self.accel_bias0 * n() for _ in range(3)]

    def measure(self, gyro, accel, dt: float) -> tuple[list[float], list[float]]:
        """Noisy (gyro, accel) from the true body rates and specific force (both FRD)."""
        r = self._n.take(12)
        gb, ab = self.gyro_bias, self.accel_bias
        sg, sa = self.gyro_rw * math.sqrt(dt), self.accel_rw * math.sqrt(dt)
        gn, an = self.gyro_noise, self.accel_noise
        gb[0] += sg * r[0]
        gb[1] += sg * r[1]
        gb[2] += sg * r[2]
        ab[0] += sa * r[3]
        ab[1] += sa * r[4]
        ab[2] += sa * r[5]
        g = [gyro[0] + gb[0] + gn * r[6], gyro[1] + gb[1] + gn * r[7],
             gyro[2] + gb[2] + gn * r[8]]
        a = [accel[0] + ab[0] + an * r[9], accel[1] + ab[1] + an * r[10],
             accel[2] + ab[2] + an * r[11]]
        f = self.faults.imu if self.faults is not None else None
        if f is not None:
            sg3, sa3 = f.gyro_bias_step_rad_s, f.accel_bias_step_m_s2
            g = [g[0] + sg3[0], g[1] + sg3[1], g[2] + sg3[2]]
            a = [a[0] + sa3[0], a[1] + sa3[1], a[2] + sa3[2]]
        return g, a
