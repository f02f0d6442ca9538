"""Full-pose half of the Commander (a mixin: it uses the Commander's state and shaper).

Two things live here:

* **Position/velocity(/acceleration) passthrough** (GUIDED, every airframe). A streamed
  SET_POSITION_TARGET_* carrying position *and* velocity is a trajectory sample: it is handed to
  the controller as sent, extrapolated to the current sim time with its own velocity and
  acceleration (p + v dt + a dt^2/2), never re-shaped by the jerk-limited shaper. ArduCopter does
  the same in its pos-vel-accel sub-mode (the target is integrated forward with its velocity and
  acceleration and fed to the position controller); position-only targets still go through the
  shaper (ArduCopter's waypoint navigation), velocity-only targets are unchanged.
  `sample_time_s` (sim time the sample is valid at: the message's time_boot_ms when plausible,
  chosen by the MAVLink layer) makes the extrapolation independent of link latency.

* **The attitude target of omnidirectional airframes** (`Airframe.omnidirectional`): every
  Setpoint carries `q_ned_frd`. In GUIDED, a streamed SET_ATTITUDE_TARGET sets it (with its body
  rates as `omega_ff_frd_rad_s` and PX4's thrust_body as `force_frd_n`) independently of the
  position stream. Otherwise it is the mode's attitude: the sticks' lean in STABILIZE/ALT_HOLD,
  level at the current heading in the position modes, or the mission's attitude
  (MAV_CMD_DO_MOUNT_CONTROL) in AUTO. Roll/pitch of the position modes are approached at
  ATT_SLEW_RAD_S (a straight line in (roll, pitch), body-rate feed-forward included), so a new
  mission attitude, the end of a stream or a mode change never steps the attitude; the heading
  is the mode's yaw as for every airframe.

Non-omnidirectional airframes never get q_ned_frd (None) and keep ArduCopter's
SET_ATTITUDE_TARGET behaviour (commander/failsafe_actions.py).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autopilot.commander import mission_exec as mx
from autopilot.types import Quat, Setpoint, SetpointKind, Vec3
from autopilot.vehicle_api import CommandResult, CopterMode, MavResult
from sitl.geometry import euler_to_quat, quat_from_axis_angle, quat_mul, quat_to_euler, wrap_pi
from sitl.geometry import finite as _finite

ATT_SLEW_RAD_S = math.radians(60.0)     # roll/pitch reference rate towards a new attitude
MAX_BODY_RATE_RAD_S = 30.0              # body-rate feed-forward accepted from a stream


def unit_quat(q) -> Quat | None:
    """Normalised (w, x, y, z), or None when q is not a finite, nearly unit quaternion."""
    if q is None or len(q) != 4 or not _finite(*q):
        return None
    n = math.sqrt(sum(v * v for v in q))
    if not 0.5 < n < 1.5:
        return None
    return tuple(float(v) / n for v in q)


def body_rates_from_euler(roll: float, pitch: float, droll: float, dpitch: float,
                          dyaw: float) -> Vec3:
    """ZYX Euler-angle rates -> body rates (p, q, r)."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (droll - sp * dyaw, cr * dpitch + sr * cp * dyaw, -sr * dpitch + cr * cp * dyaw)


def propagate(q: Quat, omega: Vec3 | None, age_s: float) -> Quat:
    """The attitude sample q turned on with its constant body rates for age_s (0 <= age <= 1 s):
    q (x) exp(omega age / 2), so a streamed attitude path is followed between samples and link
    latency does not become a lag (as the position passthrough does with p + v dt)."""
    if omega is None or not 0.0 < age_s <= 1.0:
        return q
    n = math.sqrt(omega[0] ** 2 + omega[1] ** 2 + omega[2] ** 2)
    if n < 1e-12:
        return q
    return quat_mul(q, quat_from_axis_angle(omega, n * age_s))


@dataclass(frozen=True, slots=True)
class PvaTarget:
    """A streamed trajectory sample: valid at sim time `t_s`, received at wall time `wall`."""
    pos: Vec3
    vel: Vec3
    acc: Vec3
    t_s: float
    wall: float


@dataclass(frozen=True, slots=True)
class PoseAttitude:
    """A streamed full attitude target (omnidirectional airframes)."""
    q: Quat
    omega: Vec3 | None
    force: Vec3 | None          # body force [N] (thrust_body * max total thrust)
    climb: float                # ArduCopter thrust meaning when no force/position stream [m/s]
    wall: float
    t_s: float = 0.0            # sim time the sample is valid at (extrapolated with omega)


class FullPoseMixin:
    # ------------------------------------------------------------------ state (see __init__)
    _pva: PvaTarget | None = None
    _pose_att: PoseAttitude | None = None
    _att_rp: tuple[float, float] = (0.0, 0.0)   # omni roll/pitch reference (position modes)

    @property
    def _omni(self) -> bool:
        return bool(getattr(self.af, "omnidirectional", False))

    # ------------------------------------------------------------------ passthrough
    def _set_pva_target(self, pos: Vec3, vel: Vec3, acc: Vec3 | None,
                        sample_time_s: float | None) -> None:
        t = self.time_s if sample_time_s is None or not _finite(sample_time_s) \
            else float(sample_time_s)
        self._pva = PvaTarget(tuple(float(v) for v in pos), tuple(float(v) for v in vel),
                              tuple(float(v) for v in acc) if acc else (0.0, 0.0, 0.0),
                              t, self.wall())
        self._guided_vel = None

    def _pva_setpoint(self, dt: float) -> Setpoint | None:
        """GUIDED passthrough: the streamed sample extrapolated to now (None: no stream)."""
        tg = self._pva
        if tg is None:
            return None
        age = self.time_s - tg.t_s
        timeout = self._guid_timeout()
        if self.wall() - tg.wall > timeout or age > timeout:
            self.say(4, "Guided: position target stream lost, holding position")
            self._enter_position_hold()
            return None
        p, v, a = tg.pos, tg.vel, tg.acc
        h = 0.5 * age * age
        pos = (p[0] + v[0] * age + a[0] * h, p[1] + v[1] * age + a[1] * h,
               p[2] + v[2] * age + a[2] * h)
        vel = (v[0] + a[0] * age, v[1] + a[1] * age, v[2] + a[2] * age)
        self.shaper.reset(pos, vel)          # a later hold or goto starts from the reference
        self._yaw_sp = wrap_pi(self._yaw_sp + self._guided_yaw_rate * dt)
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=a, yaw_rad=self._yaw_sp,
                        yaw_rate_rad_s=self._guided_yaw_rate)

    # ------------------------------------------------------------------ attitude target
    def set_attitude_target(self, q_ned_frd, thrust: float | None,
                            body_rates_frd_rad_s: Vec3 | None = None,
                            thrust_body: Vec3 | None = None,
                            sample_time_s: float | None = None) -> CommandResult:
        """SET_ATTITUDE_TARGET in GUIDED. Omnidirectional airframes: a full attitude target
        independent of the position stream (see the module docstring); others: ArduCopter's
        attitude + climb-rate thrust (body rates and thrust_body ignored, as ArduCopter does)."""
        if not self._omni:
            r = super().set_attitude_target(q_ned_frd, thrust)
            if r.result == MavResult.ACCEPTED:
                self._pva = None
            return r
        if self.mode != CopterMode.GUIDED:
            return CommandResult(MavResult.DENIED, "Attitude target ignored: not in GUIDED")
        q = unit_quat(q_ned_frd)
        if q is None:
            bad = q_ned_frd is None or len(q_ned_frd) != 4 or not _finite(*q_ned_frd)
            return CommandResult(MavResult.DENIED, "Attitude target ignored: bad quaternion"
                                 if bad else "Attitude target ignored: quaternion not unit")
        omega = None
        if body_rates_frd_rad_s is not None:
            w = tuple(body_rates_frd_rad_s)
            if len(w) != 3 or not _finite(*w) or max(abs(c) for c in w) > MAX_BODY_RATE_RAD_S:
                return CommandResult(MavResult.DENIED, "Attitude target ignored: bad body rates")
            omega = tuple(float(c) for c in w)
        force = None
        if thrust_body is not None:
            f = tuple(thrust_body)
            if len(f) != 3 or not _finite(*f) or max(abs(c) for c in f) > 1.0:
                return CommandResult(MavResult.DENIED, "Attitude target ignored: bad thrust_body")
            fmax = self.af.max_thrust_n()
            force = tuple(float(c) * fmax for c in f)
        climb = 0.0
        if force is None and thrust is not None and _finite(thrust):
            thr = max(0.0, min(1.0, float(thrust)))
            climb = (thr - 0.5) * 2.0 * (self.p["PILOT_SPEED_UP"] if thr > 0.5
                                          else self.p["PILOT_SPEED_DN"]) / 100.0
        if not self.armed or (self.landed and self._takeoff_alt_ned is None and climb <= 0.0):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: vehicle is not flying")
        t = self.time_s if sample_time_s is None or not _finite(sample_time_s) \
            else float(sample_time_s)
        self._pose_att = PoseAttitude(q, omega, force, climb, self.wall(), t)
        return CommandResult.ok()

    def _release_pose_attitude(self) -> None:
        """The streamed attitude ends: the reference continues from it (no step)."""
        att = self._pose_att
        if att is None:
            return
        self._pose_att = None
        r, p, y = quat_to_euler(att.q)
        self._att_rp = (r, p)
        self._yaw_sp = y

    def _pose_climb(self, dt: float) -> None:
        """Omni attitude target with ArduCopter's thrust (no position stream): move the hold."""
        att = self._pose_att
        if att is not None and att.climb != 0.0 and att.force is None:
            g = self.shaper.goal
            self.shaper.set_goal((g[0], g[1], g[2] - att.climb * dt))

    # ------------------------------------------------------------------ every setpoint
    def _with_attitude(self, sp: Setpoint, dt: float) -> Setpoint:
        """Fill q_ned_frd (+ omega feed-forward, body force) for omnidirectional airframes."""
        if not self._omni:
            return sp
        if sp.kind == SetpointKind.IDLE:
            self._att_rp = (0.0, 0.0)
            self._pose_att = None
            return replace(sp, q_ned_frd=euler_to_quat(0.0, 0.0, self._yaw()))
        att = self._pose_att
        if att is not None:
            if self.mode != CopterMode.GUIDED:
                self._release_pose_attitude()
            elif self.wall() - att.wall > self._guid_timeout():
                self.say(4, "Guided: attitude target stream lost, level, holding position")
                self._release_pose_attitude()
                if att.force is not None or self._pva is None:
                    self._enter_position_hold()           # omni: keeps the reference yaw
            else:
                q = propagate(att.q, att.omega, self.time_s - att.t_s)
                r, p, y = quat_to_euler(q)
                self._att_rp = (r, p)
                self._yaw_sp = y
                return replace(sp, q_ned_frd=q, omega_ff_frd_rad_s=att.omega,
                               force_frd_n=att.force)
        yaw, yaw_rate = sp.yaw_rad, sp.yaw_rate_rad_s
        if sp.kind in (SetpointKind.ATTITUDE, SetpointKind.ATTITUDE_ALT):
            r, p = sp.roll_rad, sp.pitch_rad
            self._att_rp = (r, p)
            w = body_rates_from_euler(r, p, 0.0, 0.0, yaw_rate)
            return replace(sp, q_ned_frd=euler_to_quat(r, p, yaw),
                           omega_ff_frd_rad_s=w if yaw_rate else None)
        # position modes: level, or the mission's attitude in AUTO (airborne, not landing)
        want = (0.0, 0.0)
        mis = self.mission.attitude
        if mis is not None and self.mode == CopterMode.AUTO and not self.landed \
                and not self._auto_landing_leg():
            want = (mis[0], mis[1])
        r0, p0 = self._att_rp
        dr, dp = want[0] - r0, want[1] - p0
        dist = math.hypot(dr, dp)
        step = ATT_SLEW_RAD_S * dt
        if dist <= step or dt <= 0.0:
            r, p = want
            rate_r = rate_p = 0.0
        else:
            r, p = r0 + dr * step / dist, p0 + dp * step / dist
            rate_r, rate_p = ATT_SLEW_RAD_S * dr / dist, ATT_SLEW_RAD_S * dp / dist
        self._att_rp = (r, p)
        omega = None
        if rate_r or rate_p or yaw_rate:
            omega = body_rates_from_euler(r, p, rate_r, rate_p, yaw_rate)
        return replace(sp, q_ned_frd=euler_to_quat(r, p, yaw), omega_ff_frd_rad_s=omega)

    def _auto_landing_leg(self) -> bool:
        leg = self.mission.leg
        return leg is not None and leg.command in (mx.NAV_LAND, mx.NAV_RTL)
