"""Controller contract: (estimate, setpoint, last allocation status) -> body wrench."""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from autopilot.types import NO_ALLOCATION_STATUS, AllocatorStatus, Estimate, Quat, Setpoint, Vec3, Wrench


@runtime_checkable
class Controller(Protocol):
    param_prefixes: tuple[str, ...]          # parameters whose change calls configure()
    accepts_full_attitude: bool              # tracks q_ned_frd independently of the force
    last_attitude_target: Vec3               # (roll, pitch, yaw) tracked this step [rad]
    last_thrust_n: float                     # |force| demanded this step (0 when idle)

    def configure(self, params) -> None:
        """Re-read the gains from a parameter store."""

    def reset(self) -> None:
        """Forget integrator and filter state."""

    def update(self, est: Estimate, sp: Setpoint,
               alloc: AllocatorStatus = NO_ALLOCATION_STATUS) -> Wrench:
        """The wrench for this step; `alloc` is the previous step's allocation status (its
        saturation freezes the integrators: anti-windup)."""

    def attitude_target_q(self) -> Quat:
        """The attitude tracked this step as q_ned_frd (for ATTITUDE_TARGET, on demand)."""
