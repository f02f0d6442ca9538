"""Lift, drag and pitching-moment coefficients of a lifting surface over the full circle of angle
of attack (notes VTOL_NOTES.md §3.2, "model A": attached flow blended into a flat plate, the
ArduPilot SIM_Plane / gz AdvancedLiftDrag family, with the corrections the notes list).

With alpha_e = wrap(alpha + tau delta) (a flap shifts the effective angle, thin-airfoil tau):

    attached (|alpha_e| < 90 deg):  C_L,a = C_L0 + C_La alpha_e
                                    C_D,a = C_D0 + C_L,a^2 / (pi e AR)
                                    C_m,a = C_m0 + C_ma alpha_e + C_md delta
    flat plate (every alpha_e):     C_L,p = 2 sign(alpha_e) sin^2(alpha_e) cos(alpha_e)
                                    C_D,p = C_D0 + C_D,fp sin^2(alpha_e)
                                    C_m,p = -C_N,p (0.25 - 0.175 (1 - 2 |alpha_e| / pi))
                                    (C_N,p = C_L,p cos + C_D,p sin: the centre of pressure moves
                                    from 0.325 c to 0.5 c at 90 deg and 0.675 c at 180 deg, the
                                    Khan-Nahon form of notes §2.3 / PX4 SIH aero.hpp)
    C = w C_a + (1 - w) C_p

Blend w: model A's sigmoid sigma (notes §3.2) is 1 - L(M(a0 - alpha)) L(M(a0 + alpha)) with the
logistic L(x) = 1 / (1 + e^-x) (the two exponentials of the printed form factor so), written
with the logistic so no exponent can overflow (the notes' "clip the exponent, not alpha"). Its
attached weight s = 1 - sigma is renormalised, w = (s(alpha) - s(90)) / (s(0) - s(90)), so that
w(0) = 1 with w'(0) = 0 (the lift slope at 0 is exactly C_La, model A's raw sigma leaves
1 - 2 e^-(M a0) of it) and w = 0 from |alpha| = 90 deg on (the flat plate alone behind the
wing, so C_L is 0 at +-90 and 180 deg with the flat plate's signs, and every coefficient is
continuous over the whole circle, including +-180 deg). No constant plateaus: every branch
varies with alpha.
"""
from __future__ import annotations

import math

HALF_PI = 0.5 * math.pi


def _logistic(x: float) -> float:
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-min(x, 700.0)))
    e = math.exp(max(x, -700.0))
    return e / (1.0 + e)


class SurfaceCoefficients:
    """C_L, C_D, C_m of one aero model (sitl.components.surfaces.AeroModel) as plain floats (it
    runs per surface per physics substep)."""

    def __init__(self, model):
        self.cl0, self.cla = model.cl0, model.cl_alpha_per_rad
        self.k_ind = 1.0 / (math.pi * model.oswald * model.aspect_ratio)
        self.cd0, self.cdfp = model.cd0, model.cd_flat_plate
        self.cm0, self.cma = model.cm0, model.cm_alpha_per_rad
        self.a0, self.m = model.stall_rad, model.blend_m
        self._s90 = self._s(HALF_PI)
        self._norm = 1.0 / (self._s(0.0) - self._s90)
        self._fast = self.m * (HALF_PI + self.a0) < 700.0

    def _s(self, a: float) -> float:
        return _logistic(self.m * (self.a0 - a)) * _logistic(self.m * (self.a0 + a))

    def _s_fast(self, a: float) -> float:
        """_s for |a| < 90 deg: the exponents stay below M (90 deg + a0) < 700 (checked)."""
        m, a0, exp = self.m, self.a0, math.exp
        return 1.0 / ((1.0 + exp(m * (a - a0))) * (1.0 + exp(-m * (a + a0))))

    def blend(self, alpha: float) -> float:
        """Attached-flow weight w(alpha) in [0, 1]; 0 for |alpha| >= 90 deg."""
        if not -HALF_PI < alpha < HALF_PI:
            return 0.0
        s = self._s_fast(alpha) if self._fast else self._s(alpha)
        return max(0.0, (s - self._s90) * self._norm)

    def __call__(self, alpha: float, delta: float = 0.0, tau: float = 0.0,
                 cm_delta: float = 0.0) -> tuple[float, float, float]:
        """(C_L, C_D, C_m) at angle of attack alpha [rad, any] with a flap of effectiveness tau
        deflected by delta [rad]."""
        a = alpha + tau * delta
        if not -math.pi < a <= math.pi:
            a = math.atan2(math.sin(a), math.cos(a))
        sa, ca = math.sin(a), math.cos(a)
        s2 = sa * sa
        clp = 2.0 * s2 * ca if a >= 0.0 else -2.0 * s2 * ca
        cdp = self.cd0 + self.cdfp * s2
        cn = clp * ca + cdp * sa
        cmp_ = -cn * (0.25 - 0.175 * (1.0 - abs(a) / HALF_PI))
        w = self.blend(a)
        if w == 0.0:
            return clp, cdp, cmp_
        cla = self.cl0 + self.cla * a
        cda = self.cd0 + cla * cla * self.k_ind
        cma = self.cm0 + self.cma * a + cm_delta * delta
        v = 1.0 - w
        return w * cla + v * clp, w * cda + v * cdp, w * cma + v * cmp_
