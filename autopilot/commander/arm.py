"""The arm's target on the commander side (issue #10): joint ranges, the output-channel maps
ground stations use, and the one ArmTarget the commander holds and puts on every Setpoint.

Maps (docs/mavlink.md "Arm"):
- PWM (MAV_CMD_DO_SET_SERVO, mission "Set servo" items, the SERVO_OUTPUT_RAW view): joint j on
  output channel `ArmJoint.servo` (1-based; 9 and 10), ArduPilot's SERVOn_MIN / SERVOn_TRIM /
  SERVOn_MAX / SERVOn_REVERSED: MIN <-> the lower end of the joint range, TRIM <-> its middle,
  MAX <-> its upper end, piecewise linear (plain linear with the defaults 1000/1500/2000);
  REVERSED = 1 swaps the ends. PWM outside [MIN, MAX] is refused.
- normalized (MAV_CMD_DO_SET_ACTUATOR): -1 <-> lower end, +1 <-> upper end, linear.

Held target (`ArmTargets`): every new target gets the next `seq`. Joint targets and body-frame
tip targets are kept in every mode; a world-fixed tip target (local NED) is released when the
vehicle leaves GUIDED / AUTO (it would drag the arm along a flight elsewhere, RTL, LAND): it
becomes a joint target at the joints' present reference. Joint values are refused outside the
joint range (MAV_RESULT_DENIED with a reason); tip targets are checked for sanity only, the
controller clamps them to the workspace and says so.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.types import ArmTarget, ArmTargetKind, Vec3
from autopilot.vehicle_api import CommandResult, MavResult

JOINT_SERVO_CHANNELS = (9, 10)          # 1-based output channels of joints 1, 2
TIP_LIMIT_M = 10_000.0                  # a tip target farther than this from the origin: nonsense


@dataclass(frozen=True, slots=True)
class ArmJoint:
    """One joint's range [rad] and its output channel's PWM map [us]."""
    lo: float
    hi: float
    servo: int
    pwm_min: float = 1000.0
    pwm_max: float = 2000.0
    pwm_trim: float = 1500.0
    reversed: bool = False

    @property
    def mid(self) -> float:
        return 0.5 * (self.lo + self.hi)

    def pwm_to_rad(self, pwm: float) -> float:
        """PWM [us] -> joint angle [rad]; ValueError (with the reason) outside [MIN, MAX]."""
        lo_p, hi_p, trim = self.pwm_min, self.pwm_max, self.pwm_trim
        if not (math.isfinite(pwm) and lo_p <= pwm <= hi_p):
            raise ValueError(f"PWM {pwm:g} outside {lo_p:g}..{hi_p:g}")
        if pwm >= trim:
            s = (pwm - trim) / (hi_p - trim) if hi_p > trim else 0.0
        else:
            s = -(trim - pwm) / (trim - lo_p) if trim > lo_p else 0.0
        if self.reversed:
            s = -s
        return self.mid + s * 0.5 * (self.hi - self.lo)

    def rad_to_pwm(self, rad: float) -> float:
        """Joint angle [rad] -> PWM [us] (clamped to [MIN, MAX]); NaN for NaN."""
        if not math.isfinite(rad):
            return math.nan
        half = 0.5 * (self.hi - self.lo)
        s = max(-1.0, min(1.0, (rad - self.mid) / half)) if half > 0 else 0.0
        if self.reversed:
            s = -s
        return self.pwm_trim + s * ((self.pwm_max - self.pwm_trim) if s >= 0
                                    else (self.pwm_trim - self.pwm_min))

    def norm_to_rad(self, v: float) -> float:
        """DO_SET_ACTUATOR value in [-1, 1] -> joint angle; ValueError outside."""
        if not (math.isfinite(v) and -1.0 <= v <= 1.0):
            raise ValueError(f"value {v:g} outside -1..1")
        return self.mid + v * 0.5 * (self.hi - self.lo)

    def rad_to_norm(self, rad: float) -> float:
        half = 0.5 * (self.hi - self.lo)
        return (rad - self.mid) / half if half > 0 else 0.0

    def check(self, rad: float) -> str:
        """'' if `rad` is a valid target for this joint, else the reason."""
        if not math.isfinite(rad):
            return "not a number"
        if not self.lo - 1e-9 <= rad <= self.hi + 1e-9:
            return f"{rad:.3f} rad outside {self.lo:.3f}..{self.hi:.3f}"
        return ""


@dataclass(frozen=True, slots=True)
class ArmConfig:
    joints: tuple[ArmJoint, ...]

    @staticmethod
    def from_params(params, n_joints: int, limits=()) -> "ArmConfig":
        """Joint j (1-based): range ARM_Jj_MIN..ARM_Jj_MAX [rad], inside the airframe's
        mechanical range `limits[j-1]` (lo, hi) when given (`joint_limits(airframe)`); PWM map
        of its channel SERVOn_MIN/TRIM/MAX/REVERSED (n = JOINT_SERVO_CHANNELS[j-1])."""
        joints = []
        for j in range(min(n_joints, len(JOINT_SERVO_CHANNELS))):
            ch = JOINT_SERVO_CHANNELS[j]
            lo, hi = float(params[f"ARM_J{j + 1}_MIN"]), float(params[f"ARM_J{j + 1}_MAX"])
            lo, hi = min(lo, hi), max(lo, hi)
            if j < len(limits):
                mlo, mhi = limits[j]
                lo, hi = max(lo, mlo), min(hi, mhi)
                if lo >= hi:                              # no overlap: the mechanical range
                    lo, hi = mlo, mhi
            pmin, pmax = float(params[f"SERVO{ch}_MIN"]), float(params[f"SERVO{ch}_MAX"])
            trim = min(max(float(params[f"SERVO{ch}_TRIM"]), pmin), pmax)
            joints.append(ArmJoint(min(lo, hi), max(lo, hi), ch, min(pmin, pmax),
                                   max(pmin, pmax), trim, bool(params[f"SERVO{ch}_REVERSED"])))
        return ArmConfig(tuple(joints))

    def joint_of_servo(self, channel: int) -> int | None:
        """0-based joint driven by 1-based output `channel`, or None."""
        for i, j in enumerate(self.joints):
            if j.servo == channel:
                return i
        return None


def joint_limits(airframe) -> tuple[tuple[float, float], ...]:
    """The mechanical range (lo, hi) [rad] of each joint of the airframe's arm (its `arm`
    section, sitl/components/arm.py); () without an arm."""
    comp = getattr(airframe, "component", None)
    arm = comp("arm") if comp is not None else None
    if arm is None:
        return ()
    return tuple((float(jt.range_rad[0]), float(jt.range_rad[1])) for jt in arm.joints)


class ArmTargets:
    """The commander's current ArmTarget (one per vehicle; `seq` grows per new target)."""

    def __init__(self, n_joints: int):
        self.n = n_joints
        self.target = ArmTarget(ArmTargetKind.NONE)
        self._seq = 0

    def _set(self, **kw) -> ArmTarget:
        """A new target (next seq); the same target again (a retransmission) keeps its seq, so
        the controller does not restart its reference."""
        t = ArmTarget(seq=self.target.seq, **kw)
        if t != self.target or self._seq == 0:
            self._seq += 1
            t = ArmTarget(seq=self._seq, **kw)
        self.target = t
        return t

    def set_joints(self, cfg: ArmConfig, values, present) -> CommandResult:
        """values: one per joint, None = unchanged (that joint keeps `present[j]`, the joint's
        present reference). DENIED (nothing changes) if all are None or any is out of range."""
        vals = list(values)[:self.n]
        vals += [None] * (self.n - len(vals))
        if all(v is None for v in vals):
            return CommandResult(MavResult.DENIED, "Arm: no joint value given (all NaN)")
        out = []
        for j, v in enumerate(vals):
            if v is None:
                p = present[j] if j < len(present) else cfg.joints[j].mid
                out.append(min(max(float(p), cfg.joints[j].lo), cfg.joints[j].hi))
                continue
            why = cfg.joints[j].check(v)
            if why:
                return CommandResult(MavResult.DENIED, f"Arm: joint {j + 1} {why}")
            out.append(float(v))
        self._set(kind=ArmTargetKind.JOINTS, joint_rad=tuple(out))
        return CommandResult.ok()

    def set_tip(self, tip_ned_m: Vec3 | None, tip_frd_m: Vec3 | None) -> CommandResult:
        v = tip_ned_m if tip_ned_m is not None else tip_frd_m
        if v is None or len(v) != 3 or not all(isinstance(x, (int, float)) and math.isfinite(x)
                                               for x in v):
            return CommandResult(MavResult.DENIED, "Arm: bad tip target")
        if math.sqrt(sum(x * x for x in v)) > TIP_LIMIT_M:
            return CommandResult(MavResult.DENIED, "Arm: tip target too far")
        v = tuple(float(x) for x in v)
        if tip_ned_m is not None:
            self._set(kind=ArmTargetKind.TIP, tip_ned_m=v)
        else:
            self._set(kind=ArmTargetKind.TIP, tip_frd_m=v)
        return CommandResult.ok()

    def release_world_tip(self, present) -> bool:
        """Leaving GUIDED/AUTO: a local-NED tip target becomes a joint target at `present`."""
        t = self.target
        if t.kind != ArmTargetKind.TIP or t.tip_ned_m is None:
            return False
        self._set(kind=ArmTargetKind.JOINTS,
                  joint_rad=tuple(float(x) for x in list(present)[:self.n]) or (0.0,) * self.n)
        return True
