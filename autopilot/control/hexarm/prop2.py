"""Prop. 2 of seed 001 (eq. 15, 20-25, 39, 43): backstepping on the Cayley retraction for the
hexarm in CoM coordinates, with the dynamic extension on thrust (u, udot are controller states,
uddot the input) and the joints in the same law. Written in NED/FRD: e = (0,0,-1), a_g = (0,0,g);
every formula of the seed is coordinate-free apart from these two vectors.

    e_x = x - x_d, e_u = u - u_d, e_w = omega - R'R_d omega_d, e_R = cay^-1(R_d'R), e_r = r - r_d
    alpha = m xddot_d - k_x e_x - k_v e_xdot - m a_g,  R_d e = alpha/|alpha|,  u_d = |alpha|   (15)
    w_u  = dcay(e_R)' e u_d = dcay(-e_R) e u_d,   y = R' e_xdot
    et_u = e_udot + e'y / k_u                                                                   (23)
    et_w = e_w + w_u^ y / k_R                                                                   (24)
    s = [R'R_d omega_d - w_u^ y / k_R ; r_d_dot],  b = M(r) s,  z = xi - s = [et_w; e_rdot]     (25)
    uddot = -k_u e_u - k_ud et_u + u_d'' - (e_xddot'R e + e_xdot'R omega^ e)/k_u
    tau   = -k_R e_R - k_w et_w - mu x omega + C'e u/m        + [bdot + Mdot z/2]_omega
    tau_r = -k_r e_r - k_rd e_rdot - xi'dM/dr xi/2 + M_vr'e u/m + [bdot + Mdot z/2]_r
(the print's R'R_d e_R is e_R itself; signs and transposes lost in the print are the ones for
which V-dot collapses to eq. 43, notes 1.6). The heading about alpha comes from a commanded yaw
(joint mode) or from the tip target (tip mode, eq. 29-33, `ik.TipIK`).

V (eq. 39) uses Psi(e_R) = 2 k_R ln(1 + |e_R|^2/4) for the attitude term, the form whose
derivative is exactly k_R e_R'e_w with the Cayley map (notes 1.7 (B)); predicted
V-dot = -k_v |e_xdot|^2 - et_w'K_w et_w - k_rd |e_rdot|^2 - k_ud et_u^2 (eq. 43).
K_w = diag(k_w, k_w, k_w_yaw) (body axes): the proof needs only K_w > 0, and the yaw axis's
small inertia wants a smaller damping gain than roll/pitch with lagging rotors.
All time derivatives of the references are analytic (`jets`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.hexarm import jets as jt
from autopilot.control.hexarm.cayley import cay_inv
from autopilot.control.hexarm.ik import TipIK
from autopilot.control.hexarm.model import E_LIFT_FRD, G_NED, ArmModel, cross3

_E = E_LIFT_FRD


@dataclass(frozen=True, slots=True)
class Prop2Gains:
    k_x: float = 12.6
    k_v: float = 8.4
    k_R: float = 9.0
    k_w: float = 1.2
    k_r: float = 2.0
    k_rd: float = 0.3
    k_u: float = 400.0
    k_ud: float = 40.0
    k_w_yaw: float = -1.0       # k_omega about the body z axis (< 0: k_w); K_w = diag(k_w, k_w, k_w_yaw)

    def kw_vec(self) -> np.ndarray:
        """diag(K_w) in body FRD: any K_w > 0 keeps V-dot = -et_w'K_w et_w - ... (eq. 43)."""
        return np.array([self.k_w, self.k_w, self.k_w if self.k_w_yaw < 0.0 else self.k_w_yaw])


@dataclass(slots=True)
class HexarmReference:
    """What the law tracks at one instant. xd: (5, 3) CoM target and derivatives 1..4 (NED).
    Heading about alpha: `tip_d` (3, 3) tip target y_d and derivatives 1..2 (tip mode), else
    `yaw_d` (3,) yaw and derivatives 1..2. Joints: `r_d` (3, 2) angles and derivatives 1..2
    (ignored in tip mode: the IK sets them)."""
    xd: np.ndarray
    yaw_d: np.ndarray | None = None
    r_d: np.ndarray | None = None
    tip_d: np.ndarray | None = None


@dataclass(slots=True)
class Prop2Output:
    uddot: float
    tau: np.ndarray
    tau_r: np.ndarray
    V: float
    Vdot: float                 # predicted, eq. 43
    R_d: np.ndarray
    r_d: np.ndarray
    u_d: float
    e_x: np.ndarray
    e_R: np.ndarray
    e_r: np.ndarray
    r_d_dot: np.ndarray | None = None


class Prop2Law:
    """The law of Prop. 2 for one model (`ArmModel`) and gain set; `ik` holds the tip-mode
    branch state between steps."""

    def __init__(self, model: ArmModel, gains: Prop2Gains, a_g=G_NED):
        self.model = model
        self.g = gains
        self.a_g = np.asarray(a_g, float)
        self.ik = TipIK(model.params)
        self.kw = gains.kw_vec()

    def set_model(self, model: ArmModel):
        self.model = model
        self.ik.set_params(model.params)

    def desired(self, R, omega, x, v, u, udot, ref: HexarmReference):
        """alpha's jets, R_d's columns and r_d (jets) from the state and the reference."""
        g = self.g
        m = self.model.m
        xd = ref.xd
        Re = R @ _E
        e_x = x - xd[0]
        e_v = v - xd[1]
        e_a = self.a_g + Re * (u / m) - xd[2]
        e_j = (R @ cross3(omega, _E) * u + Re * udot) / m - xd[3]
        alpha = (m * xd[2] - g.k_x * e_x - g.k_v * e_v - m * self.a_g,
                 m * xd[3] - g.k_x * e_v - g.k_v * e_a,
                 m * xd[4] - g.k_x * e_a - g.k_v * e_j)
        nrm, ud = jt.normalize(alpha)
        b3 = jt.neg(nrm)                       # FRD: R_d e = alpha/|alpha| with e = -z
        if ref.tip_d is not None:
            dj = (ref.tip_d[0] - xd[0], ref.tip_d[1] - xd[1], ref.tip_d[2] - xd[2])
            cols, rdj = self.ik.solve(b3, dj, R)
        else:
            y = ref.yaw_d
            cy, sy = math.cos(y[0]), math.sin(y[0])
            h = (np.array([cy, sy, 0.0]), y[1] * np.array([-sy, cy, 0.0]),
                 y[2] * np.array([-sy, cy, 0.0]) - y[1] ** 2 * np.array([cy, sy, 0.0]))
            b2, _ = jt.normalize(jt.cross(b3, h))
            cols = (jt.cross(b2, b3), b2, b3)
            rdj = (ref.r_d[0], ref.r_d[1], ref.r_d[2])
        return (e_x, e_v, e_a), alpha, ud, cols, rdj

    def step(self, R, omega, x, v, r, rdot, u: float, udot: float,
             ref: HexarmReference) -> Prop2Output:
        """One evaluation of the law; the model must already be evaluated at r
        (`ArmModel.evaluate_reduced`)."""
        g = self.g
        mdl = self.model
        m = mdl.m
        (e_x, e_v, e_a), alpha, ud, cols, rdj = self.desired(R, omega, x, v, u, udot, ref)
        Rd = np.array([cols[0][0], cols[1][0], cols[2][0]]).T
        Rd1 = np.array([cols[0][1], cols[1][1], cols[2][1]]).T
        Rd2 = np.array([cols[0][2], cols[1][2], cols[2][2]]).T
        W1 = Rd.T @ Rd1
        A2 = Rd.T @ Rd2
        wd = 0.5 * np.array([W1[2, 1] - W1[1, 2], W1[0, 2] - W1[2, 0], W1[1, 0] - W1[0, 1]])
        wd_dot = 0.5 * np.array([A2[2, 1] - A2[1, 2], A2[0, 2] - A2[2, 0], A2[1, 0] - A2[0, 1]])
        Q = Rd.T @ R
        e_R = cay_inv(Q)
        Qt_wd = Q.T @ wd
        e_w = omega - Qt_wd
        u_d, u_d1, u_d2 = ud
        e_u = u - u_d
        e_ud = udot - u_d1
        y = R.T @ e_v
        et_u = e_ud + (_E @ y) / g.k_u
        nR2 = float(e_R @ e_R)
        kc = 2.0 / (4.0 + nR2)
        a_vec = 2.0 * _E - cross3(e_R, _E)
        w_u = kc * u_d * a_vec
        wxy = cross3(w_u, y)
        et_w = e_w + wxy / g.k_R
        r_d, r_d1, r_d2 = rdj
        e_r = r - r_d
        e_rd = rdot - r_d1
        s = np.empty(5)
        s[0:3] = Qt_wd - wxy / g.k_R
        s[3:5] = r_d1
        xi = np.empty(5)
        xi[0:3] = omega
        xi[3:5] = rdot
        z = xi - s
        M = mdl.M
        dM0, dM1 = mdl.dM[0], mdl.dM[1]
        Mdot = dM0 * rdot[0] + dM1 * rdot[1]
        mom = M @ xi
        mu = mom[0:3]
        # s-dot (analytic): e_R-dot = dcay^-1(-e_R) e_w
        eR_dot = e_w + 0.5 * cross3(e_R, e_w) + 0.25 * e_R * (e_R @ e_w)
        kc_dot = -4.0 * float(e_R @ eR_dot) / (4.0 + nR2) ** 2
        w_u_dot = (kc_dot * u_d + kc * u_d1) * a_vec - kc * u_d * cross3(eR_dot, _E)
        y_dot = -cross3(omega, y) + R.T @ e_a
        s_dot = np.empty(5)
        s_dot[0:3] = (-cross3(omega, Qt_wd) + Q.T @ wd_dot
                      - (cross3(w_u_dot, y) + cross3(w_u, y_dot)) / g.k_R)
        s_dot[3:5] = r_d2
        ff = Mdot @ s + M @ s_dot + 0.5 * (Mdot @ z)
        eu_m = _E * (u / m)
        Re = R @ _E
        uddot = (-g.k_u * e_u - g.k_ud * et_u + u_d2
                 - (e_a @ Re + e_v @ (R @ cross3(omega, _E))) / g.k_u)
        tau = (-g.k_R * e_R - self.kw * et_w - cross3(mu, omega) + mdl.C.T @ eu_m + ff[0:3])
        quad = 0.5 * np.array([xi @ dM0 @ xi, xi @ dM1 @ xi])
        tau_r = (-g.k_r * e_r - g.k_rd * e_rd - quad + mdl.Mvr.T @ eu_m + ff[3:5])
        terms = (0.5 * g.k_x * float(e_x @ e_x), 2.0 * g.k_R * math.log1p(0.25 * nR2),
                 0.5 * g.k_r * float(e_r @ e_r), 0.5 * g.k_u * e_u * e_u,
                 0.5 * m * float(e_v @ e_v), 0.5 * float(z @ M @ z), 0.5 * et_u * et_u)
        self.last_v_terms = terms      # (x, R, r, u, xdot, z, udot) parts of V
        V = sum(terms)
        Vdot = -(g.k_v * float(e_v @ e_v) + float(et_w @ (self.kw * et_w))
                 + g.k_rd * float(e_rd @ e_rd) + g.k_ud * et_u * et_u)
        return Prop2Output(float(uddot), tau, tau_r, V, Vdot, Rd, r_d, u_d, e_x, e_R, e_r,
                           np.asarray(r_d1, float))
