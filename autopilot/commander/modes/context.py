"""What the flight modes share: the vehicle's state as the modes see it, and the position
targets they steer (ArduCopter's modes share `copter`, `wp_nav`, `pos_control` the same way).

The Commander owns one ModeContext, writes the per-step inputs (time, estimate, health, sticks,
landed, home) and hands it to every Mode. Units SI, frames NED.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

from autopilot.commander.config import ModeConfig
from autopilot.commander.land_detector import LandDetector
from autopilot.commander.mission_exec import MissionRunner
from autopilot.commander.trajectory import ShaperLimits, TargetShaper
from autopilot.types import Estimate, Vec3
from autopilot.vehicle_api import VehicleCapabilities
from sitl.geometry import quat_to_euler

ACCEL_LEAD_S = 0.15           # jerk lead on the acceleration feed-forward (attitude loop lag)


@dataclass(frozen=True, slots=True)
class PvaTarget:
    """A streamed trajectory sample: valid at sim time `t_s`, received at wall time `wall`."""
    pos: Vec3
    vel: Vec3
    acc: Vec3
    t_s: float
    wall: float


class GuidedTargets:
    """The streamed GUIDED targets (SET_POSITION_TARGET_*, SET_ATTITUDE_TARGET)."""
    __slots__ = ("vel", "pva", "att", "yaw_rate")

    def __init__(self):
        self.vel: tuple[Vec3, Vec3 | None, float] | None = None   # velocity, accel, wall stamp
        self.pva: PvaTarget | None = None          # position+velocity sample (passthrough)
        self.att: tuple | None = None              # (q, climb m/s, wall): ArduCopter attitude
        self.yaw_rate = 0.0                        # heading rate of the position modes [rad/s]


class ModeContext:
    def __init__(self, caps: VehicleCapabilities, cfg: ModeConfig, hover_thrust_norm: float,
                 wall: Callable[[], float], say: Callable[[int, str], None],
                 mission: MissionRunner, set_home: Callable):
        self.caps = caps
        self.cfg = cfg
        self.hover_thrust_norm = hover_thrust_norm     # weight / maximum total thrust
        self.wall = wall
        self.say = say
        self.mission = mission
        self.set_home = set_home        # (GeoOrigin | None, lock) -> CommandResult
        self.origin = None              # the EKF origin (GeoOrigin), set by the commander
        self.time_s = 0.0
        self.est: Estimate | None = None
        self.est_health: dict[str, bool] = {"attitude": False, "position": False, "gps": False}
        self.sticks: tuple[float, float, float, float] | None = None   # fresh sticks or None
        self.armed = False
        self.landed = True
        self.home_ned: Vec3 = (0.0, 0.0, 0.0)
        self.shaper = TargetShaper()
        self.land_detector = LandDetector()
        self.targets = GuidedTargets()
        self.yaw_sp = 0.0               # heading reference [rad]
        self.hold_z = 0.0               # NED z held by the altitude modes
        self.takeoff_alt_ned: float | None = None     # NED z of the pending take-off target
        self.speed_xy_override: float | None = None   # DO_CHANGE_SPEED [m/s]
        self.rtl_phase = ""             # "", climb, return, loiter, land (RTL and AUTO's NAV_RTL)
        self.rtl_phase_t = 0.0
        self.attitude = None            # full_pose.AttitudeReference, set by the commander
        # (1-based channel, PWM) -> CommandResult: DO_SET_SERVO (mission items); the commander's
        self.set_servo: Callable = lambda ch, pwm: None

    # ------------------------------------------------------------------ state
    def pos(self) -> Vec3:
        return self.est.pos_ned_m if self.est else (0.0, 0.0, 0.0)

    def yaw(self) -> float:
        return quat_to_euler(self.est.q_ned_frd)[2] if self.est else 0.0

    def limits(self) -> ShaperLimits:
        lim = self.cfg.limits
        if self.speed_xy_override:
            return replace(lim, speed_xy=self.speed_xy_override)
        return lim

    def rtl_z(self) -> float:
        """NED z RTL climbs to: RTL_ALT above home, kept under an enabled altitude fence
        (ArduPilot constrains RTL_ALT the same way)."""
        cfg = self.cfg
        alt = cfg.rtl_alt_m
        if cfg.fence_enable and cfg.fence_type & 1:
            alt = min(alt, cfg.fence_alt_max_m - 2 * cfg.fence_margin_m)
        return self.home_ned[2] - max(alt, 1.0)

    # ------------------------------------------------------------------ shared targets
    def hold_here(self) -> None:
        """Start shaping from where the vehicle is (and how fast it moves) to a stop there."""
        if self.est is None:
            return
        p, v = self.est.pos_ned_m, self.est.vel_ned_m_s
        self.shaper.reset(p, v)
        a = max(self.cfg.wpnav_accel_m_s2, 0.5)
        # brake to a stop: goal = where the shaper would stop given current velocity
        sx = v[0] * abs(v[0]) / (2 * a)
        sy = v[1] * abs(v[1]) / (2 * a)
        self.shaper.set_goal((p[0] + sx, p[1] + sy, p[2]))
        if not self.caps.full_attitude:   # omni: the attitude reference (yaw included) continues
            self.yaw_sp = self.yaw()
        self.targets.vel = None
        self.targets.pva = None

    def face(self, target) -> None:
        """Point the nose at a horizontal target more than 1 m away."""
        p = self.pos()
        if math.hypot(target[0] - p[0], target[1] - p[1]) > 1.0:
            self.yaw_sp = math.atan2(target[1] - p[1], target[0] - p[0])
