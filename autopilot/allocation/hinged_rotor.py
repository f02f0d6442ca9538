"""Rotors on servo hinges: from the block's virtual force v back to (thrust, servo angles).

2-DOF (`TiltedRotor`, seed 000 eq. 16): f = |v|, alpha = asin(P^b / f), beta = atan2(P^a, P^c)
(the printed "arcsin(P_i^a, f_i)" is a typo). Of the two solutions (alpha, beta) and
(pi - alpha, beta + pi), each unwrapped to the equivalent angle nearest the servo's measured (or
last commanded) angle, the one needing the smaller servo motion is taken; ranged servos only
take solutions inside their range (else the nearest clamp, reported as saturation). Near
alpha = +-90 deg (gimbal lock: beta undefined) beta is held and alpha is the best angle on the
held beta's circle. 1-DOF (`HingedRotor`): angle = atan2(v2, v1), f = |v|, with the same
unwrapping and range handling.

Both: servo lead (TILT_SERVO_LEAD: target + T * d(target)/dt, the rate low-passed over 20 ms
and limited to the servo's slew rate, removes a first-order servo's ramp lag), and optionally
the thrust projected on the measured (lagging) axis, f = max(0, v . g(measured)), with a servo
more than 3 deg off its target reported as saturation (TILT_ALLOC_PROJ).
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.allocation.blocks import HingeSpec
from sitl.tilt_modules import tilt_direction

TWO_PI = 2.0 * math.pi
ALIGNED_COS = math.cos(math.radians(3.0))   # measured axis within 3 deg of the allocated one


def nearest(angle: float, ref: float) -> float:
    """The angle equivalent to `angle` (mod 2 pi) nearest `ref`."""
    return ref + (angle - ref + math.pi) % TWO_PI - math.pi


def fit(a: float, ref: float, rng) -> tuple[float, bool]:
    """The equivalent of a (mod 2 pi) nearest ref inside the range; (clamped, False) if no
    equivalent is inside."""
    a = nearest(a, ref)
    if rng is None:
        return a, True
    inside = [a + k * TWO_PI for k in (-2, -1, 0, 1, 2) if rng[0] <= a + k * TWO_PI <= rng[1]]
    if inside:
        return min(inside, key=lambda x: abs(x - ref)), True
    return min(rng[1], max(rng[0], a)), False


class TiltedRotor:
    """A rotor on a 2-DOF (alpha inner, beta outer) hinge; v in its base frame."""
    dof = 2

    def __init__(self, spec: HingeSpec):
        self.spec = spec
        self.base = np.asarray(spec.basis_frd, float)
        sa, sb = spec.specs
        self.ranges = (sa.range_rad, sb.range_rad)
        self.lead = (0.0, 0.0) if spec.ideal else (sa.time_constant_s, sb.time_constant_s)
        self.max_rate = (sa.max_rate_rad_s, sb.max_rate_rad_s)
        self.lock_sin = math.sin(math.radians(3.0))
        self.cmd = [0.0, 0.0]          # sent to the servos (target + lead)
        self.tgt = [0.0, 0.0]          # allocated (eq. 16)
        self.rate = [0.0, 0.0]
        self.meas: list[float] | None = None
        self.level = self.pick(1.0, (self.base.T @ np.array([0.0, 0.0, -1.0])).tolist(),
                               0.0, 0.0)[:2]

    def direction(self, angles) -> tuple[float, float, float]:
        a, b = angles
        ca = math.cos(a)
        return (ca * math.sin(b), math.sin(a), ca * math.cos(b))

    def pick(self, f: float, v, ref_a: float, ref_b: float) -> tuple[float, float, bool]:
        """Continuous (alpha, beta) of base-frame force v; third: no in-range solution."""
        pa, pb, pc = float(v[0]), float(v[1]), float(v[2])
        h = math.hypot(pa, pc)
        if h < self.lock_sin * f:            # gimbal lock: hold beta, best alpha on its circle
            b = ref_b
            a0 = math.atan2(pb, pa * math.sin(b) + pc * math.cos(b))
            return nearest(a0, ref_a), b, False
        a0 = math.asin(max(-1.0, min(1.0, pb / f)))
        b0 = math.atan2(pa, pc)
        ra, rb = self.ranges
        if ra is None and rb is None:        # continuous servos: fast path
            a1, b1 = nearest(a0, ref_a), nearest(b0, ref_b)
            a2, b2 = nearest(math.pi - a0, ref_a), nearest(b0 + math.pi, ref_b)
            if abs(a2 - ref_a) + abs(b2 - ref_b) < abs(a1 - ref_a) + abs(b1 - ref_b):
                return a2, b2, False
            return a1, b1, False
        best = None
        for a, b in ((a0, b0), (math.pi - a0, b0 + math.pi)):
            a, ok_a = fit(a, ref_a, ra)
            b, ok_b = fit(b, ref_b, rb)
            cost = abs(a - ref_a) + abs(b - ref_b) + (0.0 if ok_a and ok_b else 100.0)
            if best is None or cost < best[0]:
                best = (cost, a, b)
        return best[1], best[2], best[0] >= 100.0

    def step(self, v, f: float, failed: bool, k_rate: float, dt: float, use_lead: bool,
             project: bool) -> tuple[float, bool]:
        """Angles for force v (|v| = f) into cmd/tgt; returns (thrust to make, clamped)."""
        tgt, m = self.tgt, self.meas
        refs = m if m is not None else tgt
        clamped = False
        if failed or f < 1e-6:
            new = (tgt[0], tgt[1])
            if failed:
                f = 0.0
        else:
            a, b, clamped = self.pick(f, v, refs[0], refs[1])
            new = (a, b)
        lead = self.lead if use_lead else (0.0, 0.0)
        for k in range(self.dof):
            if k_rate > 0.0:                  # target rates, within the servos' slew limits
                r = self.max_rate[k]
                self.rate[k] = max(-r, min(r, self.rate[k] + k_rate * (
                    (new[k] - tgt[k]) / dt - self.rate[k])))
            tgt[k] = new[k]
            self.cmd[k] = new[k] + lead[k] * self.rate[k]
        if project and m is not None and f > 0.0:
            g = self.direction(m)
            along = v[0] * g[0] + v[1] * g[1] + (v[2] * g[2] if len(g) > 2 else 0.0)
            if along < ALIGNED_COS * f:
                clamped = True                # a servo is still slewing: wrench not met
            f = max(0.0, along)
        return f, clamped

    def idle(self, armed: bool) -> None:
        """Armed: thrust axis vertical (ready for take-off); disarmed: servos centred."""
        if armed:
            for k in range(self.dof):
                ref = self.meas[k] if self.meas is not None else self.cmd[k]
                self.cmd[k] = nearest(self.level[k], ref)
        else:
            self.cmd = [0.0] * self.dof
        self.tgt = list(self.cmd)
        self.rate = [0.0] * self.dof

    def forward_dir_base(self, angles) -> np.ndarray:
        return tilt_direction(*angles)


class HingedRotor(TiltedRotor):
    """A rotor on a 1-DOF hinge; v = (v1, v2) on the basis [e1 e2] of the plane it sweeps."""
    dof = 1

    def __init__(self, spec: HingeSpec):
        self.spec = spec
        self.base = np.asarray(spec.basis_frd, float)          # 3 x 2
        s = spec.specs[0]
        self.ranges = (s.range_rad,)
        self.lead = (0.0,) if spec.ideal else (s.time_constant_s,)
        self.max_rate = (s.max_rate_rad_s,)
        self.cmd, self.tgt, self.rate = [0.0], [0.0], [0.0]
        self.meas = None
        up = self.base.T @ np.array([0.0, 0.0, -1.0])
        self.level = (math.atan2(float(up[1]), float(up[0])),)

    def direction(self, angles) -> tuple[float, float]:
        return (math.cos(angles[0]), math.sin(angles[0]))

    def pick(self, f: float, v, ref: float, _unused: float = 0.0) -> tuple[float, float, bool]:
        q, ok = fit(math.atan2(float(v[1]), float(v[0])), ref, self.ranges[0])
        return q, 0.0, not ok

    def step(self, v, f, failed, k_rate, dt, use_lead, project):
        tgt, m = self.tgt, self.meas
        ref = m[0] if m is not None else tgt[0]
        clamped = False
        if failed or f < 1e-6:
            new = (tgt[0],)
            if failed:
                f = 0.0
        else:
            q, _, clamped = self.pick(f, v, ref)
            new = (q,)
        lead = self.lead if use_lead else (0.0,)
        if k_rate > 0.0:
            r = self.max_rate[0]
            self.rate[0] = max(-r, min(r, self.rate[0] + k_rate * (
                (new[0] - tgt[0]) / dt - self.rate[0])))
        tgt[0] = new[0]
        self.cmd[0] = new[0] + lead[0] * self.rate[0]
        if project and m is not None and f > 0.0:
            along = v[0] * math.cos(m[0]) + v[1] * math.sin(m[0])
            if along < ALIGNED_COS * f:
                clamped = True
            f = max(0.0, along)
        return f, clamped

    def forward_dir_base(self, angles) -> np.ndarray:
        return np.array([math.cos(angles[0]), math.sin(angles[0])])


def make_hinged(spec: HingeSpec) -> TiltedRotor:
    return TiltedRotor(spec) if spec.dof == 2 else HingedRotor(spec)
