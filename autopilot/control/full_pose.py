"""Full-pose control of an omnidirectional vehicle (BioTetra, seed 000 Sec. IV): position and
attitude are tracked independently, and the output is the whole body wrench.

Position (eq. 26), world NED:
    y_p = p_d'' - Kd (p' - p_d') - Kp (p - p_d)      (+ optional integral, OMNI_POS_KI)
Attitude (eq. 27-28): the quaternion error and
    y_w = w_d' - K2 (w - w_d) - K1 d_eta
Wrench, from eq. (21)-(24) split at the body wrench (the allocation inverts A, see
autopilot/allocation/tilt_allocator.py):
    F_frd = R^T (m y_p - m g e3 - F0)    (eq. 12 in NED: m p'' = m g e3 + R F + F0, F0 body drag)
    tau   = J y_w + w x J w              (eq. 13, h of eq. 22)

Eq. (27) prints d_q = [a0 -eta_a^T; eta_a a0 I + eta_a^x] [b0; -eta_b], which is q (x) q_d^*: the
error rotation written in the world frame. The torque acts in the body frame, so we use the same
product in the other order, q_e = q_d^* (x) q (body-frame error; for small errors the two differ by
the rotation R, and at q = q_d both vanish). q_e and -q_e are the same rotation: the one with
q_e0 >= 0 (the shorter way round) is used, so a 360 deg target path is tracked without unwinding.

Modes without a full attitude target behave as a copter: ATTITUDE (STABILIZE) pushes along body
-z with the stick thrust; ATTITUDE_ALT (ALT_HOLD) does the same with the thrust of the height law;
POSITION kinds hold the attitude `q_ned_frd` if given, else level at yaw_rad.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.position import body_drag_ned
from autopilot.types import NO_ALLOCATION_STATUS, AllocatorStatus, Estimate, Setpoint, SetpointKind, Wrench
from sitl.airframe import Airframe
from sitl.geometry import (G, euler_to_quat, quat_conj, quat_mul, quat_to_euler, rotate_frd_to_ned,
                           rotate_ned_to_frd)

I_BAND_M = 1.0     # the position integrator runs only within this error of the target


@dataclass(frozen=True, slots=True)
class FullPoseGains:
    kp: float            # eq. 26 Kp [1/s^2]
    kd: float            # eq. 26 Kd [1/s]
    ki: float            # integral [1/s^3] (0: eq. 26 exactly)
    i_max: float         # [m/s^2]
    acc_max: float       # |y_p - p_d''| limit [m/s^2]
    k1: float            # eq. 28 K1 [1/s^2 per unit d_eta]
    k2: float            # eq. 28 K2 [1/s]


def full_pose_config_from_params(p) -> FullPoseGains:
    return FullPoseGains(kp=p["OMNI_POS_KP"], kd=p["OMNI_POS_KD"], ki=p["OMNI_POS_KI"],
                         i_max=p["OMNI_POS_IMAX"], acc_max=p["OMNI_ACC_MAX"],
                         k1=p["OMNI_ATT_K1"], k2=p["OMNI_ATT_K2"])


def error_quat(q, q_d):
    """Body-frame error q_e = q_d^* (x) q, the short way round (q_e0 >= 0) (eq. 27)."""
    e = quat_mul(quat_conj(q_d), q)
    return e if e[0] >= 0.0 else (-e[0], -e[1], -e[2], -e[3])


def error_angle(e) -> float:
    """Rotation angle [rad] of an error quaternion from `error_quat`."""
    return 2.0 * math.atan2(math.sqrt(e[1] ** 2 + e[2] ** 2 + e[3] ** 2), e[0])


def attitude_error(q, q_d) -> tuple[tuple[float, float, float], float]:
    """(d_eta, angle [rad]) of the body-frame error (eq. 27)."""
    e = error_quat(q, q_d)
    return (e[1], e[2], e[3]), error_angle(e)


def attitude_accel(e, omega, omega_d, omega_dot_d, k1: float, k2: float):
    """Eq. (28): y_w = w_d' - K2 (w - w_d) - K1 d_eta with d_eta the vector part of the error
    quaternion e (`error_quat`), all in the current body frame (w_d given in the desired body
    frame is rotated into the current one by R(q_e)^T)."""
    wd = rotate_ned_to_frd(e, omega_d)
    return tuple(omega_dot_d[i] - k2 * (omega[i] - wd[i]) - k1 * e[i + 1] for i in range(3))


def position_accel(pos, vel, p_d, v_d, a_d, g: FullPoseGains, integ, use_pos_xy: bool,
                   use_pos_z: bool):
    """Eq. (26) per NED axis, y_p = a_d - Kd (v - v_d) - Kp (p - p_d) + integral, the feedback
    part limited to acc_max. A free position axis (velocity command) drops its Kp term."""
    fb = []
    for i in range(3):
        use_p = use_pos_xy if i < 2 else use_pos_z
        e_p = (pos[i] - p_d[i]) if use_p else 0.0
        fb.append(-g.kd * (vel[i] - v_d[i]) - g.kp * e_p + integ[i])
    n = math.sqrt(fb[0] ** 2 + fb[1] ** 2 + fb[2] ** 2)
    if n > g.acc_max:
        fb = [v * g.acc_max / n for v in fb]
    return tuple(a_d[i] + fb[i] for i in range(3))


class FullPoseController:
    """(estimate, setpoint) -> body wrench, with explicit integrator state (Controller contract,
    `autopilot.control.base`)."""
    param_prefixes = ("OMNI_",)
    accepts_full_attitude = True

    def __init__(self, airframe: Airframe, gains: FullPoseGains):
        self.af = airframe
        self.g = gains
        self.mass = airframe.mass_kg
        self.inertia = airframe.inertia_kg_m2
        self.drag = airframe.body.drag_coeff_n_s2_m2
        self.max_thrust = airframe.max_thrust_n()
        self.integ = [0.0, 0.0, 0.0]
        self._saturated = False
        self._last_t: float | None = None
        self.last_thrust_n = 0.0
        self.last_attitude_target = (0.0, 0.0, 0.0)
        self.last_q_target = (1.0, 0.0, 0.0, 0.0)
        self.last_att_error_rad = 0.0

    def configure(self, params) -> None:
        self.g = full_pose_config_from_params(params)

    def reset(self) -> None:
        self.integ = [0.0, 0.0, 0.0]
        self._last_t = None

    def attitude_target_q(self):
        return self.last_q_target

    def _attitude_target(self, sp: Setpoint):
        if sp.kind in (SetpointKind.ATTITUDE, SetpointKind.ATTITUDE_ALT):
            return euler_to_quat(sp.roll_rad, sp.pitch_rad, sp.yaw_rad)
        if sp.q_ned_frd is not None:
            return sp.q_ned_frd
        return euler_to_quat(0.0, 0.0, sp.yaw_rad)

    def update(self, est: Estimate, sp: Setpoint,
               alloc: AllocatorStatus = NO_ALLOCATION_STATUS) -> Wrench:
        self._saturated = alloc.saturated      # anti-windup: no integration meanwhile
        t = est.time_s
        dt = 0.0 if self._last_t is None else max(0.0, min(0.1, t - self._last_t))
        self._last_t = t
        if sp.kind == SetpointKind.IDLE:
            self.reset()
            self.last_thrust_n = 0.0
            return Wrench(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        q, w = est.q_ned_frd, est.omega_frd_rad_s
        m, gz = self.mass, G
        # ---- attitude (eq. 27-28)
        q_d = self._attitude_target(sp)
        if sp.omega_ff_frd_rad_s is not None:
            w_d = sp.omega_ff_frd_rad_s
        else:
            w_d = rotate_ned_to_frd(q_d, (0.0, 0.0, sp.yaw_rate_rad_s))
        e = error_quat(q, q_d)
        y_w = attitude_accel(e, w, w_d, (0.0, 0.0, 0.0), self.g.k1, self.g.k2)
        jx, jy, jz = self.inertia
        hx, hy, hz = jx * w[0], jy * w[1], jz * w[2]
        tau = (jx * y_w[0] + (w[1] * hz - w[2] * hy), jy * y_w[1] + (w[2] * hx - w[0] * hz),
               jz * y_w[2] + (w[0] * hy - w[1] * hx))
        self.last_q_target = q_d
        self.last_attitude_target = quat_to_euler(q_d)
        self.last_att_error_rad = error_angle(e)
        # ---- force
        f0 = body_drag_ned(q, est.vel_ned_m_s, self.drag)
        if sp.force_frd_n is not None:
            force = tuple(sp.force_frd_n)
        elif sp.kind == SetpointKind.ATTITUDE:
            force = (0.0, 0.0, -sp.thrust_norm * self.max_thrust)
        elif sp.kind == SetpointKind.ATTITUDE_ALT:
            az = sp.accel_ned_m_s2[2] - self.g.kd * (est.vel_ned_m_s[2] - sp.vel_ned_m_s[2]) \
                - (self.g.kp * (est.pos_ned_m[2] - sp.pos_ned_m[2]) if sp.use_position_z else 0.0)
            bz = rotate_frd_to_ned(q, (0.0, 0.0, 1.0))[2]   # body z's down component (cos tilt)
            thrust = m * (gz - az) / max(0.3, bz)
            force = (0.0, 0.0, -max(0.0, min(self.max_thrust, thrust)))
        else:
            if not self._saturated and dt > 0.0 and self.g.ki > 0.0:
                for i in range(3):
                    if sp.use_position_xy if i < 2 else sp.use_position_z:
                        e = est.pos_ned_m[i] - sp.pos_ned_m[i]
                        if abs(e) < I_BAND_M:         # conditional integration (anti-windup)
                            self.integ[i] = max(-self.g.i_max,
                                                min(self.g.i_max, self.integ[i] - self.g.ki * e * dt))
            y_p = position_accel(est.pos_ned_m, est.vel_ned_m_s, sp.pos_ned_m, sp.vel_ned_m_s,
                                 sp.accel_ned_m_s2, self.g, self.integ, sp.use_position_xy,
                                 sp.use_position_z)
            f_ned = (m * y_p[0] - f0[0], m * y_p[1] - f0[1], m * (y_p[2] - gz) - f0[2])
            force = rotate_ned_to_frd(q, f_ned)
        self.last_thrust_n = math.sqrt(force[0] ** 2 + force[1] ** 2 + force[2] ** 2)
        return Wrench(t, force, tau)

    def hover_thrust_fraction(self) -> float:
        return self.mass * G / self.max_thrust
