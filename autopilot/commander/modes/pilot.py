"""The pilot's modes: MANUAL_CONTROL sticks (x pitch, y roll, z throttle 0..1, r yaw) fly them.

  STABILIZE  sticks -> lean angles (ANGLE_MAX), heading rate, collective thrust (throttle
             centred = hover thrust)
  ALT_HOLD   sticks -> lean angles, heading rate; throttle -> climb rate (PILOT_SPEED_UP/DN
             outside a 10 % dead band around centre), centred = hold the height
  LOITER / POSHOLD  as ALT_HOLD vertically; horizontal sticks -> velocity in the heading frame
             (LOIT_SPEED at full stick), centred = brake to a stop and hold that position
"""
from __future__ import annotations

import math

from autopilot.commander.modes.base import Mode
from autopilot.types import Setpoint, SetpointKind


class Stabilize(Mode):
    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        x, y, z, r = ctx.sticks if ctx.sticks else (0.0, 0.0, None, 0.0)
        yr = self.pilot_yaw(r, dt)
        a = ctx.cfg.angle_max_rad
        thr = z if z is not None else 0.0
        hover = ctx.hover_thrust_norm
        tn = 2 * thr * hover if thr <= 0.5 else hover + (thr - 0.5) * 2 * (1 - hover)
        return Setpoint(ctx.time_s, SetpointKind.ATTITUDE, roll_rad=y * a, pitch_rad=-x * a,
                        yaw_rad=ctx.yaw_sp, yaw_rate_rad_s=yr, thrust_norm=tn)


class AltHold(Mode):
    def climb(self, z: float | None, dt: float) -> float:
        """Throttle stick -> climb rate [m/s, up +]; moves the held height."""
        ctx, cfg = self.ctx, self.ctx.cfg
        thr = z if z is not None else 0.5
        climb = 0.0
        if thr > 0.55:
            climb = (thr - 0.55) / 0.45 * cfg.pilot_speed_up_m_s
        elif thr < 0.45:
            climb = -(0.45 - thr) / 0.45 * cfg.pilot_speed_dn_m_s
        if ctx.landed and climb <= 0:
            ctx.hold_z = ctx.pos()[2]
        ctx.hold_z -= climb * dt
        return climb

    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        x, y, z, r = ctx.sticks if ctx.sticks else (0.0, 0.0, None, 0.0)
        yr = self.pilot_yaw(r, dt)
        climb = self.climb(z, dt)
        a = ctx.cfg.angle_max_rad
        return Setpoint(ctx.time_s, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, ctx.hold_z),
                        vel_ned_m_s=(0.0, 0.0, -climb), roll_rad=y * a, pitch_rad=-x * a,
                        yaw_rad=ctx.yaw_sp, yaw_rate_rad_s=yr)


class Loiter(AltHold):
    def __init__(self, ctx):
        super().__init__(ctx)
        self.moving = False          # the horizontal sticks are out of centre

    def enter(self) -> None:
        self.moving = False

    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        x, y, z, r = ctx.sticks if ctx.sticks else (0.0, 0.0, None, 0.0)
        yr = self.pilot_yaw(r, dt)
        climb = self.climb(z, dt)
        t = ctx.time_s
        if abs(x) > 0.05 or abs(y) > 0.05:
            vmax = ctx.cfg.loiter_speed_m_s
            yaw = ctx.yaw()
            vf, vr = x * vmax, y * vmax
            vn = math.cos(yaw) * vf - math.sin(yaw) * vr
            ve = math.sin(yaw) * vf + math.cos(yaw) * vr
            p = ctx.pos()
            ctx.shaper.reset((p[0], p[1], ctx.hold_z), (vn, ve, 0.0))
            self.moving = True
            return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(p[0], p[1], ctx.hold_z),
                            vel_ned_m_s=(vn, ve, -climb), yaw_rad=ctx.yaw_sp,
                            yaw_rate_rad_s=yr, use_position_xy=False)
        if self.moving:
            self.moving = False
            ctx.hold_here()
        g = ctx.shaper.goal
        ctx.shaper.set_goal((g[0], g[1], ctx.hold_z))
        pos, vel = ctx.shaper.step(dt, ctx.limits())
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(pos[0], pos[1], ctx.hold_z),
                        vel_ned_m_s=(vel[0], vel[1], -climb), yaw_rad=ctx.yaw_sp,
                        yaw_rate_rad_s=yr)


class PosHold(Loiter):
    """ArduCopter's POSHOLD; flown as LOITER here (no separate brake-and-lean phases)."""
