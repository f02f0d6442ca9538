"""GPS: a fix sampled every 1/gps_rate_hz and delivered gps_latency_s later.

A sample taken at t (noisy NED position and velocity, white noise per axis) is converted to
lat/lon/alt with sitl.geo.ned_to_geodetic from the home origin and delivered in the first frame
at or after t + latency, with time_s = t (time of validity). 3D fix, 12 satellites;
eph/epv report the configured 1-sigma horizontal/vertical noise.
Faults (simbridge.faults, `self.faults`): lost = nothing taken is queued and nothing queued is
delivered; degraded = the same draws scaled by noise_scale, the configured fix type/satellites.
Run-time SIM_GPS1_* parameters (simbridge.sim_params): `enabled` False acts as lost; glitch/offset
and ArduPilot's slow altitude error are added to the fix; `satellites` is the reported count.
"""
from __future__ import annotations

import math
from collections import deque

from sitl.geo import GeoOrigin, ned_to_geodetic
from simbridge.sensors.noise import RateSchedule


class Gps:
    def __init__(self, sensors: dict, normals, home: GeoOrigin):
        self._n = normals
        self.home = home
        self.latency = sensors.get("gps_latency_s", 0.0)
        self.noise_h = sensors.get("gps_noise_h_m", 0.0)
        self.noise_v = sensors.get("gps_noise_v_m", 0.0)
        self.noise_vel = sensors.get("gps_vel_noise_m_s", 0.0)
        self.schedule = RateSchedule(sensors.get("gps_rate_hz", 5.0))
        self._queue: deque = deque()
        self.faults = None            # simbridge.faults.FaultState (set by the Simulator)
        # run-time SIM_GPS1_* (simbridge.sim_params, set on change)
        self.enabled = True
        self.satellites = 12
        self.sim_active = False       # any of the two below non-zero
        self.sim_alt_noise_m = 0.0    # SIM_GPS1_NOISE: altitude error NOISE sin(0.5 t)
        self.sim_offset = (0.0, 0.0, 0.0)   # lat [deg], lon [deg], alt [m] added to the fix

    def reset(self) -> None:
        self.schedule.reset()
        self._queue.clear()

    def sample(self, t: float, pos_ned, vel_ned) -> dict | None:
        """Take a sample if one is due; return the newest fix whose delivery time has come."""
        f = self.faults.gps if self.faults is not None else None
        if self.schedule.due(t):
            n, sh, sv, svel = self._n, self.noise_h, self.noise_v, self.noise_vel
            fix_type, sats = 3, self.satellites
            if f is not None and f.mode == "degraded":
                k = f.noise_scale
                sh, sv, svel, fix_type, sats = k * sh, k * sv, k * svel, f.fix_type, f.satellites
            lat, lon, alt = ned_to_geodetic(self.home, pos_ned[0] + sh * n(),
                                            pos_ned[1] + sh * n(), pos_ned[2] + sv * n())
            if self.sim_active:
                o = self.sim_offset
                lat, lon = lat + o[0], lon + o[1]
                alt += o[2] + self.sim_alt_noise_m * math.sin(0.5 * t)
            fix = {"time_s": t, "lat_deg": lat, "lon_deg": lon, "alt_amsl_m": alt,
                   "vel_ned_m_s": [vel_ned[0] + svel * n(), vel_ned[1] + svel * n(),
                                   vel_ned[2] + svel * n()],
                   "fix_type": fix_type, "satellites": sats, "eph_m": sh, "epv_m": sv}
            if (f is None or f.mode != "lost") and self.enabled:
                self._queue.append((t + self.latency, fix))
        out = None
        q = self._queue
        while q and q[0][0] <= t + 1e-9:
            out = q.popleft()[1]
        if (f is not None and f.mode == "lost") or not self.enabled:
            return None
        return out
