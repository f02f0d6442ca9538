"""Barometer: ISA pressure at the (noisy) altitude AMSL, at baro_rate_hz.

Fault (simbridge.faults): the altitude error offset_m + drift_m_per_s (t - since_s) is added to the
noisy altitude before the pressure is computed (temperature unaffected); so are the run-time
SIM_BARO_GLITCH and SIM_BARO_DRIFT error (simbridge.sim_params); disabled: no samples (the draw is
still taken).
"""
from __future__ import annotations

from simbridge.environment import atmosphere
from simbridge.sensors.noise import RateSchedule


class Baro:
    def __init__(self, sensors: dict, normals):
        self._n = normals
        self.noise_m = sensors.get("baro_noise_m", 0.0)
        self.schedule = RateSchedule(sensors.get("baro_rate_hz", 50.0))
        self.faults = None            # simbridge.faults.FaultState (set by the Simulator)
        # run-time SIM_BARO_* (simbridge.sim_params, set on change)
        self.enabled = True
        self.sim_active = False
        self.sim_err0_m = 0.0         # drift accumulated up to sim_since_s
        self.sim_since_s = 0.0
        self.sim_drift_m_s = 0.0
        self.sim_glitch_m = 0.0

    def reset(self) -> None:
        self.schedule.reset()

    def sample(self, t: float, alt_amsl_m: float) -> dict | None:
        if not self.schedule.due(t):
            return None
        alt = alt_amsl_m + self.noise_m * self._n()
        if not self.enabled:
            return None
        if self.sim_active:
            alt += self.sim_glitch_m + self.sim_err0_m + self.sim_drift_m_s * (t - self.sim_since_s)
        f = self.faults.baro if self.faults is not None else None
        if f is not None:
            alt += f.error_m(t)
        return {"pressure_pa": atmosphere.pressure_pa(alt),
                "temperature_c": atmosphere.temperature_k(alt_amsl_m) - 273.15,
                "alt_m": alt}
