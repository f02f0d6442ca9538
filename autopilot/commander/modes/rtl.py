"""RTL: climb to RTL_ALT (under an enabled altitude fence), return home at RTL_SPEED (0:
WPNAV_SPEED), hover RTL_LOIT_TIME, land, disarm. AUTO's NAV_RETURN_TO_LAUNCH flies the same
phases (`rtl_start`, `rtl_setpoint`); the phase is shared in ModeContext.rtl_phase."""
from __future__ import annotations

from dataclasses import replace

from autopilot.commander.modes.base import Mode
from autopilot.commander.modes.context import ACCEL_LEAD_S, ModeContext
from autopilot.commander.modes.land import land_setpoint
from autopilot.types import Setpoint, SetpointKind


def rtl_start(ctx: ModeContext) -> None:
    ctx.rtl_phase, ctx.rtl_phase_t = "climb", ctx.time_s
    p = ctx.pos()
    ctx.shaper.set_goal((p[0], p[1], min(p[2], ctx.rtl_z())))


def rtl_setpoint(ctx: ModeContext, dt: float) -> Setpoint:
    """One step of the climb / return / loiter phases (the land phase: land_setpoint)."""
    lim = ctx.limits()
    if ctx.cfg.rtl_speed_m_s > 0:
        lim = replace(lim, speed_xy=ctx.cfg.rtl_speed_m_s)
    shaper = ctx.shaper
    pos, vel = shaper.step(dt, lim)
    acc = shaper.accel_ff(ACCEL_LEAD_S)
    if shaper.reached(0.3):
        if ctx.rtl_phase == "climb":
            ctx.rtl_phase, ctx.rtl_phase_t = "return", ctx.time_s
            shaper.set_goal((ctx.home_ned[0], ctx.home_ned[1], shaper.goal[2]))
        elif ctx.rtl_phase == "return":
            ctx.rtl_phase, ctx.rtl_phase_t = "loiter", ctx.time_s
        elif ctx.rtl_phase == "loiter" and \
                ctx.time_s - ctx.rtl_phase_t >= ctx.cfg.rtl_loiter_time_s:
            ctx.rtl_phase = "land"
            ctx.land_detector.reset()
    return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                    accel_ned_m_s2=acc, yaw_rad=ctx.yaw_sp)


class Rtl(Mode):
    needs_home = True

    def enter(self) -> None:
        rtl_start(self.ctx)

    def update(self, dt: float) -> Setpoint:
        if self.ctx.rtl_phase == "land":
            return land_setpoint(self.ctx, dt)
        return rtl_setpoint(self.ctx, dt)

    def landing(self) -> bool:
        return self.ctx.rtl_phase == "land"

    def touchdown(self) -> bool:
        return True
