"""Magnetometer: field in body axes R^T B_ned plus white noise [gauss], at mag_rate_hz."""
from __future__ import annotations

from simbridge.sensors.noise import RateSchedule


class Mag:
    def __init__(self, sensors: dict, normals, field_ned_gauss):
        self._n = normals
        self.field = tuple(float(x) for x in field_ned_gauss)
        self.noise = sensors.get("mag_noise_gauss", 0.0)
        self.schedule = RateSchedule(sensors.get("mag_rate_hz", 100.0))

    def reset(self) -> None:
        self.schedule.reset()

    def sample(self, t: float, r: tuple) -> list[float] | None:
        """r: rotation FRD->NED as 9 floats, row major."""
        if not self.schedule.due(t):
            return None
        bn, be, bd = self.field
        s, n = self.noise, self._n
        return [r[0] * bn + r[3] * be + r[6] * bd + s * n(),
                r[1] * bn + r[4] * be + r[7] * bd + s * n(),
                r[2] * bn + r[5] * be + r[8] * bd + s * n()]
