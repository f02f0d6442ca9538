"""`TiltrotorController` (controller "tiltrotor"): seed 002 §4.3's thrust-vector law for the
quad tilt-rotor, from (estimate, setpoint) to the body wrench the tilt-rotor allocation realises.

    a_d   = a_ff + K_p (p_r - p) + K_d (v_r - v) + K_i int(e_z + (K_d/K_p) e_vz)   (translation)
    F_req = m a_d - m g e_3                                            (seed eq. 1, NED)
    (R_d, s_0, T_c) = law.solve(F_req, v^a, yaw)                       (§4.3: pitch for lift,
                                                                        s_0 and T_c the force)
    tau   = J (-K_R e_R - K_w omega - K_R K_I int e_R) + omega x J omega - Gamma_0(R, v^a)

e_R = vee(R_d^T R - R^T R_d) / 2 (the geometric SO(3) error); Gamma_0 the model's static
aerodynamic moment at the current attitude (surfaces neutral), so the surfaces trim it. v^a is
the airspeed stage's (Estimate.airspeed: v - wind); without one, v. The wrench's force is
T_c (sin s_0, 0, -cos s_0) in body axes and `air_vel_frd_m_s` the R^T v^a the allocation
computes the surfaces' effectiveness at.

Setpoint kinds: POSITION (every position, velocity or take-off/landing mode) through the law;
ATTITUDE / ATTITUDE_ALT (sticks, as a multicopter) with the tilt at 0 and the thrust along the
body axis; IDLE nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from autopilot.control.tiltrotor.law import G, ThrustVectorLimits, air_path, smoothstep, solve
from autopilot.control.tiltrotor.model import AeroModel
from autopilot.types import (NO_ALLOCATION_STATUS, AllocatorStatus, Estimate, Setpoint,
                             SetpointKind, Wrench)
from sitl.geometry import quat_from_matrix, quat_to_matrix, rot_x, rot_y, rot_z, wrap_pi

ZERO3 = (0.0, 0.0, 0.0)
THRUST_MIN_FRAC = 0.05     # T_c floor in POSITION flight, of the weight (law.solve: the tilt's
                           # direction stays defined when the wing carries everything)


@dataclass(frozen=True)
class TiltrotorGains:
    pos_kp: float = 1.0
    pos_kd: float = 1.8
    alt_kp: float = 1.5
    alt_kd: float = 2.5
    alt_ki: float = 0.3
    acc_max: float = 3.0
    att_w: float = 6.0
    yaw_w: float = 3.0
    att_zeta: float = 0.8
    att_ki: float = 1.0
    limits: ThrustVectorLimits = ThrustVectorLimits()


def tiltrotor_config_from_params(p) -> TiltrotorGains:
    return TiltrotorGains(
        pos_kp=p["TR_POS_KP"], pos_kd=p["TR_POS_KD"], alt_kp=p["TR_ALT_KP"],
        alt_kd=p["TR_ALT_KD"], alt_ki=p["TR_ALT_KI"], acc_max=p["TR_ACC_MAX"],
        att_w=p["TR_ATT_W"], yaw_w=p["TR_YAW_W"], att_zeta=p["TR_ATT_ZETA"],
        att_ki=p["TR_ATT_KI"],
        limits=ThrustVectorLimits(
            v_min=p["AIRSPEED_MIN"], aoa_min=math.radians(p["TR_AOA_MIN"]),
            aoa_max=math.radians(p["TR_AOA_MAX"]),
            angle_max=math.radians(p["Q_ANGLE_MAX"] / 100.0), aero_ff=bool(p["TR_AERO_FF"])))


def _vee_err(R_d: np.ndarray, R: np.ndarray) -> np.ndarray:
    E = 0.5 * (R_d.T @ R - R.T @ R_d)
    return np.array([E[2, 1], E[0, 2], E[1, 0]])


class TiltrotorController:
    """Controller contract (`autopilot.control.base.Controller`) for the tilt-rotor.

    Telemetry per step: last_tilt_cmd_rad (s_0), last_thrust_n (T_c), last_attitude_target,
    last_aoa_target_rad, last_f0_frd (the compensated F_0), last_airspeed_m_s."""
    param_prefixes = ("TR_", "AIRSPEED_", "Q_ANGLE_MAX")
    accepts_full_attitude = False

    def __init__(self, airframe, config: TiltrotorGains):
        self.af = airframe
        self.cfg = config
        self.mass = airframe.mass_kg
        self.J = np.array(airframe.inertia_kg_m2, float)
        self.model = AeroModel(airframe)
        self.max_thrust = airframe.max_thrust_n()
        self.s0_max_rad = config.limits.tilt_max     # a mode may lower it (Q_TILT_MAX)
        self.reset()

    def configure(self, params) -> None:
        self.cfg = tiltrotor_config_from_params(params)

    def reset(self) -> None:
        self._last_t: float | None = None
        self._iz = 0.0
        self._iR = np.zeros(3)
        self._R_d = np.eye(3)
        self.last_thrust_n = 0.0
        self.last_attitude_target = (0.0, 0.0, 0.0)
        self.last_tilt_cmd_rad = 0.0
        self.last_aoa_target_rad = 0.0
        self.last_f0_frd = np.zeros(3)
        self.last_airspeed_m_s = 0.0

    def attitude_target_q(self):
        return quat_from_matrix(self._R_d)

    # ------------------------------------------------------------------ the step
    def update(self, est: Estimate, sp: Setpoint,
               alloc: AllocatorStatus = NO_ALLOCATION_STATUS) -> Wrench:
        t = est.time_s
        dt = 0.0 if self._last_t is None else min(0.05, max(0.0, t - self._last_t))
        self._last_t = t
        if sp.kind == SetpointKind.IDLE:
            self._iz = 0.0
            self._iR[:] = 0.0
            self.last_thrust_n = 0.0
            return Wrench(t, ZERO3, ZERO3)
        R = quat_to_matrix(est.q_ned_frd)
        v = np.asarray(est.vel_ned_m_s, float)
        a = est.airspeed
        if a is not None:
            v_air = v - np.asarray(a.wind_ned_m_s, float)
        else:
            v_air = v
        self.last_airspeed_m_s = float(np.linalg.norm(v_air))
        frozen = alloc.saturated
        if sp.kind == SetpointKind.POSITION:
            tv = self._position(est, sp, v, v_air, dt, frozen)
            R_d, force = tv.R_d, tv.force_frd
            self.last_tilt_cmd_rad = tv.tilt
            self.last_aoa_target_rad = tv.aoa_target
            self.last_f0_frd = tv.f0_frd
            self.last_thrust_n = tv.thrust
            att = (tv.roll, tv.pitch, tv.yaw)
        else:
            R_d, force, att = self._attitude_sticks(sp, R, v, dt, frozen)
            self.last_tilt_cmd_rad = 0.0
        self._R_d = R_d
        self.last_attitude_target = att
        torque = self._torque(R, R_d, np.asarray(est.omega_frd_rad_s, float), v_air, dt, frozen)
        vb = R.T @ v_air
        return Wrench(t, (float(force[0]), float(force[1]), float(force[2])),
                      (float(torque[0]), float(torque[1]), float(torque[2])),
                      air_vel_frd_m_s=(float(vb[0]), float(vb[1]), float(vb[2])))

    # ------------------------------------------------------------------ translation
    def _position(self, est, sp, v, v_air, dt, frozen):
        c = self.cfg
        p = np.asarray(est.pos_ned_m, float)
        pr = np.asarray(sp.pos_ned_m, float)
        vr = np.asarray(sp.vel_ned_m_s, float)
        acc = np.array(sp.accel_ned_m_s2, float)
        ev = vr - v
        if sp.use_position_xy:
            acc[:2] += c.pos_kp * (pr[:2] - p[:2]) + c.pos_kd * ev[:2]
        else:
            acc[:2] += c.pos_kd * ev[:2]
        ez = (pr[2] - p[2]) if sp.use_position_z else 0.0
        if not frozen:
            # the integral of the PD error over K_p (os4's form, autopilot/control/position.py):
            # the position error when holding, the velocity error's integral when only a climb
            # rate is asked (LAND on the ground: the demand winds down below the land
            # detector's 0.8 of the weight instead of staying at m (g - K_d v_z,ref))
            e_pd = ez + (c.alt_kd / max(c.alt_kp, 1e-6)) * ev[2]
            self._iz = min(3.0, max(-3.0, self._iz + c.alt_ki * e_pd * dt))
        acc[2] += c.alt_kp * ez + c.alt_kd * ev[2] + self._iz
        ah = math.hypot(acc[0], acc[1])
        if ah > c.acc_max:
            acc[:2] *= c.acc_max / ah
        acc[2] = min(0.5 * G, max(-0.5 * G, acc[2]))
        f_req = self.mass * (acc - G * np.array([0.0, 0.0, 1.0]))
        yaw = self._yaw_target(sp.yaw_rad, v_air)
        lim = replace(c.limits, tilt_max=self.s0_max_rad,
                      thrust_min=THRUST_MIN_FRAC * self.mass * G)
        return solve(self.model, f_req, v_air, yaw, lim)

    def _yaw_target(self, sp_yaw: float, v_air) -> float:
        """§4.3: the heading into the air-relative velocity (sideslip small) once the airspeed
        counts, the setpoint's below (ramp 0.3 -> 0.7 AIRSPEED_MIN)."""
        V, vh, _ = air_path(v_air)
        vmin = self.cfg.limits.v_min
        k = smoothstep((vh - 0.3 * vmin) / (0.4 * vmin))
        if k <= 0.0:
            return sp_yaw
        course = math.atan2(float(v_air[1]), float(v_air[0]))
        return wrap_pi(sp_yaw + k * wrap_pi(course - sp_yaw))

    def _attitude_sticks(self, sp, R, v, dt, frozen):
        """ATTITUDE / ATTITUDE_ALT: a multicopter with the rotors vertical (s_0 = 0)."""
        R_d = rot_z(sp.yaw_rad) @ rot_y(sp.pitch_rad) @ rot_x(sp.roll_rad)
        tilt = max(0.2, float(R[2, 2]))                  # cos of the tilt of the body z axis
        if sp.kind == SetpointKind.ATTITUDE:
            thrust = max(0.0, min(1.0, sp.thrust_norm)) * self.max_thrust
        else:
            az = self.cfg.alt_kd * (-sp.climb_rate_m_s - v[2])
            thrust = self.mass * (G - az) / tilt
        thrust = min(self.max_thrust, max(0.0, thrust))
        self.last_thrust_n = thrust
        return R_d, np.array([0.0, 0.0, -thrust]), (sp.roll_rad, sp.pitch_rad, sp.yaw_rad)

    # ------------------------------------------------------------------ rotation
    def _torque(self, R, R_d, w, v_air, dt, frozen):
        c = self.cfg
        wn = np.array([c.att_w, c.att_w, c.yaw_w])
        kR = wn * wn
        kw = 2.0 * c.att_zeta * wn
        eR = _vee_err(R_d, R)
        if not frozen and c.att_ki > 0.0:
            self._iR = np.clip(self._iR + eR * dt, -0.3, 0.3)
        J = self.J
        jw = J * w
        gyro = np.array((w[1] * jw[2] - w[2] * jw[1], w[2] * jw[0] - w[0] * jw[2],
                         w[0] * jw[1] - w[1] * jw[0]))           # omega x J omega
        tau = J * (-kR * eR - kw * w - kR * c.att_ki * self._iR) + gyro
        if c.limits.aero_ff:
            _, g0 = self.model.wrench(R.T @ v_air)
            tau = tau - g0
        return tau
