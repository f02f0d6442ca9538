"""GUIDED and BRAKE.

GUIDED flies what a ground station asks for: take-off, go-to (DO_REPOSITION), streamed
position / velocity / acceleration targets and attitude targets. A position-only target goes
through the jerk-limited shaper (ArduCopter's waypoint navigation; on an airframe with an arm,
a target within ARM_STEP_MAX of the current one is handed to the controller as a step, which
shapes it with its own ARM_MOVE_T reference); a velocity(+acceleration)
target is flown as velocity; a position+velocity(+acceleration) sample is a trajectory sample,
handed to the controller as sent and extrapolated to the current sim time with its own velocity
and acceleration (p + v dt + a dt^2/2, ArduCopter's pos-vel-accel sub-mode; `sample_time_s`,
chosen by the MAVLink layer from time_boot_ms, makes this independent of link latency). Streams
that stop for GUID_TIMEOUT (wall clock) end in a position hold. Attitude targets: ArduCopter's
attitude + climb-rate thrust here; full-attitude vehicles: commander/full_pose.py.

BRAKE: stop and hold the position.
"""
from __future__ import annotations

import math

from autopilot.commander.modes.base import Mode
from autopilot.commander.modes.context import ACCEL_LEAD_S, ModeContext, PvaTarget
from autopilot.types import Setpoint, SetpointKind, Vec3
from autopilot.vehicle_api import CommandResult, MavResult
from sitl.geometry import quat_to_euler, wrap_pi
from sitl.geometry import finite as _finite



def hold_setpoint(ctx: ModeContext, dt: float) -> Setpoint:
    """Fly the shaper towards its goal with the heading rate target."""
    yr = ctx.targets.yaw_rate
    ctx.yaw_sp = wrap_pi(ctx.yaw_sp + yr * dt)
    pos, vel = ctx.shaper.step(dt, ctx.limits())
    return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                    accel_ned_m_s2=ctx.shaper.accel_ff(ACCEL_LEAD_S), yaw_rad=ctx.yaw_sp,
                    yaw_rate_rad_s=yr)


def ground_setpoint(ctx: ModeContext) -> Setpoint:
    """On the ground without a take-off: the target stays where the vehicle is."""
    p = ctx.pos()
    ctx.shaper.reset(p)
    return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=p, yaw_rad=ctx.yaw_sp)


class Brake(Mode):
    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        if ctx.landed and ctx.takeoff_alt_ned is None:
            return ground_setpoint(ctx)
        return hold_setpoint(ctx, dt)


class Guided(Mode):
    accepts_guided_targets = True
    keeps_takeoff = True

    # ------------------------------------------------------------------ per step
    def update(self, dt: float) -> Setpoint:
        ctx = self.ctx
        tg = ctx.targets
        t = ctx.time_s
        if tg.att is not None:
            q, climb, stamp = tg.att
            if ctx.wall() - stamp > ctx.cfg.guided_timeout_s:
                ctx.say(4, "Guided: attitude target stream lost, holding position")
                tg.att = None
                ctx.hold_here()
            else:
                roll, pitch, yaw = quat_to_euler(q)
                ctx.hold_z -= climb * dt
                return Setpoint(t, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, ctx.hold_z),
                                vel_ned_m_s=(0.0, 0.0, -climb), roll_rad=roll, pitch_rad=pitch,
                                yaw_rad=yaw)
        if tg.pva is not None:
            sp = self._pva_setpoint(dt)          # None: the stream was lost (now holding)
            if sp is not None:
                return sp
        if tg.vel is not None:
            vel, acc, stamp = tg.vel
            if ctx.wall() - stamp > ctx.cfg.guided_timeout_s:
                ctx.say(4, "Guided: velocity target stream lost, holding position")
                ctx.hold_here()
            else:
                p = ctx.pos()
                ctx.shaper.reset(p, vel)
                ctx.yaw_sp = wrap_pi(ctx.yaw_sp + tg.yaw_rate * dt)
                return Setpoint(t, SetpointKind.POSITION, pos_ned_m=p, vel_ned_m_s=tuple(vel),
                                accel_ned_m_s2=tuple(acc) if acc else (0.0, 0.0, 0.0),
                                yaw_rad=ctx.yaw_sp, yaw_rate_rad_s=tg.yaw_rate,
                                use_position_xy=False, use_position_z=False)
        if ctx.landed and ctx.takeoff_alt_ned is None:
            return ground_setpoint(ctx)
        ctx.attitude.climb_hold(dt)          # full-attitude target with ArduCopter's thrust
        return hold_setpoint(ctx, dt)

    def _pva_setpoint(self, dt: float) -> Setpoint | None:
        """The streamed sample extrapolated to now (None: the stream was lost)."""
        ctx = self.ctx
        tg = ctx.targets.pva
        age = ctx.time_s - tg.t_s
        timeout = ctx.cfg.guided_timeout_s
        if ctx.wall() - tg.wall > timeout or age > timeout:
            ctx.say(4, "Guided: position target stream lost, holding position")
            ctx.hold_here()
            return None
        p, v, a = tg.pos, tg.vel, tg.acc
        h = 0.5 * age * age
        pos = (p[0] + v[0] * age + a[0] * h, p[1] + v[1] * age + a[1] * h,
               p[2] + v[2] * age + a[2] * h)
        vel = (v[0] + a[0] * age, v[1] + a[1] * age, v[2] + a[2] * age)
        ctx.shaper.reset(pos, vel)          # a later hold or goto starts from the reference
        yr = ctx.targets.yaw_rate
        ctx.yaw_sp = wrap_pi(ctx.yaw_sp + yr * dt)
        return Setpoint(ctx.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=a, yaw_rad=ctx.yaw_sp, yaw_rate_rad_s=yr)

    # ------------------------------------------------------------------ requests (in GUIDED)
    def takeoff(self, alt_rel_m: float) -> CommandResult:
        """Climb to alt_rel_m above home from where the vehicle stands (armed, landed)."""
        ctx = self.ctx
        p = ctx.pos()
        z = ctx.home_ned[2] - alt_rel_m
        ctx.takeoff_alt_ned = z
        ctx.shaper.reset(p)
        ctx.shaper.set_goal((p[0], p[1], z))
        ctx.targets.vel = None
        ctx.targets.pva = None
        ctx.say(6, f"Takeoff to {alt_rel_m:.1f} m")
        return CommandResult.ok()

    def reposition(self, pos_ned_m: Vec3, yaw_rad: float | None) -> CommandResult:
        """Go to pos_ned_m (NaN components: keep the current goal's)."""
        ctx = self.ctx
        if not ctx.armed or ctx.landed:
            return CommandResult(MavResult.DENIED, "Reposition: vehicle is not flying")
        cur = ctx.shaper.goal
        goal = tuple(cur[i] if math.isnan(pos_ned_m[i]) else float(pos_ned_m[i]) for i in range(3))
        if not _finite(*goal) or math.dist(goal, ctx.pos()) > 50_000:
            return CommandResult(MavResult.DENIED, "Reposition: target out of range")
        if goal[2] > ctx.home_ned[2] + 0.5:
            return CommandResult(MavResult.DENIED, "Reposition: target below home")
        ctx.targets.vel = None
        ctx.targets.pva = None
        ctx.shaper.set_goal(goal)
        if yaw_rad is not None and _finite(yaw_rad):
            ctx.yaw_sp = wrap_pi(yaw_rad)
        return CommandResult.ok()

    def set_target(self, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad, yaw_rate_rad_s,
                   sample_time_s: float | None) -> CommandResult:
        """SET_POSITION_TARGET_*: see the module docstring."""
        ctx = self.ctx
        tg = ctx.targets
        for v in (pos_ned_m, vel_ned_m_s, accel_ned_m_s2):
            if v is not None and (len(v) != 3 or not _finite(*v)):
                return CommandResult(MavResult.DENIED, "Target ignored: not finite")
        if yaw_rad is not None and not _finite(yaw_rad):
            return CommandResult(MavResult.DENIED, "Target ignored: bad yaw")
        if not ctx.armed or (ctx.landed and ctx.takeoff_alt_ned is None):
            return CommandResult(MavResult.DENIED, "Target ignored: vehicle is not flying")
        tg.att = None
        if pos_ned_m is not None:
            if math.dist(pos_ned_m, ctx.pos()) > 50_000:
                return CommandResult(MavResult.DENIED, "Target ignored: out of range")
            if vel_ned_m_s is None and accel_ned_m_s2 is None:
                tg.vel = None
                tg.pva = None
                if ctx.caps.n_arm_joints and not ctx.landed and \
                        math.dist(pos_ned_m, ctx.shaper.goal) <= ctx.cfg.arm_step_max_m:
                    # an arm airframe: a short move goes to the controller as a step, its
                    # reference (ARM_MOVE_T septic) shapes it; farther ones as ArduCopter's
                    ctx.shaper.reset(tuple(float(v) for v in pos_ned_m))
                else:
                    ctx.shaper.set_goal(pos_ned_m)
            elif vel_ned_m_s is not None:
                # a trajectory sample: passthrough, extrapolated to now
                t = ctx.time_s if sample_time_s is None or not _finite(sample_time_s) \
                    else float(sample_time_s)
                tg.pva = PvaTarget(tuple(float(v) for v in pos_ned_m),
                                   tuple(float(v) for v in vel_ned_m_s),
                                   tuple(float(v) for v in accel_ned_m_s2) if accel_ned_m_s2
                                   else (0.0, 0.0, 0.0), t, ctx.wall())
                tg.vel = None
            else:
                tg.vel = None
                tg.pva = None
                ctx.shaper.reset(pos_ned_m, (0.0, 0.0, 0.0))
        elif vel_ned_m_s is not None or accel_ned_m_s2 is not None:
            tg.vel = (vel_ned_m_s or (0.0, 0.0, 0.0), accel_ned_m_s2, ctx.wall())
            tg.att = None
            tg.pva = None
        if yaw_rad is not None:
            ctx.yaw_sp = wrap_pi(yaw_rad)
            tg.yaw_rate = 0.0
        elif yaw_rate_rad_s is not None and _finite(yaw_rate_rad_s):
            tg.yaw_rate = max(-10.0, min(10.0, yaw_rate_rad_s))
        return CommandResult.ok()

    def set_attitude(self, q_ned_frd, thrust: float | None) -> CommandResult:
        """SET_ATTITUDE_TARGET, ArduCopter's meaning: thrust is a climb rate (0.5 = hold the
        height, 0/1 = full descent/climb at PILOT_SPEED_DN/UP); body rates are ignored."""
        ctx = self.ctx
        if q_ned_frd is None or len(q_ned_frd) != 4 or not _finite(*q_ned_frd):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: bad quaternion")
        n = math.sqrt(sum(v * v for v in q_ned_frd))
        if not 0.5 < n < 1.5:
            return CommandResult(MavResult.DENIED, "Attitude target ignored: quaternion not unit")
        q = tuple(v / n for v in q_ned_frd)
        thr = 0.5 if thrust is None or not _finite(thrust) else max(0.0, min(1.0, thrust))
        if not ctx.armed or (ctx.landed and thr <= 0.5):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: vehicle is not flying")
        cfg = ctx.cfg
        climb = (thr - 0.5) * 2.0 * (cfg.pilot_speed_up_m_s if thr > 0.5
                                      else cfg.pilot_speed_dn_m_s)
        roll, pitch, _ = quat_to_euler(q)
        lim = cfg.angle_max_rad
        if abs(roll) > lim + 1e-6 or abs(pitch) > lim + 1e-6:
            ctx.say(4, "Attitude target limited to ANGLE_MAX")
        if ctx.targets.att is None:
            ctx.hold_z = ctx.pos()[2]
        ctx.targets.att = (q, climb, ctx.wall())
        ctx.targets.vel = None
        ctx.targets.pva = None
        return CommandResult.ok()
