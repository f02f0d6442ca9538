"""Wind at the vehicle: steady NED vector plus seeded turbulence, zero by default.

Turbulence is a first-order Gauss-Markov process per NED axis (the Dryden spectrum's low-order
shape): w_{k+1} = a w_k + sigma sqrt(1 - a^2) n_k, a = exp(-dt / T), n_k ~ N(0, 1), so the
stationary standard deviation is sigma and the correlation time is T. Updated once per frame.

Discrete gusts (`Gust`, simbridge --gust N,E,D@T[:DURATION]): the "1 - cosine" shape of the
airworthiness standards (MIL-F-8785C §3.7.4, CS-23.341), v(t) = peak (1 - cos(2 pi (t - t0)/D))/2
for t0 <= t <= t0 + D, added to the steady wind and the turbulence, at the frame's middle time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Gust:
    start_s: float
    duration_s: float
    peak_ned_m_s: tuple[float, float, float]

    def at(self, t: float) -> float:
        """The gust's shape factor (0..1) at time t."""
        x = (t - self.start_s) / self.duration_s
        if not 0.0 <= x <= 1.0:
            return 0.0
        return 0.5 * (1.0 - math.cos(2.0 * math.pi * x))


@dataclass(frozen=True)
class WindConfig:
    steady_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence_sigma_m_s: float = 0.0
    turbulence_time_s: float = 2.0
    gusts: tuple[Gust, ...] = ()


class Wind:
    def __init__(self, cfg: WindConfig, normals):
        """`normals()` returns one N(0,1) draw (the simulator's single seeded stream)."""
        if cfg.turbulence_sigma_m_s < 0 or cfg.turbulence_time_s <= 0:
            raise ValueError("turbulence sigma must be >= 0 and its time constant > 0")
        self.cfg = cfg
        self._normal = normals
        self.gust = [0.0, 0.0, 0.0]
        self.time_s = 0.0
        if any(g.duration_s <= 0 for g in cfg.gusts):
            raise ValueError("a gust's duration must be > 0")
        self._dt = -1.0
        self._a = self._b = 0.0
        # what update() uses: the config's, or the run-time SIM_WIND_* (simbridge.sim_params)
        self.steady, self.sigma, self.tau = (cfg.steady_ned_m_s, cfg.turbulence_sigma_m_s,
                                             cfg.turbulence_time_s)
        self.target = self.steady        # the steady wind `steady` moves to (set_runtime)
        self.change_tc = 0.0             # ... with this first-order time constant [s]

    def set_runtime(self, steady_ned_m_s, sigma_m_s: float, change_tc_s: float = 0.0,
                    snap: bool = False) -> None:
        """New steady wind and turbulence sigma (applied on change; the turbulence state and its
        correlation time carry on). The steady wind moves to the new value as a first-order lag
        of time constant `change_tc_s` (ArduPilot's SIM_WIND_TC), s += (1 - exp(-dt/tc))
        (target - s) per frame, or at once when `snap` or tc is 0."""
        if sigma_m_s < 0 or change_tc_s < 0:
            raise ValueError("turbulence sigma and the change time constant must be >= 0")
        self.target = tuple(float(x) for x in steady_ned_m_s)
        self.change_tc = float(change_tc_s)
        if snap or self.change_tc == 0.0:
            self.steady = self.target
        if float(sigma_m_s) != self.sigma:
            self.sigma = float(sigma_m_s)
            self._dt = -1.0              # recompute the discrete coefficients

    def reset(self) -> None:
        self.gust = [0.0, 0.0, 0.0]
        self.time_s = 0.0

    def update(self, dt: float) -> tuple[float, float, float]:
        """Advance the turbulence by dt and return the wind NED [m/s]."""
        sigma = self.sigma
        s = self.steady
        if s != self.target:             # a run-time change taking effect (set_runtime)
            k = 1.0 - math.exp(-dt / self.change_tc)
            tg = self.target
            s = (s[0] + k * (tg[0] - s[0]), s[1] + k * (tg[1] - s[1]), s[2] + k * (tg[2] - s[2]))
            if max(abs(tg[0] - s[0]), abs(tg[1] - s[1]), abs(tg[2] - s[2])) < 1e-6:
                s = tg
            self.steady = s
        if self.cfg.gusts:
            t = self.time_s + 0.5 * dt
            self.time_s += dt
            add = [0.0, 0.0, 0.0]
            for gu in self.cfg.gusts:
                k = gu.at(t)
                if k:
                    add = [a + k * p for a, p in zip(add, gu.peak_ned_m_s)]
            s = (s[0] + add[0], s[1] + add[1], s[2] + add[2])
        if sigma == 0.0:
            return s
        if dt != self._dt:
            self._dt = dt
            self._a = math.exp(-dt / self.tau)
            self._b = sigma * math.sqrt(1.0 - self._a * self._a)
        a, b, n, g = self._a, self._b, self._normal, self.gust
        g[0] = a * g[0] + b * n()
        g[1] = a * g[1] + b * n()
        g[2] = a * g[2] + b * n()
        return s[0] + g[0], s[1] + g[1], s[2] + g[2]
