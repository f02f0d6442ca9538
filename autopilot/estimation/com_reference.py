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
model's (autopilot/control/hexarm/model.py), with the airframe's true arm parameters (the
controller's ARM_MASS_SCALE is a model error of the controller only).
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
    """Airframes with an arm: base estimate + encoders -> system CoM (eq. 5-8)."""
    name = "arm_com"

    def __init__(self, params, n_joints: int):
        from autopilot.control.hexarm.model import (com_offset_frd,
                                                    com_offset_jacobian_frd)
        self.params = params
        self.n = int(n_joints)
        self._pc = com_offset_frd
        self._jac = com_offset_jacobian_frd
        self.last_offset_frd = (0.0, 0.0, 0.0)

    def update(self, est: Estimate, frame: SensorFrame) -> Estimate:
        r, rd = frame.joint_angle_rad, frame.joint_rate_rad_s
        if len(r) != self.n or len(rd) != self.n:
            # no encoder reading (a third-party simulator without the key): joints at 0, at rest
            r, rd = (0.0,) * self.n, (0.0,) * self.n
        pc = self._pc(self.params, r).tolist()
        jac = self._jac(self.params, r).tolist()
        w = est.omega_frd_rad_s
        # body-axes CoM velocity relative to the base: omega x p_c + dp_c/dr rdot
        dx = w[1] * pc[2] - w[2] * pc[1]
        dy = w[2] * pc[0] - w[0] * pc[2]
        dz = w[0] * pc[1] - w[1] * pc[0]
        for i, row in enumerate(jac):
            s = sum(row[k] * rd[k] for k in range(self.n))
            if i == 0:
                dx += s
            elif i == 1:
                dy += s
            else:
                dz += s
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
        self.last_offset_frd = (pc[0], pc[1], pc[2])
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
