"""AUTO: fly the stored mission. commander/mission_exec.py decides what each item means (the
MissionRunner); this flies the current leg with the shared shaper, land detector and RTL phases.
"""
from __future__ import annotations

import math

from autopilot.commander import mission_exec as mx
from autopilot.commander.modes.base import Mode
from autopilot.commander.modes.context import ACCEL_LEAD_S
from autopilot.commander.modes.land import land_setpoint
from autopilot.commander.modes.rtl import rtl_setpoint, rtl_start
from autopilot.types import Setpoint, SetpointKind
from sitl.geometry import wrap_pi


class Auto(Mode):
    keeps_takeoff = True
    needs_mission = True

    def enter(self) -> None:
        m = self.ctx.mission
        if m.state == mx.NOT_STARTED:
            m.start()
        else:
            m.resume()

    def exit(self) -> None:
        self.ctx.mission.pause()

    # ------------------------------------------------------------------ landing
    def landing(self) -> bool:
        leg = self.ctx.mission.leg
        return leg is not None and (
            (leg.command == mx.NAV_LAND and leg.target is None) or
            (leg.command == mx.NAV_RTL and self.ctx.rtl_phase == "land"))

    def touchdown(self) -> bool:
        if not self.landing():
            return False
        ctx = self.ctx
        ctx.mission.finish_leg()
        ctx.mission.begin_leg(ctx.time_s, ctx.origin, ctx.home_ned, ctx.pos(),
                              ctx.cfg.wpnav_radius_m)
        return True

    def mission_attitude(self) -> tuple[float, float] | None:
        """DO_MOUNT_CONTROL roll/pitch, airborne and not on a landing leg."""
        ctx = self.ctx
        mis = ctx.mission.attitude
        leg = ctx.mission.leg
        if mis is None or ctx.landed or (leg is not None and
                                         leg.command in (mx.NAV_LAND, mx.NAV_RTL)):
            return None
        return (mis[0], mis[1])

    # ------------------------------------------------------------------ per step
    def _hold(self, dt: float) -> Setpoint:
        ctx = self.ctx
        pos, vel = ctx.shaper.step(dt, ctx.limits())
        return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=ctx.shaper.accel_ff(ACCEL_LEAD_S), yaw_rad=ctx.yaw_sp)

    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        r = ctx.mission
        t = ctx.time_s
        if r.state != mx.ACTIVE:
            return self._hold(dt)
        if r.leg is None:
            r.begin_leg(t, ctx.origin, ctx.home_ned, ctx.pos(), ctx.cfg.wpnav_radius_m)
            self._apply_side_effects()
            if r.leg is None:                                   # plan complete: hold here
                ctx.say(6, "Mission complete")
                ctx.hold_here()
                return self._hold(dt)
            self._start_leg(r.leg)
        leg = r.leg
        p = ctx.pos()
        c = leg.command
        if c == mx.NAV_TAKEOFF:
            if abs(p[2] - leg.target[2]) < 0.3:
                ctx.takeoff_alt_ned = None
                r.finish_leg()
            return self._hold(dt)
        if c == mx.NAV_RTL:
            return land_setpoint(ctx, dt) if ctx.rtl_phase == "land" else rtl_setpoint(ctx, dt)
        if c == mx.NAV_LAND:
            if leg.target is not None:                         # first fly over the point
                if math.hypot(p[0] - leg.target[0], p[1] - leg.target[1]) < 0.5 \
                        and ctx.shaper.reached(0.3):
                    leg.target = None
                    ctx.land_detector.reset()
                return self._hold(dt)
            return land_setpoint(ctx, dt)
        if c == mx.NAV_LOITER_TURNS:
            return self._circle(dt, leg)
        # waypoint / loiter / delay
        if r.roi is not None:
            ctx.face(r.roi)
        dh = math.hypot(p[0] - leg.target[0], p[1] - leg.target[1])
        inside = dh <= leg.radius and abs(p[2] - leg.target[2]) <= max(1.0, leg.radius)
        if leg.hold_s <= 0.0 and c == mx.NAV_WAYPOINT:
            if inside:
                r.finish_leg()
        elif inside and (leg.arrived_t is not None or ctx.shaper.reached(0.2)
                         or c in (mx.NAV_DELAY, mx.CONDITION_DELAY)):
            if leg.arrived_t is None:
                leg.arrived_t = t
            elif t - leg.arrived_t >= leg.hold_s:
                r.finish_leg()
        return self._hold(dt)

    def _start_leg(self, leg) -> None:
        ctx = self.ctx
        c = leg.command
        p = ctx.pos()
        if c == mx.NAV_TAKEOFF:
            if ctx.landed:
                ctx.takeoff_alt_ned = leg.target[2]
                ctx.shaper.reset(p)
            ctx.shaper.set_goal(leg.target)
        elif c == mx.NAV_RTL:
            rtl_start(ctx)
        elif c == mx.NAV_LAND:
            if leg.target is not None:
                ctx.shaper.set_goal(leg.target)
            ctx.land_detector.reset()
        elif c == mx.NAV_LOITER_TURNS:
            ce = leg.target
            leg.angle0 = math.atan2(p[1] - ce[1], p[0] - ce[0])
            leg.angle = 0.0
            ctx.shaper.set_goal((ce[0] + leg.circle_r * math.cos(leg.angle0),
                                 ce[1] + leg.circle_r * math.sin(leg.angle0), ce[2]))
        elif leg.target is not None:
            att = ctx.mission.attitude
            fixed_yaw = ctx.caps.full_attitude and att is not None and att[2] is not None
            if ctx.mission.roi is None and c == mx.NAV_WAYPOINT and not fixed_yaw and \
                    math.hypot(leg.target[0] - p[0], leg.target[1] - p[1]) > 3.0:
                ctx.face(leg.target)                 # WP_YAW_BEHAVIOR 2: face next waypoint
            ctx.shaper.set_goal(leg.target)

    def _circle(self, dt: float, leg) -> Setpoint:
        """NAV_LOITER_TURNS: reach the circle, then move the reference around it."""
        ctx = self.ctx
        ce, rad = leg.target, leg.circle_r
        if leg.arrived_t is None:
            if ctx.shaper.reached(0.3):
                leg.arrived_t = ctx.time_s
            return self._hold(dt)
        v = min(ctx.limits().speed_xy, math.sqrt(ctx.cfg.wpnav_accel_m_s2 * rad))
        w = v / rad
        leg.angle += w * dt
        a = leg.angle0 + leg.angle
        pos = (ce[0] + rad * math.cos(a), ce[1] + rad * math.sin(a), ce[2])
        vel = (-rad * w * math.sin(a), rad * w * math.cos(a), 0.0)
        acc = (-rad * w * w * math.cos(a), -rad * w * w * math.sin(a), 0.0)
        ctx.yaw_sp = wrap_pi(a + math.pi / 2)
        ctx.shaper.reset(pos, vel)
        if leg.angle >= 2 * math.pi * leg.turns:
            ctx.shaper.reset(pos)
            ctx.mission.finish_leg()
        return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=acc, yaw_rad=ctx.yaw_sp, yaw_rate_rad_s=w)

    def _apply_side_effects(self) -> None:
        ctx = self.ctx
        r = ctx.mission
        if r.speed is not None:
            ctx.speed_xy_override = r.speed
            r.speed = None
        if r.home_request is not None:
            req, r.home_request = r.home_request, None
            ctx.set_home(None if req == "here" else req, lock=False)   # a mission's: unlocked
        if r.yaw_cmd is not None:
            yaw, rel, direction = r.yaw_cmd
            r.yaw_cmd = None
            ctx.yaw_sp = wrap_pi(ctx.yaw_sp + direction * yaw) if rel else wrap_pi(yaw)
        if r.servo_cmds:
            cmds, r.servo_cmds = r.servo_cmds, []
            for ch, pwm in cmds:
                res = ctx.set_servo(ch, pwm)
                if res.result != 0:
                    ctx.say(4, f"Mission: set servo {ch} {pwm:g}: {res.reason}")
        if r.attitude_yaw_cmd is not None:
            # DO_MOUNT_CONTROL yaw (full-attitude vehicles; roll/pitch: full_pose.py)
            yaw, r.attitude_yaw_cmd = r.attitude_yaw_cmd, None
            if ctx.caps.full_attitude:
                ctx.yaw_sp = wrap_pi(yaw)
