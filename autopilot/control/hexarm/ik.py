"""Tip targets -> desired attitude and joint angles (seed 001 eq. 29-33), CoM-relative (notes 1.8).

Eq. 29 places the *base* at the CoM target x_d; the consistent reading places the CoM there:
y_d = x_d + R_d (p_t(r_d) - p_c(r_d)), and for this arm p_t - p_c = s m0/m + L1 u1 + L2 u12 with
the virtual lengths L1, L2 (`ArmModelParams.virtual_lengths`), so eq. 33 is the planar 2-link IK
of (L1, L2). In FRD the thrust axis is -z: R_d's third column is b3 = -alpha/|alpha| (eq. 30),
b2 = sigma (b3 x d)/|b3 x d| with d = y_d - x_d (eq. 31), b1 = b2 x b3 (eq. 32): sigma = +1
puts the tip forward (+x body, between the front spokes), sigma = -1 aft. With R_d' d = (a, 0, b)
(eq. 33), the arm must reach w = (a, b) - s_xz m0/m in the body x-z plane:
    cos r2 = (|w|^2 - L1^2 - L2^2) / (2 L1 L2),   r1 = atan2(-w_x, w_z) - atan2(L2 sin r2, L1 + L2 cos r2)
Four solutions: sigma x elbow sign. Derivatives of r_d follow from the Jacobian of the virtual arm
(r' = J^-1 w', r'' = J^-1 (w'' - Jdot r')), analytic.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.control.hexarm import jets as jt
from autopilot.control.hexarm.model import ArmModelParams, cross3

TWO_PI = 2.0 * math.pi


def planar_ik(L1: float, L2: float, wx: float, wz: float) -> list[tuple[float, float]]:
    """The two elbow solutions (r1, r2) of L1 u1 + L2 u12 = (wx, ., wz), u = (-sin, 0, cos)."""
    c2 = (wx * wx + wz * wz - L1 * L1 - L2 * L2) / (2.0 * L1 * L2)
    c2 = max(-1.0, min(1.0, c2))
    out = []
    for sgn in (1.0, -1.0):
        r2 = sgn * math.acos(c2)
        r1 = math.atan2(-wx, wz) - math.atan2(L2 * math.sin(r2), L1 + L2 * math.cos(r2))
        out.append((r1, r2))
    return out


def planar_fk(L1: float, L2: float, r1: float, r2: float) -> tuple[float, float]:
    return (-L1 * math.sin(r1) - L2 * math.sin(r1 + r2), L1 * math.cos(r1) + L2 * math.cos(r1 + r2))


def attitude_from_alpha(b3: np.ndarray, h: np.ndarray, sigma: float) -> np.ndarray:
    """R_d = [b2 x b3 | b2 | b3], b2 = sigma (b3 x h)/|b3 x h| (eq. 31-32, FRD)."""
    b2 = sigma * cross3(b3, h)
    b2 /= np.linalg.norm(b2)
    return np.array([cross3(b2, b3), b2, b3]).T


def ik_solutions(params: ArmModelParams, alpha, x_d, y_d) -> list[tuple[np.ndarray, np.ndarray]]:
    """All four (R_d, r_d) with R_d e = alpha/|alpha| and x_d + R_d (p_t - p_c)(r_d) = y_d
    (eq. 30-33; the target must lie in the workspace)."""
    L1, L2 = params.virtual_lengths()
    s0 = np.asarray(params.shoulder_frd, float) * params.m0 / params.m
    alpha = np.asarray(alpha, float)
    b3 = -alpha / np.linalg.norm(alpha)
    d = np.asarray(y_d, float) - np.asarray(x_d, float)
    sols = []
    for sigma in (1.0, -1.0):
        Rd = attitude_from_alpha(b3, d, sigma)
        w = Rd.T @ d
        for r1, r2 in planar_ik(L1, L2, w[0] - s0[0], w[2] - s0[2]):
            sols.append((Rd, np.array([r1, r2])))
    return sols


def _wrap_near(a: float, ref: float) -> float:
    """a + 2 pi k nearest ref (a non-finite input passes through: the caller rejects it)."""
    d = (a - ref) / TWO_PI
    return a - TWO_PI * round(d) if math.isfinite(d) else a


class TipIK:
    """Continuous tip-target IK along a manoeuvre (eq. 29-33 with the notes' CoM reading).

    Branch choice: the sign sigma (forward / aft reach) is chosen when a tip target starts, from
    the current heading (the one needing the smaller turn), and kept; the elbow sign is chosen
    then as the sign of the current elbow angle r2 (the branch the arm is on: the two branches
    meet only at a straight elbow, so this is the continuous choice), and for a straight elbow
    (|r2| < `straight_rad`, e.g. the hanging pose r = 0, where both are equally near) the
    `preferred_elbow` (-1: r2 < 0, the seed's Fig. 3 branch; +1: r2 > 0; ARM_IK_ELBOW); then
    kept; r1 is unwrapped next to the previous r_d. Singular pose (d along the thrust axis: |b3 x d| < `singular_m`): the
    heading is held at the last b1 instead of following d (the hanging pose has every heading).
    Workspace: |w| is clamped into [|L1 - L2| + margin, L1 + L2 - margin] and reported."""

    def __init__(self, params: ArmModelParams, margin_m: float = 0.01, singular_m: float = 0.005,
                 preferred_elbow: float = -1.0, straight_rad: float = 0.05):
        self.set_params(params)
        self.margin = margin_m
        self.singular_m = singular_m
        self.preferred_elbow = preferred_elbow
        self.straight_rad = straight_rad
        self.reset()

    def set_params(self, params: ArmModelParams):
        self.params = params
        self.L1, self.L2 = params.virtual_lengths()
        self.s0 = np.asarray(params.shoulder_frd, float) * params.m0 / params.m

    def reset(self):
        self.sigma: float | None = None
        self.elbow: float | None = None
        self.last_r: np.ndarray | None = None
        self.last_b1: np.ndarray | None = None
        self.clamped = False
        self.clamp_reason = ""
        self.singular = False

    def start(self, R: np.ndarray, r_now, preferred_elbow: float | None = None) -> None:
        """A new tip target: re-choose the branch from the current attitude and joints
        (`preferred_elbow`: the branch from a straight elbow, None = keep the current setting)."""
        if preferred_elbow is not None:
            self.preferred_elbow = -1.0 if preferred_elbow < 0 else 1.0
        self.sigma = None
        self.elbow = None
        self.last_r = np.asarray(r_now, float).copy()
        self.last_b1 = R[:, 0].copy()

    def solve(self, b3j, dj, R_now: np.ndarray | None = None):
        """b3j, dj: jets of the thrust axis b3 and of d = y_d - x_d (NED). Returns the jets of
        R_d's columns (b1, b2, b3) and of r_d."""
        p3 = jt.cross(b3j, dj)
        n_perp = float(np.linalg.norm(p3[0]))
        if self.last_b1 is None:
            self.last_b1 = (R_now[:, 0] if R_now is not None else np.array([1.0, 0.0, 0.0])).copy()
        if n_perp < self.singular_m:
            # hanging pose: keep the last heading (b2 from b3 x last b1)
            self.singular = True
            hj = jt.const(self.last_b1)
            sigma = 1.0
            p3 = jt.cross(b3j, hj)
        else:
            self.singular = False
            if self.sigma is None:
                ref = R_now[:, 0] if R_now is not None else self.last_b1
                b2 = cross3(b3j[0], dj[0]) / n_perp
                self.sigma = 1.0 if cross3(b2, b3j[0]) @ ref >= 0.0 else -1.0
            sigma = self.sigma
        b2j, _ = jt.normalize(p3)
        b2j = (sigma * b2j[0], sigma * b2j[1], sigma * b2j[2])
        b1j = jt.cross(b2j, b3j)
        self.last_b1 = b1j[0].copy()
        # eq. 33: the virtual arm's target in the body x-z plane
        wx = jt.dot(b1j, dj)
        wz = jt.dot(b3j, dj)
        w = (np.array([wx[0] - self.s0[0], wz[0] - self.s0[2]]),
             np.array([wx[1], wz[1]]), np.array([wx[2], wz[2]]))
        rmax = self.L1 + self.L2 - self.margin
        rmin = abs(self.L1 - self.L2) + self.margin
        nw = float(np.linalg.norm(w[0]))
        self.clamped = False
        self.clamp_reason = ""
        if nw > rmax or nw < rmin:
            lim = rmax if nw > rmax else rmin
            self.clamped = True
            self.clamp_reason = (f"tip target {nw:.3f} m from the shoulder's reach centre, "
                                 f"clamped to {lim:.3f} m")
            if nw < 1e-9:
                w = (np.array([0.0, lim]), np.zeros(2), np.zeros(2))
            else:
                wn, _ = jt.normalize(w)
                w = (lim * wn[0], lim * wn[1], lim * wn[2])
        sols = planar_ik(self.L1, self.L2, w[0][0], w[0][1])
        ref_r = self.last_r if self.last_r is not None else np.zeros(2)
        if self.elbow is None:
            r2_now = _wrap_near(float(ref_r[1]), 0.0)
            if abs(r2_now) >= self.straight_rad:
                self.elbow = 1.0 if r2_now > 0.0 else -1.0
            else:
                self.elbow = -1.0 if self.preferred_elbow < 0 else 1.0
        r1, r2 = sols[0] if self.elbow > 0 else sols[1]
        r1 = _wrap_near(r1, ref_r[0])
        r2 = _wrap_near(r2, ref_r[1])
        r = np.array([r1, r2])
        self.last_r = r.copy()
        # derivatives by the virtual arm's Jacobian
        L1, L2 = self.L1, self.L2
        s1, c1 = math.sin(r1), math.cos(r1)
        s12, c12 = math.sin(r1 + r2), math.cos(r1 + r2)
        J = np.array([[-L1 * c1 - L2 * c12, -L2 * c12],
                      [-L1 * s1 - L2 * s12, -L2 * s12]])
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        Ji = np.array([[J[1, 1], -J[0, 1]], [-J[1, 0], J[0, 0]]]) / det
        rd1 = Ji @ w[1]
        q1 = rd1[0] + rd1[1]
        # Jdot r' = -(L1 u1 r1'^2 + L2 u12 q'^2), u = (-s, c) in (x, z)
        Jdr = -(L1 * np.array([-s1, c1]) * rd1[0] ** 2 + L2 * np.array([-s12, c12]) * q1 ** 2)
        rd2 = Ji @ (w[2] - Jdr)
        return (b1j, b2j, b3j), (r, rd1, rd2)
