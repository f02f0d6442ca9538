"""The reference point stage after the estimator: which point of the vehicle the pipeline's
position and velocity are.

The estimators (truth, EKF, complementary) estimate the base: the IMU, GPS and baro sit on it
and simbridge's `position` is the base CoM (the body origin). For a rigid airframe that point is
the vehicle's CoM and the stage passes the estimate through. For an airframe with an arm
(sitl/components/arm.py) the stage applies seed 001's centre-of-mass change of coordinates
(eq. 5-8, eq. 8's missing 1/m restored) with the joint encoders of the frame:

    x = x0 + R p_c(r),   xdot = v0 + R (omega x p_c(r) + dp_c/dr rdot)

so that `Estimate.pos_ned_m` / `vel_ned_m_s` are the system CoM (what the controller of
Prop. 1-2 regulates, what LOCAL_POSITION_NED reports and what position targets mean), while
`q_ned_frd` / `omega_frd_rad_s` stay the base's; `joint_angle_rad` / `joint_rate_rad_s` carry
the encoders. `accel_ned_m_s2` stays the base's kinematic estimate. p_c and its Jacobian are the
model's (autopilot/control/hexarm/model.py, written out in floats for the per-step cost), with
the airframe's true arm parameters (the controller's ARM_MASS_SCALE is a model error of the
controller only).
"""
from __future__ import annotations

import math

from autopilot.types import Estimate, SensorFrame


class BaseIsCom:
    """Rigid airframes: the estimated base is the CoM."""
    name = "base"

    def update(self, est: Estimate, frame: SensorFrame) -> Estimate:
        return est


class ArmCom:
    """Airframes with the 2-link arm: base estimate + encoders -> system CoM (eq. 5-8).

    p_c(r) of the model (autopilot/control/hexarm/model.py: com_offset_frd) written out for
    the hot loop (plain floats, no per-step arrays; tests hold it against the model's
    com_offset_frd and com_offset_jacobian_frd): with u1 = (-sin r1, 0, cos r1),
    u12 = (-sin(r1+r2), 0, cos(r1+r2)) and m = m0 + m1 + m2,
        p_c = s (m1 + m2)/m + a u1 + b u12,   a = l1 (m1/2 + m2)/m,   b = l2 m2 / (2 m)
        dp_c/dt = a du1/dr1 rdot1 + b du12/dr (rdot1 + rdot2)."""
    name = "arm_com"

    def __init__(self, params, n_joints: int = 2):
        if int(n_joints) != 2:
            raise ValueError(f"the hexarm CoM stage needs a 2-joint arm, got {n_joints}")
        self.params = params
        self.n = 2
        m = params.m
        k = (params.m1 + params.m2) / m
        self._s = tuple(float(x) * k for x in params.shoulder_frd)
        self._a = params.l1 * (0.5 * params.m1 + params.m2) / m
        self._b = 0.5 * params.l2 * params.m2 / m
        self.last_offset_frd = (0.0, 0.0, 0.0)

    def offset_and_rate_frd(self, r, rdot) -> tuple[tuple[float, float, float],
                                                    tuple[float, float, float]]:
        """(p_c(r), dp_c/dr rdot) in base axes FRD."""
        a, b = self._a, self._b
        s1, c1 = math.sin(r[0]), math.cos(r[0])
        q = r[0] + r[1]
        s12, c12 = math.sin(q), math.cos(q)
        sx, sy, sz = self._s
        w1, w12 = a * rdot[0], b * (rdot[0] + rdot[1])
        return ((sx - a * s1 - b * s12, sy, sz + a * c1 + b * c12),
                (-w1 * c1 - w12 * c12, 0.0, -w1 * s1 - w12 * s12))

    def update(self, est: Estimate, frame: SensorFrame) -> Estimate:
        r, rd = frame.joint_angle_rad, frame.joint_rate_rad_s
        if len(r) != 2 or len(rd) != 2:
            # no encoder reading (a third-party simulator without the key): joints at 0, at rest
            r, rd = (0.0, 0.0), (0.0, 0.0)
        pc, dpc = self.offset_and_rate_frd(r, rd)
        w = est.omega_frd_rad_s
        # body-axes CoM velocity relative to the base: omega x p_c + dp_c/dr rdot
        dx = w[1] * pc[2] - w[2] * pc[1] + dpc[0]
        dy = w[2] * pc[0] - w[0] * pc[2] + dpc[1]
        dz = w[0] * pc[1] - w[1] * pc[0] + dpc[2]
        qw, qx, qy, qz = est.q_ned_frd
        n = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz) or 1.0
        qw, qx, qy, qz = qw / n, qx / n, qy / n, qz / n
        r00 = 1 - 2 * (qy * qy + qz * qz)
        r01 = 2 * (qx * qy - qw * qz)
        r02 = 2 * (qx * qz + qw * qy)
        r10 = 2 * (qx * qy + qw * qz)
        r11 = 1 - 2 * (qx * qx + qz * qz)
        r12 = 2 * (qy * qz - qw * qx)
        r20 = 2 * (qx * qz - qw * qy)
        r21 = 2 * (qy * qz + qw * qx)
        r22 = 1 - 2 * (qx * qx + qy * qy)
        p, v = est.pos_ned_m, est.vel_ned_m_s
        self.last_offset_frd = pc
        return Estimate(
            time_s=est.time_s,
            pos_ned_m=(p[0] + r00 * pc[0] + r01 * pc[1] + r02 * pc[2],
                       p[1] + r10 * pc[0] + r11 * pc[1] + r12 * pc[2],
                       p[2] + r20 * pc[0] + r21 * pc[1] + r22 * pc[2]),
            vel_ned_m_s=(v[0] + r00 * dx + r01 * dy + r02 * dz,
                         v[1] + r10 * dx + r11 * dy + r12 * dz,
                         v[2] + r20 * dx + r21 * dy + r22 * dz),
            q_ned_frd=est.q_ned_frd, omega_frd_rad_s=est.omega_frd_rad_s,
            accel_ned_m_s2=est.accel_ned_m_s2, valid_attitude=est.valid_attitude,
            valid_position=est.valid_position,
            joint_angle_rad=tuple(r), joint_rate_rad_s=tuple(rd))


def make_com_reference(airframe):
    """The stage for `airframe`: ArmCom with an `arm` component, else BaseIsCom."""
    arm = airframe.component("arm")
    if arm is None:
        return BaseIsCom()
    from autopilot.control.hexarm.model import ArmModelParams
    return ArmCom(ArmModelParams.from_airframe(airframe), arm.n)
