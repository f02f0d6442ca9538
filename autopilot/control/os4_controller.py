"""The OS4 flight controller: position loop (seed 002 eq. 6-8), height law (seed 003 eq. 17-18)
and Lyapunov attitude law (seed 003 eq. 13-16), from (estimate, setpoint) to a body wrench.

`seed_mode` reproduces the seed's Simulink set-up (Sec. VI): the controller runs at 30 Hz, with a
one-sample delay in the feedback path and another on the actuators.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.control.os4_attitude import Os4AttitudeGains, os4_attitude_torque
from autopilot.control.position import (PositionGains, PositionState, body_drag_ned,
                                        commanded_accel, thrust_vector)
from autopilot.types import NO_ALLOCATION_STATUS, AllocatorStatus, Estimate, Setpoint, SetpointKind, Wrench
from sitl.airframe import Airframe
from sitl.geometry import G, euler_to_quat


@dataclass(frozen=True, slots=True)
class Os4Config:
    att: Os4AttitudeGains
    pos: PositionGains
    seed_mode: bool = False
    seed_hz: float = 30.0


def os4_config_from_params(p) -> Os4Config:
    """Read the gains from a parameter store (ArduPilot units converted to SI here)."""
    return Os4Config(
        att=Os4AttitudeGains(kp_rp=p["OS4_ATT_KP_RP"], kp_y=p["OS4_ATT_KP_Y"], k1=p["OS4_ATT_K1"],
                             k2=p["OS4_ATT_K2"], k3=p["OS4_ATT_K3"]),
        pos=PositionGains(
            pos_xy_p=p["PSC_POSXY_P"], vel_xy_p=p["PSC_VELXY_P"], vel_xy_i=p["PSC_VELXY_I"],
            vel_xy_imax=p["PSC_VELXY_IMAX"] / 100.0, k4=p["OS4_ALT_K4"], k5=p["OS4_ALT_K5"],
            vel_z_i=p["PSC_VELZ_I"], acc_z_imax=p["PSC_ACCZ_IMAX"] / 100.0,
            speed_xy_max=max(p["WPNAV_SPEED"], p["LOIT_SPEED"]) / 100.0,
            accel_xy_max=max(p["WPNAV_ACCEL"] / 100.0 * 2.0, 2.0),
            angle_max=math.radians(p["ANGLE_MAX"] / 100.0)),
        seed_mode=bool(p["OS4_SEED_MODE"]), seed_hz=p["OS4_SEED_HZ"])


class Os4Controller:
    """Controller contract (`autopilot.control.base.Controller`) for the OS4 laws."""
    param_prefixes = ("OS4_", "PSC_", "ANGLE_MAX", "WPNAV_", "LOIT_")
    accepts_full_attitude = False

    def __init__(self, airframe: Airframe, config: Os4Config):
        self.af = airframe
        self.cfg = config
        self.state = PositionState()
        self.mass = airframe.mass_kg
        self.inertia = airframe.inertia_kg_m2
        self.arm = airframe.arm_length_m
        self.max_thrust = airframe.max_thrust_n()
        self.drag = airframe.body.drag_coeff_n_s2_m2     # the controller's model of F0
        self._saturated = False
        self._last_t: float | None = None
        # seed mode: sample-and-hold at seed_hz with one-sample delays
        self._next_tick = 0.0
        self._held = Wrench(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        self._pending = self._held
        self._delayed_est: Estimate | None = None
        self.last_thrust_n = 0.0
        self.last_attitude_target = (0.0, 0.0, 0.0)

    def configure(self, params) -> None:
        self.cfg = os4_config_from_params(params)

    def reset(self) -> None:
        self.state.reset()
        self._last_t = None
        self._delayed_est = None

    def attitude_target_q(self):
        return euler_to_quat(*self.last_attitude_target)

    def update(self, est: Estimate, sp: Setpoint,
               alloc: AllocatorStatus = NO_ALLOCATION_STATUS) -> Wrench:
        self._saturated = alloc.saturated      # anti-windup: freeze integrators meanwhile
        if not self.cfg.seed_mode:
            return self._compute(est, sp)
        # seed Sec. VI: discrete controller at 30 Hz, delay on feedback and on actuators
        if est.time_s + 1e-9 >= self._next_tick:
            self._next_tick = est.time_s + 1.0 / self.cfg.seed_hz
            fb = self._delayed_est or est
            self._delayed_est = est
            self._held = self._pending
            w = self._compute(fb, sp)
            self._pending = Wrench(est.time_s, w.force_frd_n, w.torque_frd_nm)
        return Wrench(est.time_s, self._held.force_frd_n, self._held.torque_frd_nm)

    def _compute(self, est: Estimate, sp: Setpoint) -> Wrench:
        t = est.time_s
        dt = 0.0 if self._last_t is None else max(0.0, min(0.1, t - self._last_t))
        self._last_t = t
        pg = self.cfg.pos
        if sp.kind == SetpointKind.IDLE:
            self.state.reset()
            self.last_thrust_n = 0.0
            return Wrench(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        if sp.kind == SetpointKind.ATTITUDE:
            roll_d, pitch_d = sp.roll_rad, sp.pitch_rad
            thrust = sp.thrust_norm * self.max_thrust
        else:
            if sp.kind == SetpointKind.ATTITUDE_ALT:
                acc = commanded_accel(est.pos_ned_m, est.vel_ned_m_s, sp.pos_ned_m, sp.vel_ned_m_s,
                                      sp.accel_ned_m_s2, False, sp.use_position_z, pg, self.state,
                                      dt, self._saturated)
                acc = (0.0, 0.0, acc[2])
                self.state.i_x = self.state.i_y = 0.0
            else:
                acc = commanded_accel(est.pos_ned_m, est.vel_ned_m_s, sp.pos_ned_m, sp.vel_ned_m_s,
                                      sp.accel_ned_m_s2, sp.use_position_xy, sp.use_position_z,
                                      pg, self.state, dt, self._saturated)
            f0 = body_drag_ned(est.q_ned_frd, est.vel_ned_m_s, self.drag)
            roll_d, pitch_d, thrust, _ = thrust_vector(acc, sp.yaw_rad, est.q_ned_frd, self.mass,
                                                       pg.angle_max, self.max_thrust, f0)
            if sp.kind == SetpointKind.ATTITUDE_ALT:
                roll_d, pitch_d = sp.roll_rad, sp.pitch_rad
        lim = pg.angle_max
        roll_d = max(-lim, min(lim, roll_d))
        pitch_d = max(-lim, min(lim, pitch_d))
        tau = os4_attitude_torque(est.q_ned_frd, est.omega_frd_rad_s, roll_d, pitch_d, sp.yaw_rad,
                                  sp.yaw_rate_rad_s, self.inertia, self.arm, self.cfg.att)
        self.last_thrust_n = thrust
        self.last_attitude_target = (roll_d, pitch_d, sp.yaw_rad)
        return Wrench(t, (0.0, 0.0, -thrust), tau)

    def hover_thrust_fraction(self) -> float:
        return self.mass * G / self.max_thrust
