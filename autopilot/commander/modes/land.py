"""LAND: descend (LAND_SPEED_HIGH or WPNAV_SPEED_DN above LAND_ALT_LOW, LAND_SPEED below it),
hold the horizontal position, disarm on touchdown. Without a position estimate: level, hold
the heading, descend at LAND_SPEED (ArduPilot's LAND without GPS). RTL and AUTO's NAV_LAND /
NAV_RETURN_TO_LAUNCH end with the same descent (`land_setpoint`)."""
from __future__ import annotations

from autopilot.commander.modes.base import Mode
from autopilot.commander.modes.context import ModeContext
from autopilot.types import Setpoint, SetpointKind


def land_setpoint(ctx: ModeContext, dt: float) -> Setpoint:
    cfg = ctx.cfg
    p = ctx.pos()
    if not ctx.est_health.get("position", False):
        return Setpoint(ctx.time_s, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, p[2]),
                        vel_ned_m_s=(0.0, 0.0, cfg.land_speed_m_s), yaw_rad=ctx.yaw_sp,
                        use_position_z=False)
    alt = ctx.home_ned[2] - p[2]
    high_speed = cfg.land_speed_high_m_s or cfg.wpnav_speed_dn_m_s
    speed = high_speed if alt > cfg.land_alt_low_m else cfg.land_speed_m_s
    g = ctx.shaper.goal
    ctx.shaper.set_goal((g[0], g[1], p[2]))
    pos, vel = ctx.shaper.step(dt, ctx.limits())
    return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=(pos[0], pos[1], p[2]),
                    vel_ned_m_s=(vel[0], vel[1], speed), yaw_rad=ctx.yaw_sp,
                    use_position_z=False)


class Land(Mode):
    def enter(self) -> None:
        self.ctx.land_detector.reset()

    def update(self, dt: float) -> Setpoint:
        return land_setpoint(self.ctx, dt)

    def landing(self) -> bool:
        return True

    def touchdown(self) -> bool:
        return True
