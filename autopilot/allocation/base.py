"""Allocator interface: a body wrench in, per-channel actuator commands out (+ saturation)."""
from __future__ import annotations

from abc import ABC, abstractmethod

from autopilot.types import ActuatorCommand, Estimate, Wrench


class Allocator(ABC):
    @abstractmethod
    def allocate(self, wrench: Wrench, est: Estimate, armed: bool) -> ActuatorCommand:
        """Turn the wrench into rotor speeds / servo angles, reporting saturation."""

    @abstractmethod
    def idle(self, time_s: float, armed: bool) -> ActuatorCommand:
        """Motors stopped (disarmed) or at spin-arm idle (armed, on the ground)."""
