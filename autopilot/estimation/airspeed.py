"""The airspeed stage after the estimator (airframes with wings or a pitot): airspeed, wind,
the air-relative velocity v^a = v - v^w of seed 002 §3.1 in body axes, AoA and sideslip.

    pitot used (ARSPD_USE 1) and healthy:  airspeed = the pitot's reading (ArduPilot's
        VFR_HUD semantics); the reading corrects the wind estimate along the body x axis:
        w <- w - (dt / ARSPD_WIND_TAU) (V_pitot - (R^T (v - w))_x) R e_x, vertical part 0;
    otherwise (no pitot, ARSPD_USE 0, unhealthy below the sensor's usable airspeed, no sample
        for 0.5 s):  airspeed = |v - w| with the wind held (ArduPilot's synthetic airspeed,
        AP_AHRS_DCM::airspeed_estimate: ground velocity minus the wind estimate).

v^a (body) = R^T (v - w) every step from the current estimate (smooth at the loop rate, what
controllers use); AoA = atan2(v^a_z, v^a_x), SSA = asin(v^a_y / |v^a|) (AP_AHRS::update_AOA_SSA).
The pitot is read as the axial component of v^a (a probe along body x, ARSPD_RATIO-calibrated
by simbridge); equivalent = true airspeed (sea-level density, no EAS2TAS).

Plain code of (estimate, sensor frame, parameters); `make_airspeed_stage` gives None for
airframes without surfaces or pitot (the pipeline then skips the stage).
"""
from __future__ import annotations

import math
from dataclasses import replace

from autopilot.types import AirspeedEstimate, AirspeedSample, Estimate, SensorFrame

SAMPLE_TIMEOUT_S = 0.5        # a pitot silent this long is not used


def _rot(q):
    """R (FRD -> NED) rows of q = (w, x, y, z)."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def aoa_ssa(air_vel_frd) -> tuple[float, float]:
    """(AoA, sideslip) [rad] of a body-axes air-relative velocity (0, 0 when at rest)."""
    u, v, w = air_vel_frd
    n = math.sqrt(u * u + v * v + w * w)
    if n < 1e-6:
        return 0.0, 0.0
    return math.atan2(w, u), math.asin(max(-1.0, min(1.0, v / n)))


class AirspeedStage:
    param_prefixes = ("ARSPD_",)

    def __init__(self, params=None, has_sensor: bool = True):
        self.has_sensor = has_sensor
        self.use_sensor = True
        self.wind_tau_s = 5.0
        if params is not None:
            self.configure(params)
        self.reset()

    def configure(self, params) -> None:
        self.use_sensor = int(params["ARSPD_USE"]) != 0
        self.wind_tau_s = float(params["ARSPD_WIND_TAU"])

    def reset(self, wind_ned_m_s=(0.0, 0.0, 0.0)) -> None:
        self.wind = [float(wind_ned_m_s[0]), float(wind_ned_m_s[1]), 0.0]
        self.sample: AirspeedSample | None = None
        self.sample_t = -math.inf
        self.last_sample_update: float | None = None
        self.last: AirspeedEstimate | None = None

    def sensor_ok(self, t: float) -> bool:
        """The pitot is used this step (present, enabled, healthy, fresh)."""
        s = self.sample
        return (self.has_sensor and self.use_sensor and s is not None and s.healthy
                and t - self.sample_t <= SAMPLE_TIMEOUT_S)

    def update(self, est: Estimate, frame: SensorFrame) -> Estimate:
        t = est.time_s
        new = frame.airspeed
        if new is not None:
            self.sample, self.sample_t = new, t
        R = _rot(est.q_ned_frd)
        v = est.vel_ned_m_s
        w = self.wind
        ned = (v[0] - w[0], v[1] - w[1], v[2] - w[2])
        air = tuple(R[0][i] * ned[0] + R[1][i] * ned[1] + R[2][i] * ned[2] for i in range(3))
        used = self.sensor_ok(t)
        if used and new is not None and self.last_sample_update is not None:
            # the pitot's axial reading against the estimate's axial component (once per sample)
            dt = t - self.last_sample_update
            k = min(1.0, dt / self.wind_tau_s) if dt > 0.0 else 0.0
            err = new.airspeed_m_s - air[0]
            w[0] -= k * err * R[0][0]
            w[1] -= k * err * R[1][0]
            w[2] = 0.0
            ned = (v[0] - w[0], v[1] - w[1], v[2] - w[2])
            air = tuple(R[0][i] * ned[0] + R[1][i] * ned[1] + R[2][i] * ned[2] for i in range(3))
        if new is not None:
            self.last_sample_update = t
        speed = self.sample.airspeed_m_s if used else math.sqrt(
            air[0] * air[0] + air[1] * air[1] + air[2] * air[2])
        a, b = aoa_ssa(air)
        self.last = AirspeedEstimate(speed, (w[0], w[1], 0.0), air, a, b, used)
        return replace(est, airspeed=self.last)


class NoAirspeed:
    """Airframes without wings or pitot (make_airspeed_stage gives None): the estimate passes
    unchanged, Estimate.airspeed stays None (VFR_HUD 0, no AOA_SSA, the flight log NaN)."""
    name = "none"
    param_prefixes = ()

    def update(self, est: Estimate, frame: SensorFrame) -> Estimate:
        return est


def make_airspeed_stage(airframe, params):
    """The stage for `airframe`: with surfaces or a pitot, else None (no stage)."""
    pitot = airframe.component("airspeed")
    if pitot is None and not airframe.component("surfaces"):
        return None
    return AirspeedStage(params, has_sensor=pitot is not None)
