"""The single source of randomness of a simulation run, and sample-rate schedules."""
from __future__ import annotations

import math

import numpy as np


class NormalStream:
    """Standard-normal draws from one seeded numpy Generator, handed out as Python floats.

    Draws are generated in fixed-size blocks (cheap per call); the sequence depends only on the
    seed and the number of draws taken, so a run is reproducible bit for bit.
    """
    BLOCK = 4096

    def __init__(self, seed: int):
        self.seed = int(seed)
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.default_rng(self.seed)
        self._buf: list[float] = []
        self._i = 0

    def __call__(self) -> float:
        if self._i >= len(self._buf):
            self._buf = self._rng.standard_normal(self.BLOCK).tolist()
            self._i = 0
        x = self._buf[self._i]
        self._i += 1
        return x

    def take(self, k: int) -> list[float]:
        """k draws at once (the same values k calls would give)."""
        i = self._i
        if i + k > len(self._buf):
            return [self() for _ in range(k)]
        self._i = i + k
        return self._buf[i:i + k]


class RateSchedule:
    """Samples at t = k / rate (k = 0, 1, ...); `due(t)` is true once per sample time reached."""

    def __init__(self, rate_hz: float):
        if not rate_hz > 0:
            raise ValueError(f"sensor rate must be > 0, got {rate_hz}")
        self.period = 1.0 / rate_hz
        self.next_k = 0

    def reset(self) -> None:
        self.next_k = 0

    def due(self, t: float) -> bool:
        if t + 1e-9 < self.next_k * self.period:
            return False
        self.next_k = int(math.floor(t / self.period + 1e-9)) + 1
        return True
