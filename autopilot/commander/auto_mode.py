"""AUTO half of the Commander (a mixin: it uses the Commander's state and shaper).

mission_exec.py decides what each mission item means; this flies it with the Commander's
target shaper, land detector and RTL phases.
"""
from __future__ import annotations

import math

from autopilot.commander import geofence as gf
from autopilot.commander import mission_exec as mx
from autopilot.types import Setpoint, SetpointKind
from autopilot.vehicle_api import CommandResult, CopterMode, MavResult
from sitl.geometry import wrap_pi

ACCEL_LEAD_S = 0.15           # jerk lead on the acceleration feed-forward (attitude loop lag)


class AutoMixin:
    def _plan_changed(self, mission_type: int) -> None:
        if mission_type == 1 and self.missions is not None:
            self.fence = gf.build_fence(self.missions.items(1), self.origin)
            for w in self.fence.warnings:
                self.say(4, f"Fence: {w}")
        if mission_type != 0 or self.missions is None:
            return
        was_active = self.mission.state == mx.ACTIVE
        seq = self.mission.seq
        self.mission.load(self.missions.items(0))
        if was_active and self.mission.has_mission():
            self.mission.start(min(max(seq, 1), len(self.mission.items) - 1))
        elif self.mode == CopterMode.AUTO:
            self._enter_mode(CopterMode.LOITER)

    def mission_set_current(self, seq: int) -> CommandResult:
        try:
            seq = int(seq)
        except (TypeError, ValueError, OverflowError):
            return CommandResult(MavResult.DENIED, "Mission: bad item number")
        if not self.mission.set_current(seq):
            return CommandResult(MavResult.DENIED, f"Mission: no item {seq}")
        if self.mode == CopterMode.AUTO:
            self.mission.state = mx.ACTIVE
        return CommandResult.ok()

    def mission_start(self, first: int, last: int) -> CommandResult:
        if not self.mission.has_mission():
            return CommandResult(MavResult.DENIED, "Mission: no mission")
        if not self.est_health.get("position", False):
            return CommandResult(MavResult.DENIED, "Mission: requires position")
        try:
            first = int(first) if first == first else 0
        except (TypeError, ValueError, OverflowError):
            first = 0
        if first < 0 or first >= len(self.mission.items):
            return CommandResult(MavResult.DENIED, f"Mission: no item {first}")
        if self.mode != CopterMode.AUTO:
            self._enter_mode(CopterMode.AUTO)
        self.mission.start(first)
        return CommandResult.ok()

    def drain_mission_reached(self) -> list[int]:
        return self.mission.drain_reached()

    def _auto_landing(self) -> bool:
        leg = self.mission.leg
        return self.mode == CopterMode.AUTO and leg is not None and (
            (leg.command == mx.NAV_LAND and leg.target is None) or
            (leg.command == mx.NAV_RTL and self._rtl_phase == "land"))

    def _hold_setpoint(self, dt: float) -> Setpoint:
        pos, vel = self.shaper.step(dt, self._limits())
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=self.shaper.accel_ff(ACCEL_LEAD_S), yaw_rad=self._yaw_sp)

    def _auto_setpoint(self, dt: float) -> Setpoint:
        """AUTO: fly the current leg of the mission (see mission_exec.py)."""
        r = self.mission
        t = self.time_s
        if r.state != mx.ACTIVE:
            return self._hold_setpoint(dt)
        if r.leg is None:
            r.begin_leg(t, self.origin, self.home_ned, self._pos(), self.p["WPNAV_RADIUS"] / 100.0)
            self._apply_mission_side_effects()
            if r.leg is None:                                   # plan complete: hold here
                self.say(6, "Mission complete")
                self._enter_position_hold()
                return self._hold_setpoint(dt)
            self._start_leg(r.leg)
        leg = r.leg
        p = self._pos()
        c = leg.command
        if c == mx.NAV_TAKEOFF:
            if abs(p[2] - leg.target[2]) < 0.3:
                self._takeoff_alt_ned = None
                r.finish_leg()
            return self._hold_setpoint(dt)
        if c == mx.NAV_RTL:
            return self._land_setpoint(dt) if self._rtl_phase == "land" else self._rtl_setpoint(dt)
        if c == mx.NAV_LAND:
            if leg.target is not None:                         # first fly over the point
                if math.hypot(p[0] - leg.target[0], p[1] - leg.target[1]) < 0.5 \
                        and self.shaper.reached(0.3):
                    leg.target = None
                    self.land_detector.reset()
                return self._hold_setpoint(dt)
            return self._land_setpoint(dt)
        if c == mx.NAV_LOITER_TURNS:
            return self._circle_setpoint(dt, leg)
        # waypoint / loiter / delay
        if r.roi is not None:
            self._face(r.roi)
        dh = math.hypot(p[0] - leg.target[0], p[1] - leg.target[1])
        inside = dh <= leg.radius and abs(p[2] - leg.target[2]) <= max(1.0, leg.radius)
        if leg.hold_s <= 0.0 and c == mx.NAV_WAYPOINT:
            if inside:
                r.finish_leg()
        elif inside and (leg.arrived_t is not None or self.shaper.reached(0.2)
                         or c in (mx.NAV_DELAY, mx.CONDITION_DELAY)):
            if leg.arrived_t is None:
                leg.arrived_t = t
            elif t - leg.arrived_t >= leg.hold_s:
                r.finish_leg()
        return self._hold_setpoint(dt)

    def _start_leg(self, leg) -> None:
        c = leg.command
        p = self._pos()
        if c == mx.NAV_TAKEOFF:
            if self.landed:
                self._takeoff_alt_ned = leg.target[2]
                self.shaper.reset(p)
            self.shaper.set_goal(leg.target)
        elif c == mx.NAV_RTL:
            self._rtl_phase, self._rtl_phase_t = "climb", self.time_s
            z_rtl = self._rtl_z()
            self.shaper.set_goal((p[0], p[1], min(p[2], z_rtl)))
        elif c == mx.NAV_LAND:
            if leg.target is not None:
                self.shaper.set_goal(leg.target)
            self.land_detector.reset()
        elif c == mx.NAV_LOITER_TURNS:
            ce = leg.target
            leg.angle0 = math.atan2(p[1] - ce[1], p[0] - ce[0])
            leg.angle = 0.0
            self.shaper.set_goal((ce[0] + leg.circle_r * math.cos(leg.angle0),
                                  ce[1] + leg.circle_r * math.sin(leg.angle0), ce[2]))
        elif leg.target is not None:
            att = self.mission.attitude
            fixed_yaw = self._omni and att is not None and att[2] is not None
            if self.mission.roi is None and c == mx.NAV_WAYPOINT and not fixed_yaw and \
                    math.hypot(leg.target[0] - p[0], leg.target[1] - p[1]) > 3.0:
                self._face(leg.target)               # WP_YAW_BEHAVIOR 2: face next waypoint
            self.shaper.set_goal(leg.target)

    def _circle_setpoint(self, dt: float, leg) -> Setpoint:
        """NAV_LOITER_TURNS: reach the circle, then move the reference around it."""
        ce, rad = leg.target, leg.circle_r
        if leg.arrived_t is None:
            if self.shaper.reached(0.3):
                leg.arrived_t = self.time_s
            return self._hold_setpoint(dt)
        v = min(self._limits().speed_xy, math.sqrt(self.p["WPNAV_ACCEL"] / 100.0 * rad))
        w = v / rad
        leg.angle += w * dt
        a = leg.angle0 + leg.angle
        pos = (ce[0] + rad * math.cos(a), ce[1] + rad * math.sin(a), ce[2])
        vel = (-rad * w * math.sin(a), rad * w * math.cos(a), 0.0)
        acc = (-rad * w * w * math.cos(a), -rad * w * w * math.sin(a), 0.0)
        self._yaw_sp = wrap_pi(a + math.pi / 2)
        self.shaper.reset(pos, vel)
        if leg.angle >= 2 * math.pi * leg.turns:
            self.shaper.reset(pos)
            self.mission.finish_leg()
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=acc, yaw_rad=self._yaw_sp, yaw_rate_rad_s=w)

    def _face(self, target) -> None:
        p = self._pos()
        if math.hypot(target[0] - p[0], target[1] - p[1]) > 1.0:
            self._yaw_sp = math.atan2(target[1] - p[1], target[0] - p[0])

    def _apply_mission_side_effects(self) -> None:
        r = self.mission
        if r.speed is not None:
            self._speed_xy_override = r.speed
            r.speed = None
        if r.home_request is not None:
            req, r.home_request = r.home_request, None
            self.set_home(None if req == "here" else req, lock=False)   # a mission's: unlocked
        if r.yaw_cmd is not None:
            yaw, rel, direction = r.yaw_cmd
            r.yaw_cmd = None
            self._yaw_sp = wrap_pi(self._yaw_sp + direction * yaw) if rel else wrap_pi(yaw)
        if r.attitude_yaw_cmd is not None:
            # DO_MOUNT_CONTROL yaw (omnidirectional airframes; roll/pitch: full_pose.py)
            yaw, r.attitude_yaw_cmd = r.attitude_yaw_cmd, None
            if self._omni:
                self._yaw_sp = wrap_pi(yaw)
