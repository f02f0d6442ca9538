"""Rotors and their motors (OS4 seed 003, eq. 4-10), as a body-frame wrench per physics substep.

Per rotor i with unit axis a_i, position r_i, spin s_i (+1: angular velocity along a_i), speed W_i:
    thrust        f_i   = b W_i^2 a_i                          (eq. 6, U1)
    lever torque  r_i x f_i                                    (eq. 4/6, U2 U3)
    drag torque  -s_i d W_i^2 a_i                              (eq. 4/6, U4)
    inertial     -s_i J_r dW_i/dt a_i                          (eq. 5, J_r W-dot reaction)
    gyroscopic   -omega x (s_i J_r W_i a_i)                    (eq. 5, J_r Omega terms)
Motor: a speed-controlled ESC, first-order lag dW/dt = (W_cmd - W)/tau (eq. 9 linearised, eq. 10)
with W_cmd = throttle * max_speed saturated to [min_speed, max_speed]; throttle 0 stops the motor.

The command is constant over a frame, so the lag is integrated exactly:
W(t_k) = W_cmd + (W_0 - W_cmd) e^(-t_k/tau). Forces use the substep's mean speed
W_mid = (W_k + W_k+1)/2 and the inertial torque its mean rate (W_k+1 - W_k)/dt. All
state-independent terms of a frame's substeps come out of one small matrix product; only the
gyroscopic cross product (needs omega) is left to the substep loop.
"""
from __future__ import annotations

import math

import numpy as np

from sitl.jsonlink import PWM_MAX_US, PWM_MIN_US

PWM_SPAN_US = PWM_MAX_US - PWM_MIN_US


def esc_speed_command(throttle: float, min_speed: float, max_speed: float) -> float:
    """Speed set-point of a speed-controlled ESC [rad/s]; throttle <= 0 means stopped."""
    if throttle <= 0.0:
        return 0.0
    return min(max_speed, max(min_speed, throttle * max_speed))


def advance_ratio(v_axial: float, speed_rad_s: float, radius_m: float) -> float:
    """J = V / (n D) with n = W / 2 pi [rev/s], D = 2 R; V <= 0 (no inflow) gives 0, a stopped
    rotor in inflow a large J (its coefficients are 0 there, and so is W^2)."""
    if v_axial <= 0.0:
        return 0.0
    return math.pi * v_axial / (max(speed_rad_s, 1e-6) * radius_m)


def advance_factor(k: tuple[float, float, float], j: float) -> float:
    """C(J) / C(0) = 1 + k1 J + k2 J^2 + k3 J^3, floored at 0 (sitl.components.rotors)."""
    f = 1.0 + j * (k[0] + j * (k[1] + j * k[2]))
    return f if f > 0.0 else 0.0


def fixed_effectiveness(rotors) -> np.ndarray:
    """6 x n: column i = b a_i ; b r_i x a_i - s_i d a_i (OS4 eq. 4/6, geometric form)."""
    cols = []
    for r in rotors:
        a = np.asarray(r.axis_frd, float)
        p = np.asarray(r.position_frd_m, float)
        b, d = r.model.thrust_coeff_b, r.model.drag_coeff_d
        cols.append(np.concatenate([b * a, b * np.cross(p, a) - r.spin * d * a]))
    return np.array(cols).T


class RotorSet:
    """Motor states W [rad/s] of a set of rotors of one rotor model and the wrench map of OS4
    eq. 4-6 (geometric form; the axes at zero hinge angles)."""

    def __init__(self, rotors):
        rotors = tuple(rotors)
        if len({r.model for r in rotors}) != 1:
            raise ValueError("a RotorSet holds rotors of one rotor model")
        rm = rotors[0].model
        self.n = len(rotors)
        self.channels = [r.channel for r in rotors]
        self.tau = rm.motor_time_constant_s
        self.min_speed, self.max_speed = rm.min_speed_rad_s, rm.max_speed_rad_s
        self.drag_coeff = rm.drag_coeff_d
        axes = np.array([r.axis_frd for r in rotors], float).reshape(-1, 3)
        spin = np.array([r.spin for r in rotors], float)
        jr = rm.rotor_inertia_kg_m2
        m = self.n
        # basis j of a frame (W0^2, W0 Wc, Wc^2, W0 - Wc, W0, Wc) of rotor i -> [F(3) T(3) H(3)]
        basis = np.zeros((6, m, 9))
        basis[0:3, :, :6] = fixed_effectiveness(rotors).T           # b a ; b r x a - s d a
        basis[3, :, 3:6] = -(spin * jr)[:, None] * axes             # -s J_r (dW/dt) a
        basis[4:6, :, 6:9] = (spin * jr)[:, None] * axes            # s J_r W a
        self._basis = basis.reshape(6 * m, 9)
        # advance ratio: thrust (and its lever) and drag torque scale apart, C_T(J) and C_Q(J)
        self.has_advance = rm.has_advance
        if self.has_advance:
            bt = basis.copy()
            bq = np.zeros((3, m, 9))
            drag = (spin * rm.drag_coeff_d)[:, None] * axes          # s d a
            bt[0:3, :, 3:6] += drag
            bq[:, :, 3:6] = -drag
            self._basis_t, self._basis_q = bt.reshape(6 * m, 9), bq.reshape(3 * m, 9)
        self.speed = [0.0] * m
        self._cache: dict[tuple[int, float], tuple[np.ndarray, float]] = {}
        self._lin_cache: dict[tuple[int, float], tuple[list, float]] = {}

    def reset(self, speeds=None) -> None:
        self.speed = [0.0] * self.n if speeds is None else [float(w) for w in speeds]

    def commands(self, pwm_us, off=None, instances=None) -> list[float]:
        """W_cmd per rotor from the PWM of its channel (missing channel = 0 us = stopped); a
        rotor whose 1-based airframe instance (`instances[k]`) is in `off` gets 0 (ESC cut)."""
        npwm, lo, hi = len(pwm_us), self.min_speed, self.max_speed
        w = []
        for c in self.channels:      # esc_speed_command(pwm_to_throttle(pwm)), inlined
            u = min(1.0, max(0.0, (pwm_us[c] - PWM_MIN_US) / PWM_SPAN_US)) if c < npwm else 0.0
            w.append(0.0 if u <= 0.0 else min(hi, max(lo, u * hi)))
        if off:
            inst = instances or range(1, self.n + 1)
            w = [0.0 if k in off else x for k, x in zip(inst, w)]
        return w

    def _coefficients(self, n: int, dt: float) -> tuple[np.ndarray, float]:
        """Per substep k: W_mid = a_k W0 + (1 - a_k) Wc and dW/dt = g_k (W0 - Wc), exactly."""
        key = (n, dt)
        if key not in self._cache:
            e = np.exp(-np.arange(n + 1) * dt / self.tau)
            a = 0.5 * (e[:-1] + e[1:])
            b = 1.0 - a
            g = (e[1:] - e[:-1]) / dt
            coef = np.stack([a * a, 2.0 * a * b, b * b, g, a, b], axis=1)   # (n, 6)
            self._cache[key] = (coef, float(e[-1]))
        return self._cache[key]

    def plan(self, w_cmd: list[float], n: int, dt: float) -> list[list[float]]:
        """Advance the motors over n substeps of dt; per substep [F_frd, T_frd, H_frd] (9 floats).

        F, T: thrust, lever, drag and inertial counter-torque at the substep's mean speed;
        H = sum s_i J_r W_i a_i, the rotors' angular momentum (gyroscopic term needs omega).
        W_mid^2 = a^2 W0^2 + 2ab W0 Wc + b^2 Wc^2: every term is coef[k, j] * basis j of rotor i.
        """
        coef, e_n = self._coefficients(n, dt)
        w0, wc = self.speed, w_cmd
        s = np.array([(x * x, x * y, y * y, x - y, x, y) for x, y in zip(w0, wc)]).T   # (6, m)
        self.speed = [y + (x - y) * e_n for x, y in zip(w0, wc)]
        return ((coef[:, :, None] * s).reshape(n, -1) @ self._basis).tolist()

    def plan_advance(self, w_cmd: list[float], n: int, dt: float, ft, fq) -> list[list[float]]:
        """`plan` with per-rotor thrust factors ft = C_T(J)/C_T(0) and torque factors fq (held
        over the frame)."""
        coef, e_n = self._coefficients(n, dt)
        w0, wc = self.speed, w_cmd
        s = np.array([(x * x, x * y, y * y, x - y, x, y) for x, y in zip(w0, wc)]).T   # (6, m)
        self.speed = [y + (x - y) * e_n for x, y in zip(w0, wc)]
        sq = s[0:3] * fq
        s[0:3] *= ft
        return ((coef[:, :, None] * s).reshape(n, -1) @ self._basis_t
                + (coef[:, 0:3, None] * sq).reshape(n, -1) @ self._basis_q).tolist()

    def speed_plan(self, w_cmd: list[float], n: int, dt: float) -> list[tuple[list, list]]:
        """Advance the motors over n substeps of dt like `plan`; per substep (W_mid, dW/dt), one
        float per rotor, for rotors whose axes move (tilt modules: the wrench needs the live
        axis, simbridge.actuators.tilt). Same exact lag: W_mid = Wc + a_k (W0 - Wc),
        dW/dt = g_k (W0 - Wc)."""
        key = (n, dt)
        lin = self._lin_cache.get(key)
        if lin is None:
            coef, e_n = self._coefficients(n, dt)
            lin = self._lin_cache[key] = ([(float(c[4]), float(c[3])) for c in coef], e_n)
        rows, e_n = lin
        dw = [x - y for x, y in zip(self.speed, w_cmd)]             # W0 - Wc
        out = [([y + a * z for y, z in zip(w_cmd, dw)], [g * z for z in dw]) for a, g in rows]
        self.speed = [y + z * e_n for y, z in zip(w_cmd, dw)]
        return out

    def shaft_power_w(self) -> float:
        """Aerodynamic shaft power sum d W^3 [W] (drag torque d W^2 times speed W)."""
        return self.drag_coeff * sum(w * w * w for w in self.speed)

    def speeds(self) -> list[float]:
        return list(self.speed)
