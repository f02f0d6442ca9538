"""AUTO: runs the MISSION plan item by item (ArduCopter semantics, simplified where noted).

Item 0 is home (ArduPilot convention) and is never flown. NAV items fly; the DO/CONDITION items
that follow a NAV item run when the vehicle moves on to them:
  NAV_WAYPOINT 16     fly to it; reached inside param2 (acceptance radius, 0 = WPNAV_RADIUS);
                      param1 = hold time [s] (0 = pass through without stopping)
  NAV_LOITER_UNLIM 17 fly to it and hold forever
  NAV_LOITER_TURNS 18 circle param1 turns of radius param3 (default 10 m) around it
  NAV_LOITER_TIME 19  fly to it and hold param1 seconds
  NAV_RETURN_TO_LAUNCH 20  RTL behaviour inside AUTO (climb, return, land, disarm)
  NAV_LAND 21         fly to it (if it has a position), descend, disarm: mission complete
  NAV_TAKEOFF 22      climb to its altitude above the current position
  NAV_DELAY 93        hold param1 seconds
  DO_JUMP 177         jump to item param1, param2 times (-1 = forever)
  DO_CHANGE_SPEED 178 horizontal speed param2 (-1/NaN/0: unchanged)
  DO_SET_HOME 179     param1 = 1: here; else the item's location
  DO_SET_ROI 201 / DO_SET_ROI_LOCATION 195: point the nose at the location; ROI_NONE 197 stops
  CONDITION_YAW 115   yaw to param1 deg (param4 = 1 relative, param3 = -1 ccw)
  DO_MOUNT_CONTROL 205  omnidirectional airframes only (upload refuses it otherwise): the body
                      attitude from this item on, until changed: param1 pitch, param2 roll
                      [deg, NaN = 0], param3 yaw [deg from north, NaN = the mission's heading:
                      waypoints, ROI, CONDITION_YAW]; param7 (mount mode) ignored, as ArduPilot
                      stores only the angles. A later CONDITION_YAW or ROI replaces the yaw.
  CONDITION_DELAY 112 simplified: holds param1 seconds before the next item
  DO_SET_SERVO 183    airframes with an arm only (upload refuses it otherwise): param1 = a joint's
                      output channel (9, 10), param2 = PWM; the joint moves when the mission
                      reaches the item (commander/arm.py maps the PWM over the joint range)
Positions: GLOBAL frames are AMSL, GLOBAL_RELATIVE_ALT (and TERRAIN, treated as relative) are
above home. A lat/lon of 0/0 means "here" (as ArduPilot). NaN parameters take their default.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.mission.items import (FRAME_MISSION, GLOBAL_FRAMES, POSITION_FRAMES,
                                     MissionItem)
from sitl.geo import GeoOrigin, geodetic_to_ned

NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME = 16, 17, 18, 19
NAV_RTL, NAV_LAND, NAV_TAKEOFF, NAV_DELAY = 20, 21, 22, 93
DO_JUMP, DO_CHANGE_SPEED, DO_SET_HOME = 177, 178, 179
DO_SET_ROI, DO_SET_ROI_LOCATION, DO_SET_ROI_NONE = 201, 195, 197
DO_MOUNT_CONTROL = 205
DO_SET_SERVO = 183
CONDITION_YAW, CONDITION_DELAY = 115, 112
NAV_COMMANDS = {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TURNS, NAV_LOITER_TIME, NAV_RTL,
                NAV_LAND, NAV_TAKEOFF, NAV_DELAY, CONDITION_DELAY}

# MISSION_STATE values (common.xml)
NO_MISSION, NOT_STARTED, ACTIVE, PAUSED, COMPLETE = 1, 2, 3, 4, 5


@dataclass(slots=True)
class Leg:
    """The NAV item being flown and its progress."""
    seq: int
    command: int
    target: tuple[float, float, float] | None
    hold_s: float = 0.0
    radius: float = 0.0
    arrived_t: float | None = None
    turns: float = 0.0
    circle_r: float = 0.0
    angle0: float = 0.0
    angle: float = 0.0


def item_position_ned(it: MissionItem, origin: GeoOrigin, home_ned, current_ned):
    """NED position of a positional item; missing parts (0/0 lat/lon, frame MISSION) = current."""
    if it.frame not in POSITION_FRAMES:
        return tuple(current_ned)
    if it.x == 0 and it.y == 0:
        n, e = current_ned[0], current_ned[1]
    else:
        n, e, _ = geodetic_to_ned(origin, it.x / 1e7, it.y / 1e7, origin.alt_amsl_m)
    z = it.z if math.isfinite(it.z) else None
    if z is None:
        d = current_ned[2]
    elif it.frame in GLOBAL_FRAMES:
        d = origin.alt_amsl_m - z
    else:
        d = home_ned[2] - z
    return (n, e, d)


class MissionRunner:
    """State of AUTO over the current plan; the commander flies what `leg` asks for."""

    def __init__(self):
        self.items: tuple[MissionItem, ...] = ()
        self.seq = 0                     # current item (MISSION_CURRENT.seq)
        self.state = NO_MISSION
        self.leg: Leg | None = None
        self.jumps: dict[int, int] = {}  # DO_JUMP seq -> jumps done
        self.reached: list[int] = []     # drained into MISSION_ITEM_REACHED
        self.roi: tuple[float, float, float] | None = None
        self.yaw_cmd: float | None = None
        self.speed: float | None = None
        self.home_request = None         # set by DO_SET_HOME: GeoOrigin or "here"
        # DO_MOUNT_CONTROL body attitude (roll, pitch, yaw or None) [rad]; None = level
        self.attitude: tuple[float, float, float | None] | None = None
        self.attitude_yaw_cmd: float | None = None    # its yaw, for the commander to apply
        self.servo_cmds: list[tuple[int, float]] = []  # DO_SET_SERVO (channel, PWM) to apply
        self._resume = False

    # ------------------------------------------------------------------ plan changes
    def load(self, items) -> None:
        """A new plan was stored: restart at item 1 (keeps running if AUTO is active)."""
        self.items = tuple(items)
        self.jumps.clear()
        self.leg = None
        self.attitude = None
        self.seq = 1 if len(self.items) > 1 else 0
        self.state = NOT_STARTED if len(self.items) > 1 else NO_MISSION

    def has_mission(self) -> bool:
        return len(self.items) > 1

    def set_current(self, seq: int) -> bool:
        if not 0 <= seq < len(self.items):
            return False
        self.seq = max(1, seq)
        self.leg = None
        if self.state == COMPLETE:
            self.state = NOT_STARTED
        return True

    def start(self, first: int = 0) -> bool:
        if not self.has_mission():
            return False
        self.jumps.clear()
        self.attitude = None
        if first > 0:
            if not self.set_current(first):
                return False
        elif self.state in (COMPLETE, NOT_STARTED) or self.seq < 1:
            self.seq = 1
        self.leg = None
        self.state = ACTIVE
        return True

    def resume(self) -> bool:
        """Back into AUTO: restart the current item (ArduPilot behaviour)."""
        if not self.has_mission():
            return False
        if self.state == COMPLETE:
            self.seq = 1
            self.jumps.clear()
        self.leg = None
        self.state = ACTIVE
        return True

    def pause(self) -> None:
        if self.state == ACTIVE:
            self.state = PAUSED

    # ------------------------------------------------------------------ progress
    def begin_leg(self, t: float, origin: GeoOrigin, home_ned, pos_ned, wp_radius: float) -> None:
        """Run DO items up to the next NAV item and start flying it (or complete the plan)."""
        guard = 0
        while self.seq < len(self.items):
            guard += 1
            if guard > 10 * len(self.items) + 10:       # a DO_JUMP loop without NAV items
                self.state = COMPLETE
                return
            it = self.items[self.seq]
            if it.command in NAV_COMMANDS:
                self.leg = self._make_leg(it, origin, home_ned, pos_ned, wp_radius)
                return
            if it.command == DO_JUMP:
                target, repeat = int(it.param(1, 0)), int(it.param(2, 0))
                done = self.jumps.get(it.seq, 0)
                if 1 <= target < len(self.items) and (repeat < 0 or done < repeat):
                    self.jumps[it.seq] = done + 1
                    self.seq = target
                    continue
                self.seq += 1
                continue
            self._do_item(it, origin, home_ned, pos_ned)
            self.reached.append(it.seq)
            self.seq += 1
        self.leg = None
        self.state = COMPLETE

    def finish_leg(self) -> None:
        if self.leg is not None:
            self.reached.append(self.leg.seq)
        self.leg = None
        self.seq += 1

    def _make_leg(self, it: MissionItem, origin, home_ned, pos_ned, wp_radius) -> Leg:
        c = it.command
        target = item_position_ned(it, origin, home_ned, pos_ned)
        if c == NAV_TAKEOFF:
            alt = it.z if math.isfinite(it.z) else 0.0
            z = origin.alt_amsl_m - alt if it.frame in GLOBAL_FRAMES else home_ned[2] - alt
            return Leg(it.seq, c, (pos_ned[0], pos_ned[1], min(z, pos_ned[2])))
        if c == NAV_WAYPOINT:
            r = it.param(2, 0.0)
            return Leg(it.seq, c, target, hold_s=max(0.0, it.param(1, 0.0)),
                       radius=r if r > 0 else wp_radius)
        if c == NAV_LOITER_TIME:
            return Leg(it.seq, c, target, hold_s=max(0.0, it.param(1, 0.0)), radius=0.3)
        if c == NAV_LOITER_TURNS:
            r = abs(it.param(3, 10.0)) or 10.0
            return Leg(it.seq, c, target, turns=max(0.0, it.param(1, 1.0)), circle_r=r,
                       radius=0.5)
        if c == NAV_LOITER_UNLIM:
            return Leg(it.seq, c, target, hold_s=math.inf, radius=0.3)
        if c in (NAV_DELAY, CONDITION_DELAY):
            return Leg(it.seq, c, tuple(pos_ned), hold_s=max(0.0, it.param(1, 0.0)), radius=1e9)
        if c == NAV_LAND:
            has_pos = it.frame != FRAME_MISSION and not (it.x == 0 and it.y == 0)
            return Leg(it.seq, c, (target[0], target[1], pos_ned[2]) if has_pos else None)
        return Leg(it.seq, c, None)                 # NAV_RTL

    def _do_item(self, it: MissionItem, origin, home_ned, pos_ned) -> None:
        c = it.command
        if c == DO_CHANGE_SPEED:
            v = it.param(2, -1.0)
            if 0 < v <= 50:
                self.speed = v
        elif c == DO_SET_HOME:
            if it.param(1, 0.0) == 1 or (it.x == 0 and it.y == 0):
                self.home_request = "here"
            else:
                alt = it.z if it.frame in GLOBAL_FRAMES else origin.alt_amsl_m - home_ned[2] + it.z
                self.home_request = GeoOrigin(it.x / 1e7, it.y / 1e7, alt)
        elif c in (DO_SET_ROI, DO_SET_ROI_LOCATION):
            self.roi = item_position_ned(it, origin, home_ned, pos_ned)
            self._attitude_yaw_free()
        elif c == DO_SET_ROI_NONE:
            self.roi = None
        elif c == DO_MOUNT_CONTROL:
            pitch, roll = math.radians(it.param(1, 0.0)), math.radians(it.param(2, 0.0))
            yaw = math.radians(it.param3) if math.isfinite(it.param3) else None
            self.attitude = (roll, pitch, yaw)
            self.attitude_yaw_cmd = yaw
            if yaw is not None:
                self.roi = None
        elif c == DO_SET_SERVO:
            self.servo_cmds.append((int(it.param(1, 0.0)), it.param(2, math.nan)))
        elif c == CONDITION_YAW:
            self.roi = None
            self._attitude_yaw_free()
            self.yaw_cmd = (math.radians(it.param(1, 0.0)), bool(it.param(4, 0.0)),
                            -1 if it.param(3, 1.0) < 0 else 1)

    def _attitude_yaw_free(self) -> None:
        """A heading command replaces the yaw of the mission attitude (roll/pitch stay)."""
        if self.attitude is not None and self.attitude[2] is not None:
            self.attitude = (self.attitude[0], self.attitude[1], None)
        self.attitude_yaw_cmd = None

    def drain_reached(self) -> list[int]:
        out, self.reached = self.reached, []
        return out
