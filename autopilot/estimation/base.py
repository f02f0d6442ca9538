"""Estimator interface: one SensorFrame in, one Estimate out, per lockstep frame."""
from __future__ import annotations

from abc import ABC, abstractmethod

from autopilot.types import Estimate, SensorFrame


class Estimator(ABC):
    name: str = "base"

    @abstractmethod
    def update(self, frame: SensorFrame) -> Estimate:
        """Fold in this frame's data and return the current state estimate."""

    def reset(self) -> None:
        """Forget all state (e.g. after a reboot)."""

    def health(self) -> dict[str, bool]:
        """Which parts of the estimate can be trusted: keys 'attitude', 'position', 'gps'."""
        return {"attitude": True, "position": True, "gps": True}
