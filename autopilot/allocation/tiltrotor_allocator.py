"""Allocation of the tilt-rotor (allocator "tiltrotor"): the controller's body wrench to one
common tilt s_0 (seed 002 §3's Q(s_0), all hinges the same), four rotor thrusts and the control
surfaces.

Per frame, with s the measured tilt (servo feedback; the command without it):
  1. s_0 target = atan2(F_x, -F_z) in [0, the hinges' range], slewed at Q_TILT_RATE_DN toward
     forward flight and Q_TILT_RATE_UP toward hover (ArduPlane's tilt slew,
     Tiltrotor::slew / tilt_max_change) -> the servo command of every tilt hinge.
  2. collective T_c along the actual axis d(s) = (sin s, 0, -cos s): the least-squares fit of the
     demanded (F_x, -F_z) weighting the vertical part 4:1 (a lagging tilt costs speed, not
     height).
  3. torque: B_r(s) df + B_s(q) u = tau - B_r(s) (T_c/n) 1 with sum(df) = 0 (the collective
     stays T_c; its equal shares make a torque of their own once tilted), df the rotor thrust
     offsets [N] and u the surface channels [rad], the minimum-norm solution (the
     pseudo-inverse by SVD, singular values below RCOND of the largest dropped: in hover the
     yaw row, drag torque only, is 50 times weaker than roll and must not be damped away).
     B_r's column i is p_i x d(s) - spin_i (k_d/k_b) d(s) (rotor i's moment per
     newton of thrust, tilted), B_s the surfaces' torque per radian at the controller's dynamic
     air velocity (Wrench.air_vel_frd_m_s; autopilot/control/tiltrotor/model.py: propto q): at hover the rotors do
     everything, in cruise (d = +x: rotors give yaw and little roll, no pitch) the surfaces take
     roll and pitch over, in between both share by their effectiveness.
  4. limits: rotor thrusts within what MOT_SPIN_MIN..MAX give at this frame's inflow (the
     collective shifts first, then the torque offsets scale), surfaces in their range; any cut
     is reported as saturation.
  5. rotor speeds: each thrust f_i inverted through the airframe's propeller model, static
     b W^2 or, for rotor models with an advance-ratio fit (sitl/components/rotors.py), the
     W solving b W^2 C_T(J)/C_T(0) = f_i with J = V_ax / (n D) = pi V_ax / (W R) and V_ax the
     axial air speed into the discs, max(0, v^a . d(s)) from Wrench.air_vel_frd_m_s (the
     rotation's omega x p left out). In cruise the 10 x 5 in propellers run near J 0.6, where
     the static b W^2 would over-predict the thrust fourfold.
Rotor failures are not re-allocated here (the failure set passes through to the status).
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.allocation.blocks import layout_of
from autopilot.control.tiltrotor.model import AeroModel
from autopilot.types import ActuatorCommand, ActuatorFeedback, AllocatorStatus, FlightPhase, \
    MotorState, Wrench
from sitl.jsonlink import throttle_to_pwm

VERTICAL_WEIGHT = 4.0
RCOND = 1e-9


class TiltrotorAllocator:
    param_prefixes = ("MOT_SPIN", "Q_TILT_RATE")

    def __init__(self, airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10):
        lay = layout_of(airframe)
        self.layout = lay
        self.n = len(lay.rotors)
        if len(lay.hinges) != self.n or any(h.dof != 1 for h in lay.hinges):
            raise ValueError("the tiltrotor allocator needs every rotor on a 1-DOF tilt hinge")
        self.rotor_max_speed = tuple(r.max_speed_rad_s for r in lay.rotors)
        self.b = np.array([r.thrust_coeff_b for r in lay.rotors])
        self.pos = np.array([r.position_frd_m for r in lay.rotors], float)
        self.kdrag = np.array([r.spin * r.drag_coeff_d / r.thrust_coeff_b for r in lay.rotors])
        self.rotor_channels = tuple(r.channel for r in lay.rotors)
        self.servo_channels = tuple(lay.servo_channels)
        self.servo_pwm = tuple(lay.servo_pwm)
        self.n_servos = len(self.servo_channels)
        self.s0_servos = tuple(h.servos[0] for h in lay.hinges)
        rng = [h.specs[0].range_rad for h in lay.hinges]
        self.s0_range = (max(r[0] if r else 0.0 for r in rng),
                           min(r[1] if r else math.pi / 2 for r in rng))
        self.s0_range = (max(0.0, self.s0_range[0]), self.s0_range[1])
        self.radius = np.array([r.model.radius_m for r in airframe.rotors])
        self.k_thrust = tuple(tuple(r.model.thrust_advance) if any(r.model.thrust_advance)
                              else None for r in airframe.rotors)
        self.k_torque = tuple(tuple(r.model.torque_advance) if any(r.model.torque_advance)
                              else None for r in airframe.rotors)
        self.model = AeroModel(airframe)
        ex, ez = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
        self._px = np.cross(self.pos, ex).T          # the arm's moment per sin(s)
        self._pz = np.cross(self.pos, ez).T          # per -cos(s)
        self.surf_channels = self.model.channels
        self.surf_pwm = self.model.channel_pwm
        self.surf_range = self.model.channel_range
        used = self.rotor_channels + self.servo_channels + self.surf_channels
        self.n_channels = max(used) + 1
        self.rate_up = math.radians(40.0)
        self.rate_dn = self.rate_up
        self.set_limits(spin_min, spin_max, spin_arm)
        self.reset()

    def configure(self, params) -> None:
        self.set_limits(params["MOT_SPIN_MIN"], params["MOT_SPIN_MAX"], params["MOT_SPIN_ARM"])
        self.rate_up = math.radians(params["Q_TILT_RATE_UP"])
        dn = params["Q_TILT_RATE_DN"]
        self.rate_dn = math.radians(dn) if dn > 0 else self.rate_up

    def set_limits(self, spin_min, spin_max, spin_arm) -> None:
        wm = np.array(self.rotor_max_speed)
        self.w_min = spin_min * wm
        self.w_max = spin_max * wm
        self.w_arm = spin_arm * wm
        self.f_lo = self.b * self.w_min ** 2      # static (no inflow); allocate() uses its frame's
        self.f_hi = self.b * self.w_max ** 2

    # ---------------------------------------------------------------- propeller model
    def thrust_at(self, w, v_axial: float) -> np.ndarray:
        """Rotor thrusts [N] at speeds w [rad/s] with axial inflow v_axial [m/s]: b W^2 times
        C_T(J)/C_T(0) = 1 + k1 J + k2 J^2 + k3 J^3 floored at 0 (simbridge's model)."""
        w = np.asarray(w, float)
        out = self.b * w * w
        if v_axial <= 0.0:
            return out
        for i, k in enumerate(self.k_thrust):
            if k is not None:
                j = math.pi * v_axial / (max(float(w[i]), 1e-6) * self.radius[i])
                out[i] *= max(0.0, 1.0 + j * (k[0] + j * (k[1] + j * k[2])))
        return out

    def speeds_for(self, f, v_axial: float, guess=None) -> np.ndarray:
        """Rotor speeds [rad/s] giving thrusts f [N] at axial inflow v_axial (step 5), within
        [w_min, w_max]: b W^2 r(pi V / (W R)) = f, solved per rotor by Newton's method kept
        inside a bracket (the thrust rises with W at fixed V wherever it is positive), from
        `guess` (the last frame's speeds: two or three steps) or the top speed."""
        f = np.maximum(np.asarray(f, float), 0.0)
        w = np.sqrt(f / self.b)
        if v_axial <= 0.0:
            return np.clip(w, self.w_min, self.w_max)
        for i, k in enumerate(self.k_thrust):
            if k is None:
                continue
            b, c = float(self.b[i]), math.pi * v_axial / float(self.radius[i])
            lo, hi = float(self.w_min[i]), float(self.w_max[i])

            def g(x):        # thrust(x) - f and its slope, J = c / x
                j = c / x
                r = 1.0 + j * (k[0] + j * (k[1] + j * k[2]))
                if r <= 0.0:
                    return -f[i], 0.0
                dr = -(k[0] + j * (2.0 * k[1] + 3.0 * j * k[2])) * j / x
                return b * x * x * r - f[i], b * (2.0 * x * r + x * x * dr)
            if g(hi)[0] <= 0.0:
                w[i] = hi
                continue
            if g(lo)[0] >= 0.0:
                w[i] = lo
                continue
            x = float(guess[i]) if guess is not None and lo < guess[i] < hi else hi
            for _ in range(40):
                gx, dg = g(x)
                if gx > 0.0:
                    hi = x
                else:
                    lo = x
                if abs(gx) < 1e-9 * max(1.0, f[i]):
                    break
                xn = x - gx / dg if dg > 0.0 else lo - 1.0
                x = xn if lo < xn < hi else 0.5 * (lo + hi)
            w[i] = x
        return w

    def reset(self) -> None:
        self.s0_cmd = 0.0
        self.s0_meas: float | None = None
        self._last_t: float | None = None
        self.last_surface_rad = np.zeros(len(self.surf_channels))
        self.last_thrust_n = np.zeros(self.n)
        self._w_prev: np.ndarray | None = None

    # ---------------------------------------------------------------- pieces (testable)
    def rotor_columns(self, s: float, drag_ratio=None) -> np.ndarray:
        """3 x n: torque per newton of each rotor's thrust at tilt s, p_i x d(s) - spin_i
        (k_d/k_b) d(s), the drag part times drag_ratio_i (C_Q/C_T's fall with J, 1 static)."""
        d = np.array([math.sin(s), 0.0, -math.cos(s)])
        k = self.kdrag if drag_ratio is None else self.kdrag * np.asarray(drag_ratio, float)
        return math.sin(s) * self._px - math.cos(s) * self._pz - np.outer(d, k)

    def drag_ratio(self, w, v_axial: float) -> np.ndarray:
        """(C_Q(J)/C_Q(0)) / (C_T(J)/C_T(0)) per rotor at speeds w: the drag torque per newton
        of thrust relative to the static d/b (capped at 4: near zero thrust the ratio is
        unbounded and a linear share of it meaningless)."""
        out = np.ones(self.n)
        if v_axial <= 0.0:
            return out
        for i in range(self.n):
            kt, kq = self.k_thrust[i], self.k_torque[i]
            if kt is None and kq is None:
                continue
            j = math.pi * v_axial / (max(float(w[i]), 1e-6) * self.radius[i])
            ft = 1.0 if kt is None else max(0.0, 1.0 + j * (kt[0] + j * (kt[1] + j * kt[2])))
            fq = 1.0 if kq is None else max(0.0, 1.0 + j * (kq[0] + j * (kq[1] + j * kq[2])))
            out[i] = min(4.0, fq / ft) if ft > 0.25 else min(4.0, fq / 0.25)
        return out

    def collective(self, force_frd, s: float) -> float:
        fx, fu = float(force_frd[0]), -float(force_frd[2])
        sn, cs = math.sin(s), math.cos(s)
        den = VERTICAL_WEIGHT * cs * cs + sn * sn
        return max(0.0, (VERTICAL_WEIGHT * cs * fu + sn * fx) / den)

    def torque_matrix(self, s: float, v_frd, drag_ratio=None, bs=None) -> np.ndarray:
        """4 x (n + m) of step 3: rows the body torque (3) and the sum of the rotor offsets,
        columns the rotor thrusts [N] then the surface channels [rad] (bs: the surfaces'
        columns at v_frd if already computed)."""
        br = self.rotor_columns(s, drag_ratio)
        if bs is None:
            bs = self.model.surface_columns(v_frd)
        A = np.zeros((4, self.n + bs.shape[1]))
        A[:3, :self.n] = br
        A[:3, self.n:] = bs
        A[3, :self.n] = 1.0
        return A

    def split_torque(self, tau, s: float, v_frd, collective: float = 0.0, drag_ratio=None,
                     bs=None) -> tuple[np.ndarray, np.ndarray]:
        """(df [N], u [rad]) of step 3. The equal shares T_c/n of the collective make a torque
        of their own once tilted (sum_i p_i x d(s): the rotors sit 3 cm above the CoM, so
        -0.03 T_c sin(s) in pitch); the offsets and surfaces supply tau minus that."""
        A = self.torque_matrix(s, v_frd, drag_ratio, bs)
        t0 = A[:3, :self.n] @ np.full(self.n, collective / self.n)
        rhs = np.array([tau[0] - t0[0], tau[1] - t0[1], tau[2] - t0[2], 0.0])
        x = np.linalg.lstsq(A, rhs, rcond=RCOND)[0]
        return x[:self.n], x[self.n:]

    def slew(self, target: float, dt: float) -> float:
        lo, hi = self.s0_range
        target = min(hi, max(lo, target))
        cur = self.s0_cmd
        rate = self.rate_up if target < cur else self.rate_dn
        step = rate * dt
        self.s0_cmd = cur + max(-step, min(step, target - cur))
        return self.s0_cmd

    # ---------------------------------------------------------------- the stage
    def allocate(self, wrench: Wrench, phase: FlightPhase, fb: ActuatorFeedback,
                 motors: MotorState) -> tuple[ActuatorCommand, AllocatorStatus]:
        if fb.servo_angle_rad and len(fb.servo_angle_rad) >= self.n_servos:
            self.s0_meas = sum(fb.servo_angle_rad[j] for j in self.s0_servos) / self.n
        if motors is not MotorState.RUN:
            return self.idle(wrench.time_s, motors is MotorState.SPIN_ARM, fb)
        t = wrench.time_s
        dt = 0.0 if self._last_t is None else min(0.1, max(0.0, t - self._last_t))
        self._last_t = t
        F = wrench.force_frd_n
        target = math.atan2(F[0], -F[2]) if (F[0] * F[0] + F[2] * F[2]) > 1e-9 else self.s0_cmd
        s_cmd = self.slew(target, dt)
        s = self.s0_meas if self.s0_meas is not None else s_cmd
        T = self.collective(F, s)
        va = wrench.air_vel_frd_m_s
        v_ax = max(0.0, va[0] * math.sin(s) - va[2] * math.cos(s))      # v^a . d(s)
        f_lo, f_hi = (self.thrust_at(self.w_min, v_ax), self.thrust_at(self.w_max, v_ax)) \
            if v_ax > 0.0 else (self.f_lo, self.f_hi)
        # with inflow the drag torque per newton depends on J, i.e. on the speeds the split
        # gives: a fixed point, started from the last frame's speeds (two passes a frame)
        bs = self.model.surface_columns(va)
        adv = v_ax > 0.0 and any(k is not None for k in self.k_torque)
        prev = self._w_prev
        ratio = self.drag_ratio(prev, v_ax) if adv and prev is not None else None
        for k in range(2 if adv else 1):
            df, u = self.split_torque(wrench.torque_frd_nm, s, va, T, ratio, bs)
            f, k_t, k_f, cut = self._limit(T, df, f_lo, f_hi)
            w = self.speeds_for(f, v_ax, prev)
            if adv and k == 0:
                ratio, prev = self.drag_ratio(w, v_ax), w
        self._w_prev = w
        lo = np.array([r[0] for r in self.surf_range])
        hi = np.array([r[1] for r in self.surf_range])
        u_c = np.clip(u, lo, hi)
        sat = cut or k_t < 0.999 or bool(np.any(np.abs(u_c - u) > 1e-9))
        self.last_surface_rad = u_c
        self.last_thrust_n = f
        speeds = tuple(float(x) for x in w)
        servos = tuple(s_cmd for _ in range(self.n_servos))
        out = ActuatorCommand(t, speeds, self._pwm(speeds, servos, u_c), servos, ())
        wmax = self.rotor_max_speed
        pct = int(100 * max(speeds[i] / wmax[i] for i in range(self.n)))
        status = AllocatorStatus(t, sat, (k_f, 1.0, k_f, k_t, k_t, k_t), float(np.sum(f)), pct,
                                 fb.failed, fb.detected, fb.suspected)
        return out, status

    def _limit(self, T: float, df: np.ndarray, lo: np.ndarray, hi: np.ndarray
               ) -> tuple[np.ndarray, float, float, bool]:
        """Rotor thrusts T/n + k df within [lo, hi]: the collective shifts first (attitude
        before thrust, as ArduCopter), then the offsets scale; (f, k_torque, k_force, cut)."""
        base = T / self.n
        span = float(np.max(df) - np.min(df))
        room = float(np.min(hi - lo))
        k = 1.0 if span <= room else room / span
        d = k * df
        c_lo = float(np.max(lo - d))
        c_hi = float(np.min(hi - d))
        c = min(c_hi, max(c_lo, base))
        f = np.clip(c + d, lo, hi)
        k_f = min(1.0, c / base) if base > 1e-9 else 1.0
        return f, k, k_f, abs(c - base) > 1e-6 * max(1.0, base) or k < 1.0

    def _pwm(self, speeds, servos, surf) -> tuple[float, ...]:
        out = [0.0] * self.n_channels
        for i, ch in enumerate(self.rotor_channels):
            wv = speeds[i]
            out[ch] = throttle_to_pwm(wv / self.rotor_max_speed[i]) if wv > 0 else 1000.0
        for j, ch in enumerate(self.servo_channels):
            out[ch] = self.servo_pwm[j].angle_to_pwm(servos[j])
        for k, ch in enumerate(self.surf_channels):
            out[ch] = self.surf_pwm[k].angle_to_pwm(float(surf[k]))
        return tuple(out)

    def idle(self, time_s: float, armed: bool, fb: ActuatorFeedback | None = None
             ) -> tuple[ActuatorCommand, AllocatorStatus]:
        """Disarmed: motors off; armed on the ground: spin-arm speed. Tilt vertical, surfaces
        centred."""
        self._last_t = None
        self._w_prev = None
        self.s0_cmd = 0.0
        w = tuple(float(x) for x in self.w_arm) if armed else (0.0,) * self.n
        servos = (0.0,) * self.n_servos
        surf = np.zeros(len(self.surf_channels))
        out = ActuatorCommand(time_s, w, self._pwm(w, servos, surf), servos, ())
        wmax = self.rotor_max_speed
        pct = int(100 * max(w[i] / wmax[i] for i in range(self.n)))
        failed = fb.failed if fb is not None else frozenset()
        det = fb.detected if fb is not None else frozenset()
        return out, AllocatorStatus(time_s, False, (1.0,) * 6, 0.0, pct, failed, det,
                                    frozenset())
