"""Run-time SIM_* parameters (ArduPilot SITL's names, sitl/params/schema/sim_physics.yaml)
applied to one Simulator, on change only: `apply({NAME: value})` recomputes the affected sensor,
wind or battery attributes once, so the per-frame code reads plain attributes and pays nothing
while a parameter keeps its value.

Meaning (as ArduPilot's, with the differences stated):
- wind: SIM_WIND_SPD from SIM_WIND_DIR (true, the direction it comes from) and SIM_WIND_DIR_Z
  (90 = updraft) gives the NED air velocity -SPD (cos d cos z, sin d cos z, sin z), added to the
  command line's --wind; a change takes effect as a first-order lag of time constant SIM_WIND_TC
  (ArduPilot's "time over which wind changes take effect"). SIM_WIND_TURB is the 1-sigma of the
  Gauss-Markov turbulence per axis (simbridge.environment.wind), combined in quadrature with
  --turbulence, whose correlation time it shares (default 2 s; ArduPilot's IIR turbulence is
  much faster, about 0.05 s). ArduPilot's height profile (SIM_WIND_T) is not modelled: the wind
  is the same at every height.
- noise (SIM_BARO_RND, SIM_MAG_RND, SIM_GYR1_RND, SIM_ACC1_RND): Gaussian 1-sigma, combined in
  quadrature with the airframe's sensor noise and drawn from the same draws (ArduPilot draws
  uniform noise on top of perfect sensors; our airframes model their own sensors).
- SIM_GPS1_NOISE: ArduPilot's slow altitude error NOISE sin(0.5 t); glitch and offsets are added to
  the fix; SIM_GPS1_ENABLE 0 delivers no fix (draws still taken: the other sensors are unchanged).
- SIM_BARO_DRIFT: the error grows at this rate from the moment it is set (ArduPilot multiplies by
  the time since boot); SIM_BARO_GLITCH an offset; SIM_BARO_DISABLE / SIM_MAG1_FAIL no samples.
- SIM_GYR1_BIAS_* / SIM_ACC1_BIAS_*: constant biases added to the IMU's (seeded) bias state.
- SIM_BATT_VOLTAGE: resting voltage -> state of charge on the airframe's linear curve (0 or at or
  above full: full); SIM_BATT_CAP_AH: capacity (0: the airframe's, where ArduPilot's 0 means
  unlimited). A change of either re-initialises the charge, as ArduPilot.
"""
from __future__ import annotations

import math
from dataclasses import replace

from sitl import sim_params as schema

_GROUPS = {
    "wind": ("SIM_WIND_SPD", "SIM_WIND_DIR", "SIM_WIND_DIR_Z", "SIM_WIND_TURB", "SIM_WIND_TC"),
    "gps": ("SIM_GPS1_ENABLE", "SIM_GPS1_NUMSATS", "SIM_GPS1_NOISE", "SIM_GPS1_ALT_OFS",
            "SIM_GPS1_GLTCH_X", "SIM_GPS1_GLTCH_Y", "SIM_GPS1_GLTCH_Z"),
    "baro": ("SIM_BARO_RND", "SIM_BARO_DRIFT", "SIM_BARO_GLITCH", "SIM_BARO_DISABLE"),
    "mag": ("SIM_MAG_RND", "SIM_MAG1_OFS_X", "SIM_MAG1_OFS_Y", "SIM_MAG1_OFS_Z", "SIM_MAG1_FAIL"),
    "imu": ("SIM_GYR1_RND", "SIM_ACC1_RND", "SIM_GYR1_BIAS_X", "SIM_GYR1_BIAS_Y",
            "SIM_GYR1_BIAS_Z", "SIM_ACC1_BIAS_X", "SIM_ACC1_BIAS_Y", "SIM_ACC1_BIAS_Z"),
    "battery": ("SIM_BATT_VOLTAGE", "SIM_BATT_CAP_AH"),
}
GROUP_OF = {n: g for g, ns in _GROUPS.items() for n in ns}


def wind_ned(speed: float, dir_deg: float, dir_z_deg: float) -> tuple[float, float, float]:
    """NED air velocity of a wind of `speed` coming from `dir_deg` (true), `dir_z_deg` up."""
    d, z = math.radians(dir_deg), math.radians(dir_z_deg)
    return (-speed * math.cos(d) * math.cos(z), -speed * math.sin(d) * math.cos(z),
            -speed * math.sin(z))


class SimParams:
    """The current SIM_* values of one Simulator and their application."""

    def __init__(self, sim):
        self.sim = sim
        self.values = schema.defaults()
        w, g, b, m, i, bat = sim.wind, sim.gps, sim.baro, sim.mag, sim.imu, sim.battery
        self._base = {"wind": (w.cfg.steady_ned_m_s, w.cfg.turbulence_sigma_m_s),
                      "baro": b.noise_m, "mag": m.noise, "imu": (i.gyro_noise, i.accel_noise),
                      "battery": bat.bm}
        self._imu_bias = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))   # what is folded into the IMU now
        self.applied = 0

    def apply(self, updates: dict, t: float | None = None) -> dict[str, float]:
        """Validate `updates` as a whole (SimParamError: nothing changes), then apply the changed
        ones at sim time `t` (default: now). Returns the names whose value changed."""
        new = schema.validate(updates)
        changed = {n: v for n, v in new.items() if v != self.values[n]}
        self.values.update(changed)
        t = self.sim.time_s if t is None else t
        for group in {GROUP_OF[n] for n in changed}:
            getattr(self, f"_apply_{group}")(t)
        if changed:
            self.applied += 1
        return changed

    def reapply(self) -> None:
        """After Simulator.reset(): the sensors were reset, the parameters still hold."""
        self._imu_bias = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        d = schema.defaults()
        for group, ns in _GROUPS.items():
            if any(self.values[n] != d[n] for n in ns):     # all defaults: reset as before
                getattr(self, f"_apply_{group}")(0.0, reset=True)

    def to_dict(self) -> dict[str, float]:
        return dict(self.values)

    # -- one group each ----------------------------------------------------------------------
    def _apply_wind(self, t: float, reset: bool = False) -> None:
        v, w = self.values, self.sim.wind
        steady0, sigma0 = self._base["wind"]
        add = wind_ned(v["SIM_WIND_SPD"], v["SIM_WIND_DIR"], v["SIM_WIND_DIR_Z"])
        w.set_runtime((steady0[0] + add[0], steady0[1] + add[1], steady0[2] + add[2]),
                      math.hypot(sigma0, v["SIM_WIND_TURB"]), v["SIM_WIND_TC"], snap=reset)
        if reset:
            self.sim.wind_ned = w.steady

    def _apply_gps(self, t: float, reset: bool = False) -> None:
        v, g = self.values, self.sim.gps
        g.enabled = v["SIM_GPS1_ENABLE"] != 0.0
        g.satellites = int(v["SIM_GPS1_NUMSATS"])
        g.sim_alt_noise_m = v["SIM_GPS1_NOISE"]
        g.sim_offset = (v["SIM_GPS1_GLTCH_X"], v["SIM_GPS1_GLTCH_Y"],
                        v["SIM_GPS1_GLTCH_Z"] + v["SIM_GPS1_ALT_OFS"])
        g.sim_active = bool(g.sim_alt_noise_m or any(g.sim_offset))

    def _apply_baro(self, t: float, reset: bool = False) -> None:
        v, b = self.values, self.sim.baro
        b.noise_m = math.hypot(self._base["baro"], v["SIM_BARO_RND"])
        b.enabled = v["SIM_BARO_DISABLE"] == 0.0
        if reset:
            b.sim_err0_m, b.sim_since_s = 0.0, 0.0
        else:                        # keep the accumulated drift continuous across a change
            b.sim_err0_m += b.sim_drift_m_s * (t - b.sim_since_s)
            b.sim_since_s = t
        b.sim_drift_m_s = v["SIM_BARO_DRIFT"]
        b.sim_glitch_m = v["SIM_BARO_GLITCH"]
        b.sim_active = bool(b.sim_err0_m or b.sim_drift_m_s or b.sim_glitch_m)

    def _apply_mag(self, t: float, reset: bool = False) -> None:
        v, m = self.values, self.sim.mag
        m.noise = math.hypot(self._base["mag"], v["SIM_MAG_RND"] * 1e-3)      # mGauss -> gauss
        m.sim_offset = (v["SIM_MAG1_OFS_X"] * 1e-3, v["SIM_MAG1_OFS_Y"] * 1e-3,
                        v["SIM_MAG1_OFS_Z"] * 1e-3)
        m.sim_active = any(m.sim_offset)
        m.enabled = v["SIM_MAG1_FAIL"] == 0.0

    def _apply_imu(self, t: float, reset: bool = False) -> None:
        v, i = self.values, self.sim.imu
        g0, a0 = self._base["imu"]
        i.gyro_noise = math.hypot(g0, math.radians(v["SIM_GYR1_RND"]))
        i.accel_noise = math.hypot(a0, v["SIM_ACC1_RND"])
        gb = (v["SIM_GYR1_BIAS_X"], v["SIM_GYR1_BIAS_Y"], v["SIM_GYR1_BIAS_Z"])
        ab = (v["SIM_ACC1_BIAS_X"], v["SIM_ACC1_BIAS_Y"], v["SIM_ACC1_BIAS_Z"])
        (og, oa) = self._imu_bias
        for k in range(3):           # fold the change into the bias state: no per-frame cost
            if gb[k] != og[k]:
                i.gyro_bias[k] += gb[k] - og[k]
            if ab[k] != oa[k]:
                i.accel_bias[k] += ab[k] - oa[k]
        self._imu_bias = (gb, ab)

    def _apply_battery(self, t: float, reset: bool = False) -> None:
        v, bat = self.values, self.sim.battery
        bm0 = self._base["battery"]
        cap = v["SIM_BATT_CAP_AH"]
        bat.bm = replace(bm0, capacity_mah=cap * 1000.0) if cap > 0.0 else bm0
        volts = v["SIM_BATT_VOLTAGE"]
        bm = bat.bm
        soc = 1.0
        if volts > 0.0:
            cell = volts / bm.cells
            soc = min(1.0, max(0.0, (cell - bm.cell_empty_v) / (bm.cell_full_v - bm.cell_empty_v)))
        bat.consumed_mah = (1.0 - soc) * bm.capacity_mah
        bat.voltage = bm.cells * (bm.cell_empty_v + (bm.cell_full_v - bm.cell_empty_v) * soc)
