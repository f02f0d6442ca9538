"""The flight-mode interface (ArduCopter's mode.h shape): one object per mode, entered once,
then updated every step to produce the controller's Setpoint.

A mode does not know its number: the vehicle type's table (commander/mode_table.py) binds a
number, a name and the properties the commander checks to each class.
"""
from __future__ import annotations

from autopilot.commander.modes.context import ModeContext
from autopilot.types import Setpoint
from sitl.geometry import wrap_pi


class Mode:
    # GUIDED-only requests (streamed targets, take-off, go-to, attitude targets) are accepted
    accepts_guided_targets = False
    # a take-off target in progress survives entering this mode (GUIDED, AUTO)
    keeps_takeoff = False
    needs_mission = False           # refused without a stored mission (AUTO)
    needs_home = False              # refused before home is set (RTL)

    def __init__(self, ctx: ModeContext):
        self.ctx = ctx

    def enter(self) -> None:
        """Called once when the vehicle switches into this mode (after the common reset)."""

    def exit(self) -> None:
        """Called once when the vehicle leaves this mode."""

    def update(self, dt: float) -> Setpoint:
        raise NotImplementedError

    def landing(self) -> bool:
        """Descending to land now (EXTENDED_SYS_STATE LANDING)."""
        return False

    def touchdown(self) -> bool:
        """The land detector fired in this mode: True = the landing is complete (disarm)."""
        return False

    def mission_attitude(self) -> tuple[float, float] | None:
        """Roll/pitch the mode asks of a full-attitude vehicle (None: level)."""
        return None

    # ------------------------------------------------------------------ helpers
    def pilot_yaw(self, r: float, dt: float) -> float:
        """The yaw stick as a heading rate (PILOT_Y_RATE at full stick, 5 % dead band)."""
        ctx = self.ctx
        yr = r * ctx.cfg.pilot_yaw_rate_rad_s if abs(r) > 0.05 else 0.0
        ctx.yaw_sp = wrap_pi(ctx.yaw_sp + yr * dt)
        return yr
