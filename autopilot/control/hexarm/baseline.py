"""The baseline the seed argues against (notes 1.11): plain geometric control of the base that
ignores the arm's coupling, beside a joint PD with fixed-base gravity compensation.

- Base: Lee-style SE(3) control of the *base* CoM (total mass, the locked inertia at r = 0, no
  CoM-offset torque, no momentum coupling); its position target is the CoM target moved by the
  kinematics of the joint target, x0_d = x_d - R_d p_c(r_d); the attitude error is
  e_R = vee(R_d'R - R'R_d)/2, tau = -k_R e_R - k_w e_w + omega x J omega - J(omega^ R'R_d omega_d
  - R'R_d omega_d_dot), the thrust u = alpha . (R e) without dynamic extension.
- Joints: tau_r = -k_r e_r - k_rd e_rdot - (generalized gravity force of a fixed base at attitude
  R), i.e. the arm treated as a manipulator on a fixed base.
Same gains as Prop. 2 (`Prop2Gains`); reference and IK as Prop. 2 (tip mode: the IK run with a
level thrust axis, the base then sent where the kinematics put the CoM target).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.hexarm import jets as jt
from autopilot.control.hexarm.ik import TipIK
from autopilot.control.hexarm.model import (E_LIFT_FRD, G_NED, ArmModel, com_offset_frd,
                                            com_offset_jacobian_frd, cross3)
from autopilot.control.hexarm.prop2 import HexarmReference, Prop2Gains

_E = E_LIFT_FRD


@dataclass(slots=True)
class BaselineOutput:
    u: float
    tau: np.ndarray
    tau_r: np.ndarray
    R_d: np.ndarray
    r_d: np.ndarray
    x0_d: np.ndarray
    r_d_dot: np.ndarray | None = None


class BaselineLaw:
    def __init__(self, model: ArmModel, gains: Prop2Gains, a_g=G_NED):
        self.model = model
        self.g = gains
        self.a_g = np.asarray(a_g, float)
        self.ik = TipIK(model.params)
        self._set_inertia()

    def _set_inertia(self):
        self.model.evaluate(np.zeros(2))
        self.J_locked = self.model.M0[0:3, 0:3].copy()      # about the base CoM, r = 0
        self.m = self.model.m

    def set_model(self, model: ArmModel):
        self.model = model
        self.ik.set_params(model.params)
        self._set_inertia()

    def step(self, R, omega, x0, v0, r, rdot, ref: HexarmReference) -> BaselineOutput:
        """x0, v0: base CoM position and velocity (NED)."""
        g = self.g
        p = self.model.params
        m = self.m
        xd = ref.xd
        # joint target and heading (tip mode: IK for a level thrust axis)
        if ref.tip_d is not None:
            b3 = jt.const(np.array([0.0, 0.0, 1.0]))
            dj = (ref.tip_d[0] - xd[0], ref.tip_d[1] - xd[1], ref.tip_d[2] - xd[2])
            cols, rdj = self.ik.solve(b3, dj, R)
            b1 = cols[0][0]
            yaw = (math.atan2(b1[1], b1[0]), 0.0, 0.0)
            r_d, r_d1 = rdj[0], rdj[1]
        else:
            yaw = ref.yaw_d
            r_d, r_d1 = ref.r_d[0], ref.r_d[1]
        cy, sy = math.cos(yaw[0]), math.sin(yaw[0])
        Ryaw = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
        x0_d = xd[0] - Ryaw @ com_offset_frd(p, r_d)
        v0_d = xd[1] - Ryaw @ (com_offset_jacobian_frd(p, r_d) @ r_d1)
        e_x = x0 - x0_d
        e_v = v0 - v0_d
        A = (m * xd[2] - g.k_x * e_x - g.k_v * e_v - m * self.a_g, m * xd[3], m * xd[4])
        nrm, _ = jt.normalize(A)
        b3 = jt.neg(nrm)
        h = (np.array([cy, sy, 0.0]), yaw[1] * np.array([-sy, cy, 0.0]),
             yaw[2] * np.array([-sy, cy, 0.0]) - yaw[1] ** 2 * np.array([cy, sy, 0.0]))
        b2, _ = jt.normalize(jt.cross(b3, h))
        b1 = jt.cross(b2, b3)
        Rd = np.array([b1[0], b2[0], b3[0]]).T
        Rd1 = np.array([b1[1], b2[1], b3[1]]).T
        Rd2 = np.array([b1[2], b2[2], b3[2]]).T
        W1 = Rd.T @ Rd1
        A2 = Rd.T @ Rd2
        wd = 0.5 * np.array([W1[2, 1] - W1[1, 2], W1[0, 2] - W1[2, 0], W1[1, 0] - W1[0, 1]])
        wd_dot = 0.5 * np.array([A2[2, 1] - A2[1, 2], A2[0, 2] - A2[2, 0], A2[1, 0] - A2[0, 1]])
        u = float(A[0] @ (R @ _E))
        E = Rd.T @ R
        S = 0.5 * (E - E.T)
        e_R = np.array([S[2, 1], S[0, 2], S[1, 0]])
        Et_wd = E.T @ wd
        e_w = omega - Et_wd
        J = self.J_locked
        tau = (-g.k_R * e_R - g.kw_vec() * e_w + cross3(omega, J @ omega)
               - J @ (cross3(omega, Et_wd) - E.T @ wd_dot))
        # fixed-base gravity load on the joints, sum_i m_i g_body . dp_i/dr
        g_body = R.T @ self.a_g
        gen = self._joint_gravity(r, g_body)
        tau_r = -g.k_r * (r - r_d) - g.k_rd * (rdot - r_d1) - gen
        return BaselineOutput(u, tau, tau_r, Rd, np.asarray(r_d, float), x0_d,
                              np.asarray(r_d1, float))

    def _joint_gravity(self, r, g_body) -> np.ndarray:
        p = self.model.params
        # sum_i m_i dp_i/dr = m dp_c/dr
        return (p.m * com_offset_jacobian_frd(p, r)).T @ g_body
