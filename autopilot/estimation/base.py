"""Estimator interface: one SensorFrame in, one Estimate out, per lockstep frame."""
from __future__ import annotations

import math
from abc import ABC, abstractmethod

from autopilot.types import Estimate, SensorFrame


def param_or_default(params, name: str, defaults: dict) -> float:
    """A finite number from a parameter store (or dict) for `name`, else `defaults[name]`
    (estimators work with stores that do not know their parameters yet, and with None)."""
    if params is not None:
        try:
            if name in params:
                v = float(params[name])
                if math.isfinite(v):
                    return v
        except (TypeError, ValueError, KeyError):
            pass
    return defaults[name]


class Estimator(ABC):
    """The estimator stage's contract."""
    name: str = "base"
    param_prefixes: tuple[str, ...] = ()      # parameters whose change calls configure()

    @abstractmethod
    def update(self, frame: SensorFrame) -> Estimate:
        """Fold in this frame's data and return the current state estimate."""

    def reset(self) -> None:
        """Forget all state (e.g. after a reboot)."""

    def configure(self, params) -> None:
        """Re-read this estimator's parameters (those under `param_prefixes`)."""

    def idle_work(self) -> None:
        """Work the loop runs while the physics steps (e.g. the EKF's covariance prediction)."""

    def health(self) -> dict[str, bool]:
        """Which parts of the estimate can be trusted: keys 'attitude', 'position', 'gps'."""
        return {"attitude": True, "position": True, "gps": True}

    def report(self) -> dict:
        """Filter status for EKF_STATUS_REPORT / ESTIMATOR_STATUS: 'flags' (EKF_STATUS_FLAGS),
        test ratios ('velocity_variance', 'pos_horiz_variance', 'pos_vert_variance',
        'compass_variance', 'terrain_alt_variance'; < 1 is healthy) and 'sigma' (1-sigma
        'pos', 'vel', 'att' triples). Filters without covariance report flags only."""
        h = self.health()
        flags = 0
        if h.get("attitude"):
            flags |= 1
        if h.get("position"):
            flags |= 2 | 4 | 8 | 16 | 32 | 256 | 512
        if not flags:
            flags = 1024                     # EKF_UNINITIALIZED
        return {"flags": flags, "velocity_variance": 0.0, "pos_horiz_variance": 0.0,
                "pos_vert_variance": 0.0, "compass_variance": 0.0, "terrain_alt_variance": 0.0,
                "sigma": None}
