"""Magnetometer: field in body axes R^T B_ned plus white noise [gauss], at mag_rate_hz.

Fault (simbridge.faults): disturbance_gauss added in body axes (frame "body") or to the NED field
before the rotation (frame "earth"). Run-time SIM_MAG1_OFS_* (simbridge.sim_params): subtracted in
body axes, as ArduPilot's SITL compass (so COMPASS_OFS = SIM_MAG1_OFS corrects it); SIM_MAG1_FAIL:
no samples (the draws are still taken).
"""
from __future__ import annotations

from simbridge.sensors.noise import RateSchedule


class Mag:
    def __init__(self, sensors: dict, normals, field_ned_gauss):
        self._n = normals
        self.field = tuple(float(x) for x in field_ned_gauss)
        self.noise = sensors.get("mag_noise_gauss", 0.0)
        self.schedule = RateSchedule(sensors.get("mag_rate_hz", 100.0))
        self.faults = None            # simbridge.faults.FaultState (set by the Simulator)
        self.enabled = True           # run-time SIM_MAG1_FAIL / SIM_MAG1_OFS_* (sim_params)
        self.sim_active = False
        self.sim_offset = (0.0, 0.0, 0.0)     # gauss, body FRD

    def reset(self) -> None:
        self.schedule.reset()

    def sample(self, t: float, r: tuple) -> list[float] | None:
        """r: rotation FRD->NED as 9 floats, row major."""
        if not self.schedule.due(t):
            return None
        bn, be, bd = self.field
        s, n = self.noise, self._n
        f = self.faults.mag if self.faults is not None else None
        if f is not None and f.frame == "earth":
            dn, de, dd = f.disturbance_gauss
            bn, be, bd = bn + dn, be + de, bd + dd
        out = [r[0] * bn + r[3] * be + r[6] * bd + s * n(),
               r[1] * bn + r[4] * be + r[7] * bd + s * n(),
               r[2] * bn + r[5] * be + r[8] * bd + s * n()]
        if f is not None and f.frame == "body":
            dx, dy, dz = f.disturbance_gauss
            out[0] += dx
            out[1] += dy
            out[2] += dz
        if self.sim_active:            # SIM_MAG1_OFS_*: subtracted, as ArduPilot's SITL compass
            dx, dy, dz = self.sim_offset
            out[0] -= dx
            out[1] -= dy
            out[2] -= dz
        return out if self.enabled else None
