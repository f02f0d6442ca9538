"""The pitot-static airspeed sensor (sitl/components/airspeed.py) in the simulation.

Once per frame, at the sample times of `rate_hz`: the air-relative velocity at the probe,
v = R^T (v - wind) + omega x r, its component along the probe axis V_ax, the equivalent airspeed
V_eas = V_ax sqrt(rho / rho_0) (ISA density at the vehicle's altitude), the differential
pressure dP = sign(V_eas) V_eas^2 / ratio + offset + noise (ArduPilot's SITL pitot), and what
ArduPilot's driver makes of it (AP_Airspeed): the pressure low-passed per sample,
dP_f = 0.7 dP_f + 0.3 dP, airspeed = sqrt(ratio max(dP_f, 0)), raw_airspeed from the raw dP;
healthy while the (filtered) airspeed is at least `min_healthy_m_s` (unfiltered, the 2 Pa noise
alone would read above 3 m/s in 1 % of the hover samples). Keys: "airspeed" (m/s, ArduPilot's JSON contract key) and
sensors.airspeed {diff_pressure_pa, airspeed_m_s, temperature_c, healthy}. Noise comes from the
run's one seeded stream (drawn after the other sensors of the frame).
"""
from __future__ import annotations

import math

from sitl.geometry import quat_to_rot
from simbridge.components.base import PhysicsComponent, physics
from simbridge.environment import atmosphere
from simbridge.sensors.noise import RateSchedule


@physics("airspeed")
class PitotPhysics(PhysicsComponent):
    has_substep = False

    @staticmethod
    def present(af) -> bool:
        return af.component("airspeed") is not None

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        self.cfg = af.component("airspeed")
        self.data = data
        self.schedule = RateSchedule(self.cfg.rate_hz)
        self.wind = (0.0, 0.0, 0.0)
        self.home_alt_m = 0.0
        self.normals = None
        self.filtered_pa = 0.0

    def reset(self) -> None:
        self.schedule.reset()
        self.filtered_pa = 0.0

    def begin_frame(self, frame) -> None:
        self.wind = frame.wind_ned
        self.home_alt_m = frame.home_alt_m
        self.normals = frame.normals

    def true_airspeed_along_axis(self) -> tuple[float, float]:
        """(V_ax [m/s], altitude AMSL [m]) now."""
        d = self.data
        qp, qv = d.qpos.tolist(), d.qvel.tolist()
        rm = quat_to_rot(qp[3], qp[4], qp[5], qp[6])
        an, ae, ad = qv[0] - self.wind[0], qv[1] - self.wind[1], qv[2] - self.wind[2]
        u = rm[0] * an + rm[3] * ae + rm[6] * ad
        v = rm[1] * an + rm[4] * ae + rm[7] * ad
        w = rm[2] * an + rm[5] * ae + rm[8] * ad
        p, q, r = qv[3:6]
        x, y, z = self.cfg.position_frd_m
        u += q * z - r * y
        v += r * x - p * z
        w += p * y - q * x
        a = self.cfg.axis_frd
        return u * a[0] + v * a[1] + w * a[2], self.home_alt_m - qp[2]

    def measured(self, qp: list) -> dict:
        if not self.schedule.due(self.data.time):
            return {}
        cfg = self.cfg
        vax, alt = self.true_airspeed_along_axis()
        veas = vax * math.sqrt(atmosphere.density(alt) / atmosphere.SEA_LEVEL_DENSITY)
        dp = math.copysign(veas * veas, veas) / cfg.ratio + cfg.offset_pa
        if cfg.noise_pa > 0.0 and self.normals is not None:
            dp += cfg.noise_pa * self.normals()
        self.filtered_pa = f = 0.7 * self.filtered_pa + 0.3 * dp
        aspd = math.sqrt(cfg.ratio * max(f, 0.0))
        return {"airspeed": aspd,
                "sensors": {"airspeed": {"diff_pressure_pa": dp, "airspeed_m_s": aspd,
                                         "raw_airspeed_m_s": math.sqrt(cfg.ratio * abs(dp)),
                                     "temperature_c": atmosphere.temperature_k(alt) - 273.15,
                                     "healthy": aspd >= cfg.min_healthy_m_s}}}
