"""The attitude reference of full-attitude (omnidirectional) vehicles.

With `VehicleCapabilities.full_attitude` every Setpoint carries `q_ned_frd`. In GUIDED, a
streamed SET_ATTITUDE_TARGET sets it (with its body rates as `omega_ff_frd_rad_s` and PX4's
thrust_body as `force_frd_n`) independently of the position stream. Otherwise it is the mode's
attitude: the sticks' lean in STABILIZE/ALT_HOLD, level at the current heading in the position
modes, or the mission's attitude (MAV_CMD_DO_MOUNT_CONTROL) in AUTO (`Mode.mission_attitude`).
Roll/pitch of the position modes are approached at ATT_SLEW_RAD_S (a straight line in (roll,
pitch), body-rate feed-forward included), so a new mission attitude, the end of a stream or a
mode change never steps the attitude; the heading is the mode's yaw as for every airframe.

Other vehicles never get q_ned_frd (None) and keep ArduCopter's SET_ATTITUDE_TARGET behaviour
(commander/modes/guided.py). The GUIDED position/velocity passthrough is in modes/guided.py.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from autopilot.commander.modes.context import ModeContext
from autopilot.types import Quat, Setpoint, SetpointKind, Vec3
from autopilot.vehicle_api import CommandResult, MavResult
from sitl.geometry import euler_to_quat, quat_from_axis_angle, quat_mul, quat_to_euler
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
class PoseAttitude:
    """A streamed full attitude target (omnidirectional airframes)."""
    q: Quat
    omega: Vec3 | None
    force: Vec3 | None          # body force [N] (thrust_body * max total thrust)
    climb: float                # ArduCopter thrust meaning when no force/position stream [m/s]
    wall: float
    t_s: float = 0.0            # sim time the sample is valid at (extrapolated with omega)


class AttitudeReference:
    """The full-attitude reference: a streamed target (GUIDED) or the mode's attitude."""

    def __init__(self, ctx: ModeContext, max_thrust_n: float):
        self.ctx = ctx
        self.max_thrust_n = max_thrust_n
        self.pose: PoseAttitude | None = None
        self.rp: tuple[float, float] = (0.0, 0.0)   # roll/pitch reference (position modes)

    # ------------------------------------------------------------------ requests
    def set_target(self, q_ned_frd, thrust: float | None, body_rates_frd_rad_s: Vec3 | None,
                   thrust_body: Vec3 | None, sample_time_s: float | None) -> CommandResult:
        """SET_ATTITUDE_TARGET in GUIDED: a full attitude target independent of the position
        stream, body rates as feed-forward, PX4's thrust_body as a body force."""
        ctx = self.ctx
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
            force = tuple(float(c) * self.max_thrust_n for c in f)
        climb = 0.0
        if force is None and thrust is not None and _finite(thrust):
            thr = max(0.0, min(1.0, float(thrust)))
            climb = (thr - 0.5) * 2.0 * (ctx.cfg.pilot_speed_up_m_s if thr > 0.5
                                          else ctx.cfg.pilot_speed_dn_m_s)
        if not ctx.armed or (ctx.landed and ctx.takeoff_alt_ned is None and climb <= 0.0):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: vehicle is not flying")
        t = ctx.time_s if sample_time_s is None or not _finite(sample_time_s) \
            else float(sample_time_s)
        self.pose = PoseAttitude(q, omega, force, climb, ctx.wall(), t)
        return CommandResult.ok()

    def release(self) -> None:
        """The streamed attitude ends: the reference continues from it (no step)."""
        att = self.pose
        if att is None:
            return
        self.pose = None
        r, p, y = quat_to_euler(att.q)
        self.rp = (r, p)
        self.ctx.yaw_sp = y

    def climb_hold(self, dt: float) -> None:
        """A streamed attitude with ArduCopter's thrust (no force, no position stream): move
        the held position vertically at the climb rate."""
        att = self.pose
        if att is not None and att.climb != 0.0 and att.force is None:
            g = self.ctx.shaper.goal
            self.ctx.shaper.set_goal((g[0], g[1], g[2] - att.climb * dt))

    # ------------------------------------------------------------------ every setpoint
    def apply(self, sp: Setpoint, dt: float, mode) -> Setpoint:
        """Fill q_ned_frd (+ omega feed-forward, body force) of a full-attitude vehicle's
        setpoint in `mode` (a modes.base.Mode)."""
        ctx = self.ctx
        if sp.kind == SetpointKind.IDLE:
            self.rp = (0.0, 0.0)
            self.pose = None
            return replace(sp, q_ned_frd=euler_to_quat(0.0, 0.0, ctx.yaw()))
        att = self.pose
        if att is not None:
            if not mode.accepts_guided_targets:
                self.release()
            elif ctx.wall() - att.wall > ctx.cfg.guided_timeout_s:
                ctx.say(4, "Guided: attitude target stream lost, level, holding position")
                self.release()
                if att.force is not None or ctx.targets.pva is None:
                    ctx.hold_here()                  # full attitude: keeps the reference yaw
            else:
                q = propagate(att.q, att.omega, ctx.time_s - att.t_s)
                r, p, y = quat_to_euler(q)
                self.rp = (r, p)
                ctx.yaw_sp = y
                return replace(sp, q_ned_frd=q, omega_ff_frd_rad_s=att.omega,
                               force_frd_n=att.force)
        yaw, yaw_rate = sp.yaw_rad, sp.yaw_rate_rad_s
        if sp.kind in (SetpointKind.ATTITUDE, SetpointKind.ATTITUDE_ALT):
            r, p = sp.roll_rad, sp.pitch_rad
            self.rp = (r, p)
            w = body_rates_from_euler(r, p, 0.0, 0.0, yaw_rate)
            return replace(sp, q_ned_frd=euler_to_quat(r, p, yaw),
                           omega_ff_frd_rad_s=w if yaw_rate else None)
        # position modes: level, or the mode's attitude (AUTO: the mission's)
        want = mode.mission_attitude() or (0.0, 0.0)
        r0, p0 = self.rp
        dr, dp = want[0] - r0, want[1] - p0
        dist = math.hypot(dr, dp)
        step = ATT_SLEW_RAD_S * dt
        if dist <= step or dt <= 0.0:
            r, p = want
            rate_r = rate_p = 0.0
        else:
            r, p = r0 + dr * step / dist, p0 + dp * step / dist
            rate_r, rate_p = ATT_SLEW_RAD_S * dr / dist, ATT_SLEW_RAD_S * dp / dist
        self.rp = (r, p)
        omega = None
        if rate_r or rate_p or yaw_rate:
            omega = body_rates_from_euler(r, p, rate_r, rate_p, yaw_rate)
        return replace(sp, q_ned_frd=euler_to_quat(r, p, yaw), omega_ff_frd_rad_s=omega)
