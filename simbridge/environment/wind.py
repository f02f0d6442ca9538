"""Wind at the vehicle: steady NED vector plus seeded turbulence, zero by default.

Turbulence is a first-order Gauss-Markov process per NED axis (the Dryden spectrum's low-order
shape): w_{k+1} = a w_k + sigma sqrt(1 - a^2) n_k, a = exp(-dt / T), n_k ~ N(0, 1), so the
stationary standard deviation is sigma and the correlation time is T. Updated once per frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class WindConfig:
    steady_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    turbulence_sigma_m_s: float = 0.0
    turbulence_time_s: float = 2.0


class Wind:
    def __init__(self, cfg: WindConfig, normals):
        """`normals()` returns one N(0,1) draw (the simulator's single seeded stream)."""
        if cfg.turbulence_sigma_m_s < 0 or cfg.turbulence_time_s <= 0:
            raise ValueError("turbulence sigma must be >= 0 and its time constant > 0")
        self.cfg = cfg
        self._normal = normals
        self.gust = [0.0, 0.0, 0.0]
        self._dt = -1.0
        self._a = self._b = 0.0

    def reset(self) -> None:
        self.gust = [0.0, 0.0, 0.0]

    def update(self, dt: float) -> tuple[float, float, float]:
        """Advance the turbulence by dt and return the wind NED [m/s]."""
        sigma = self.cfg.turbulence_sigma_m_s
        s = self.cfg.steady_ned_m_s
        if sigma == 0.0:
            return s
        if dt != self._dt:
            self._dt = dt
            self._a = math.exp(-dt / self.cfg.turbulence_time_s)
            self._b = sigma * math.sqrt(1.0 - self._a * self._a)
        a, b, n, g = self._a, self._b, self._normal, self.gust
        g[0] = a * g[0] + b * n()
        g[1] = a * g[1] + b * n()
        g[2] = a * g[2] + b * n()
        return s[0] + g[0], s[1] + g[1], s[2] + g[2]
