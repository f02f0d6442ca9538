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

The per-frame path (allocate) works on plain floats: four rotors and three surface channels
are too few for numpy's per-call overhead to pay. Step 3's minimum-norm solution is
x = A^T (A A^T)^-1 rhs through a 4 x 4 Cholesky factor, used where A is well conditioned
(cond(A A^T) <= tr(A A^T) tr((A A^T)^-1) below KAPPA_MAX: then no singular value is near
RCOND and the normal equations lose nothing measurable); elsewhere (the tilt at 90 deg with no
airspeed: rank 3) numpy's SVD lstsq as the docstring says. Step 5's Newton starts from the
last frame's speeds (the second fixed-point pass from the first's), its bracket from the
frame's thrusts at MOT_SPIN_MIN/MAX, and it ends on a residual below 1e-9 of the thrust or
after a step below NEWTON_DONE of the speed (the error then ~(step/W)^2, far below the first).
"""
from __future__ import annotations

import math
from operator import itemgetter, sub, truediv

import numpy as np

from autopilot.allocation.blocks import layout_of
from autopilot.control.tiltrotor.model import AeroModel
from autopilot.types import ActuatorCommand, ActuatorFeedback, AllocatorStatus, FlightPhase, \
    MotorState, Wrench
from sitl.jsonlink import throttle_to_pwm

VERTICAL_WEIGHT = 4.0
RCOND = 1e-9
KAPPA_MAX = 1e7        # bound on cond(A A^T) for the Cholesky path of step 3 (else SVD lstsq)
NEWTON_DONE = 3e-6     # step 5: a Newton step below this fraction of W ends the iteration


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
        # plain-float copies for the per-frame path
        self._bl = tuple(float(x) for x in self.b)
        self._kdl = tuple(float(x) for x in self.kdrag)
        self._radl = tuple(float(x) for x in self.radius)
        self._pxl = tuple(tuple(float(x) for x in row) for row in self._px)
        self._pzl = tuple(tuple(float(x) for x in row) for row in self._pz)
        self._ppl = tuple(zip(*self._pxl, *self._pzl))      # per rotor (px_xyz, pz_xyz)
        self._adv_torque = any(k is not None for k in self.k_torque)
        self._surf_lo = tuple(float(r[0]) for r in self.surf_range)
        self._surf_hi = tuple(float(r[1]) for r in self.surf_range)
        self._rotor_pwm = tuple(zip(self.rotor_channels, self.rotor_max_speed))
        self._servo_pwm = tuple(zip(self.servo_channels, self.servo_pwm))
        self._servo_maps = tuple(dict.fromkeys(self.servo_pwm))    # distinct PwmMaps
        self._servo_groups = tuple((pw, tuple(ch for ch, p in self._servo_pwm if p == pw))
                                   for pw in self._servo_maps)
        self._s0_get = itemgetter(*self.s0_servos) if self.n > 1 else None
        self._surf_pwm = tuple(zip(self.surf_channels, self.surf_pwm))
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
        self._wminl = tuple(float(x) for x in self.w_min)
        self._wmaxl = tuple(float(x) for x in self.w_max)
        self._flol = tuple(float(x) for x in self.f_lo)
        self._fhil = tuple(float(x) for x in self.f_hi)
        self._room = min(map(sub, self._fhil, self._flol))

    # ---------------------------------------------------------------- propeller model
    def thrust_at(self, w, v_axial: float) -> np.ndarray:
        """Rotor thrusts [N] at speeds w [rad/s] with axial inflow v_axial [m/s]: b W^2 times
        C_T(J)/C_T(0) = 1 + k1 J + k2 J^2 + k3 J^3 floored at 0 (simbridge's model)."""
        return np.array(self._thrusts([float(x) for x in w], float(v_axial)))

    def _thrusts(self, w, v_axial: float) -> list:
        out = [b * x * x for b, x in zip(self._bl, w)]
        if v_axial <= 0.0:
            return out
        pv = math.pi * v_axial
        for i, (k, rad) in enumerate(zip(self.k_thrust, self._radl)):
            if k is not None:
                x = w[i]
                j = pv / ((x if x > 1e-6 else 1e-6) * rad)
                r = 1.0 + j * (k[0] + j * (k[1] + j * k[2]))
                out[i] *= r if r > 0.0 else 0.0
        return out

    def _thrust_limits(self, v_axial: float) -> tuple[list, list, float]:
        """(thrusts at w_min, thrusts at w_max, the smallest span between them) at this
        axial inflow: _thrusts of both in one loop."""
        lo, hi = list(self._flol), list(self._fhil)
        pv = math.pi * v_axial
        for i, (k, rad, wl, wh) in enumerate(zip(self.k_thrust, self._radl, self._wminl,
                                                  self._wmaxl)):
            if k is not None:
                k0, k1, k2 = k
                j = pv / ((wl if wl > 1e-6 else 1e-6) * rad)
                r = 1.0 + j * (k0 + j * (k1 + j * k2))
                lo[i] *= r if r > 0.0 else 0.0
                j = pv / ((wh if wh > 1e-6 else 1e-6) * rad)
                r = 1.0 + j * (k0 + j * (k1 + j * k2))
                hi[i] *= r if r > 0.0 else 0.0
        return lo, hi, min(map(sub, hi, lo))

    def speeds_for(self, f, v_axial: float, guess=None) -> np.ndarray:
        """Rotor speeds [rad/s] giving thrusts f [N] at axial inflow v_axial (step 5), within
        [w_min, w_max]: b W^2 r(pi V / (W R)) = f, solved per rotor by Newton's method kept
        inside a bracket (the thrust rises with W at fixed V wherever it is positive), from
        `guess` (the last frame's speeds: two or three steps) or the top speed."""
        v = float(v_axial)
        f = [float(x) for x in f]
        g = None if guess is None else [float(x) for x in guess]
        if v > 0.0:
            lo, hi = self._thrusts(self._wminl, v), self._thrusts(self._wmaxl, v)
        else:
            lo, hi = self._flol, self._fhil
        return np.array(self._speeds(f, v, g, lo, hi))

    def _speeds(self, f, v_axial: float, guess, f_lo, f_hi) -> list:
        """speeds_for on floats; f_lo, f_hi: the thrusts at w_min, w_max at this inflow."""
        sqrt = math.sqrt
        wmin, wmax, bl = self._wminl, self._wmaxl, self._bl
        if v_axial <= 0.0:
            return [min(wmax[i], max(wmin[i], sqrt(max(f[i], 0.0) / bl[i])))
                    for i in range(self.n)]
        w = []
        for i, k in enumerate(self.k_thrust):
            fi = f[i] if f[i] > 0.0 else 0.0
            if k is None:
                w.append(sqrt(fi / bl[i]))
                continue
            lo, hi = wmin[i], wmax[i]
            if fi >= f_hi[i]:
                w.append(hi)
                continue
            if fi <= f_lo[i]:
                w.append(lo)
                continue
            b, c = bl[i], math.pi * v_axial / self._radl[i]
            k0, k1, k2 = k
            tol = 1e-9 * fi if fi > 1.0 else 1e-9
            x = guess[i] if guess is not None and lo < guess[i] < hi else hi
            for _ in range(40):
                j = c / x                      # thrust(x) - f and its slope, J = c / x
                r = 1.0 + j * (k0 + j * (k1 + j * k2))
                if r <= 0.0:
                    gx, dg = -fi, 0.0
                else:
                    dr = -(k0 + j * (2.0 * k1 + 3.0 * j * k2)) * j / x
                    gx, dg = b * x * x * r - fi, b * (2.0 * x * r + x * x * dr)
                if gx > 0.0:
                    hi = x
                else:
                    lo = x
                if abs(gx) < tol:
                    break
                if dg > 0.0:
                    step = gx / dg
                    xn = x - step
                    if lo < xn < hi:
                        x = xn
                        if abs(step) < NEWTON_DONE * x:
                            break      # quadratic convergence: the residual is now ~1e-11 f
                        continue
                x = 0.5 * (lo + hi)
            w.append(x)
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
        return np.array(self._ratios([float(x) for x in w], float(v_axial)))

    def _ratios(self, w, v_axial: float) -> list:
        out = [1.0] * self.n
        if v_axial <= 0.0:
            return out
        pv = math.pi * v_axial
        for i, (kt, kq, rad) in enumerate(zip(self.k_thrust, self.k_torque, self._radl)):
            if kt is None and kq is None:
                continue
            x = w[i]
            j = pv / ((x if x > 1e-6 else 1e-6) * rad)
            if kt is None:
                ft = 1.0
            else:
                ft = 1.0 + j * (kt[0] + j * (kt[1] + j * kt[2]))
                if ft < 0.0:
                    ft = 0.0
            if kq is None:
                fq = 1.0
            else:
                fq = 1.0 + j * (kq[0] + j * (kq[1] + j * kq[2]))
                if fq < 0.0:
                    fq = 0.0
            q = fq / ft if ft > 0.25 else fq / 0.25
            out[i] = q if q < 4.0 else 4.0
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
        rows = self.model.surface_rows(v_frd) if bs is None else \
            tuple([float(x) for x in r] for r in np.asarray(bs, float))
        ratio = None if drag_ratio is None else [float(x) for x in drag_ratio]
        df, u = self._split(float(tau[0]), float(tau[1]), float(tau[2]), math.sin(s),
                            math.cos(s), float(collective), ratio, rows)
        return np.array(df), np.array(u)

    @staticmethod
    def _surface_gram(bs) -> tuple[float, ...]:
        """The surface columns' part of A A^T: (00, 11, 22, 10, 20, 21)."""
        g00 = g11 = g22 = g10 = g20 = g21 = 0.0
        for x, y, z in zip(*bs):
            g00 += x * x
            g11 += y * y
            g22 += z * z
            g10 += y * x
            g20 += z * x
            g21 += z * y
        return g00, g11, g22, g10, g20, g21

    def _split(self, t0, t1, t2, sn, cs, T, ratio, bs, sg=None) -> tuple[list, list]:
        """split_torque on floats: sn, cs the tilt's sine and cosine, ratio the drag ratios
        (None: 1), bs the surface columns as three rows, sg their _surface_gram."""
        n = self.n
        kd = self._kdl if ratio is None else [a * b for a, b in zip(self._kdl, ratio)]
        a0, a1, a2 = [], [], []
        m00 = m11 = m22 = m10 = m20 = m21 = m30 = m31 = m32 = 0.0
        for (px0, px1, px2, pz0, pz1, pz2), k in zip(self._ppl, kd):
            x = sn * px0 - cs * pz0 - sn * k
            y = sn * px1 - cs * pz1
            z = sn * px2 - cs * pz2 + cs * k
            a0.append(x)
            a1.append(y)
            a2.append(z)
            m00 += x * x
            m11 += y * y
            m22 += z * z
            m10 += y * x
            m20 += z * x
            m21 += z * y
            m30 += x
            m31 += y
            m32 += z
        s0, s1, s2 = bs
        if sg is None:
            sg = self._surface_gram(bs)
        g00, g11, g22, g10, g20, g21 = sg
        m00 += g00
        m11 += g11
        m22 += g22
        m10 += g10
        m20 += g20
        m21 += g21
        m33 = float(n)
        c = T / n
        r0 = t0 - m30 * c
        r1 = t1 - m31 * c
        r2 = t2 - m32 * c
        # Cholesky M = L L^T and L^-1 (tr(M^-1) = |L^-1|_F^2 bounds the condition)
        y = None
        d0 = m00
        if d0 > 0.0:
            l00 = math.sqrt(d0)
            l10, l20, l30 = m10 / l00, m20 / l00, m30 / l00
            d1 = m11 - l10 * l10
            if d1 > 0.0:
                l11 = math.sqrt(d1)
                l21, l31 = (m21 - l20 * l10) / l11, (m31 - l30 * l10) / l11
                d2 = m22 - l20 * l20 - l21 * l21
                if d2 > 0.0:
                    l22 = math.sqrt(d2)
                    l32 = (m32 - l30 * l20 - l31 * l21) / l22
                    d3 = m33 - l30 * l30 - l31 * l31 - l32 * l32
                    if d3 > 0.0:
                        l33 = math.sqrt(d3)
                        i00, i11, i22, i33 = 1.0 / l00, 1.0 / l11, 1.0 / l22, 1.0 / l33
                        i10 = -l10 * i00 * i11
                        i21 = -l21 * i11 * i22
                        i20 = -(l20 * i00 + l21 * i10) * i22
                        i32 = -l32 * i22 * i33
                        i31 = -(l31 * i11 + l32 * i21) * i33
                        i30 = -(l30 * i00 + l31 * i10 + l32 * i20) * i33
                        tr_inv = (i00 * i00 + i11 * i11 + i22 * i22 + i33 * i33 + i10 * i10
                                  + i20 * i20 + i21 * i21 + i30 * i30 + i31 * i31 + i32 * i32)
                        if (m00 + m11 + m22 + m33) * tr_inv < KAPPA_MAX:
                            # z = L^-1 r (r_3 = 0), y = L^-T z
                            z0 = i00 * r0
                            z1 = i10 * r0 + i11 * r1
                            z2 = i20 * r0 + i21 * r1 + i22 * r2
                            z3 = i30 * r0 + i31 * r1 + i32 * r2
                            y = (i00 * z0 + i10 * z1 + i20 * z2 + i30 * z3,
                                 i11 * z1 + i21 * z2 + i31 * z3,
                                 i22 * z2 + i32 * z3,
                                 i33 * z3)
        if y is None:      # rank-deficient or ill-conditioned: the SVD pseudo-inverse
            A = np.zeros((4, n + len(s0)))
            A[0, :n], A[1, :n], A[2, :n] = a0, a1, a2
            A[0, n:], A[1, n:], A[2, n:] = s0, s1, s2
            A[3, :n] = 1.0
            x = np.linalg.lstsq(A, np.array([r0, r1, r2, 0.0]), rcond=RCOND)[0].tolist()
            return x[:n], x[n:]
        y0, y1, y2, y3 = y
        df = [x * y0 + y * y1 + z * y2 + y3 for x, y, z in zip(a0, a1, a2)]
        u = [x * y0 + y * y1 + z * y2 for x, y, z in zip(s0, s1, s2)]
        return df, u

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
        fbs = fb.servo_angle_rad
        if fbs and len(fbs) >= self.n_servos:
            self.s0_meas = (sum(self._s0_get(fbs)) if self._s0_get is not None
                            else fbs[self.s0_servos[0]]) / self.n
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
        sn, cs = math.sin(s), math.cos(s)
        va = wrench.air_vel_frd_m_s
        v_ax = max(0.0, va[0] * sn - va[2] * cs)      # v^a . d(s)
        if v_ax > 0.0:
            f_lo, f_hi, room = self._thrust_limits(v_ax)
        else:
            f_lo, f_hi, room = self._flol, self._fhil, self._room
        # with inflow the drag torque per newton depends on J, i.e. on the speeds the split
        # gives: a fixed point, started from the last frame's speeds (two passes a frame)
        bs = self.model.surface_rows(va)
        sg = self._surface_gram(bs)
        adv = v_ax > 0.0 and self._adv_torque
        prev = self._w_prev
        ratio = self._ratios(prev, v_ax) if adv and prev is not None else None
        t0, t1, t2 = wrench.torque_frd_nm
        for k in range(2 if adv else 1):
            df, u = self._split(t0, t1, t2, sn, cs, T, ratio, bs, sg)
            f, k_t, k_f, cut = self._limit(T, df, f_lo, f_hi, room)
            w = self._speeds(f, v_ax, prev, f_lo, f_hi)
            if adv and k == 0:
                ratio, prev = self._ratios(w, v_ax), w
        self._w_prev = w
        u_c = []
        sat = cut or k_t < 0.999
        for x, lo, hi in zip(u, self._surf_lo, self._surf_hi):
            xc = lo if x < lo else (hi if x > hi else x)
            if abs(xc - x) > 1e-9:
                sat = True
            u_c.append(xc)
        self.last_surface_rad[:] = u_c
        self.last_thrust_n[:] = f
        speeds = tuple(w)
        servos = (s_cmd,) * self.n_servos
        out = ActuatorCommand(t, speeds, self._pwm_same_servos(speeds, s_cmd, u_c), servos, ())
        pct = int(100 * max(map(truediv, speeds, self.rotor_max_speed)))
        status = AllocatorStatus(t, sat, (k_f, 1.0, k_f, k_t, k_t, k_t), sum(f), pct,
                                 fb.failed, fb.detected, fb.suspected)
        return out, status

    def _limit(self, T: float, df, lo, hi, room=None) -> tuple[list, float, float, bool]:
        """Rotor thrusts T/n + k df within [lo, hi]: the collective shifts first (attitude
        before thrust, as ArduCopter), then the offsets scale; (f, k_torque, k_force, cut).
        room: min(hi - lo) if known."""
        base = T / self.n
        span = max(df) - min(df)
        if room is None:
            room = min(map(sub, hi, lo))
        k = 1.0 if span <= room else room / span
        d = df if k == 1.0 else [k * x for x in df]
        c_lo = max(map(sub, lo, d))
        c_hi = min(map(sub, hi, d))
        c = c_lo if base < c_lo else base
        if c_hi < c:
            c = c_hi
        f = []
        for x, lo_, hi_ in zip(d, lo, hi):
            v = c + x
            if v < lo_:
                v = lo_
            if v > hi_:
                v = hi_
            f.append(v)
        k_f = (1.0 if c >= base else c / base) if base > 1e-9 else 1.0
        return f, k, k_f, abs(c - base) > 1e-6 * max(1.0, base) or k < 1.0

    def _pwm_same_servos(self, speeds, servo: float, surf) -> tuple[float, ...]:
        """_pwm with every servo at the same angle (each distinct PWM map evaluated once)."""
        out = [0.0] * self.n_channels
        for i, (ch, wm) in enumerate(self._rotor_pwm):
            wv = speeds[i]
            out[ch] = throttle_to_pwm(wv / wm) if wv > 0 else 1000.0
        for pw, chans in self._servo_groups:
            v = pw.angle_to_pwm(servo)
            for ch in chans:
                out[ch] = v
        for k, (ch, pw) in enumerate(self._surf_pwm):
            out[ch] = pw.angle_to_pwm(surf[k])
        return tuple(out)

    def _pwm(self, speeds, servos, surf) -> tuple[float, ...]:
        out = [0.0] * self.n_channels
        for i, (ch, wm) in enumerate(self._rotor_pwm):
            wv = speeds[i]
            out[ch] = throttle_to_pwm(wv / wm) if wv > 0 else 1000.0
        for j, (ch, pw) in enumerate(self._servo_pwm):
            out[ch] = pw.angle_to_pwm(servos[j])
        for k, (ch, pw) in enumerate(self._surf_pwm):
            out[ch] = pw.angle_to_pwm(float(surf[k]))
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
        surf = (0.0,) * len(self.surf_channels)
        out = ActuatorCommand(time_s, w, self._pwm(w, servos, surf), servos, ())
        wmax = self.rotor_max_speed
        pct = int(100 * max(w[i] / wmax[i] for i in range(self.n)))
        failed = fb.failed if fb is not None else frozenset()
        det = fb.detected if fb is not None else frozenset()
        return out, AllocatorStatus(time_s, False, (1.0,) * 6, 0.0, pct, failed, det,
                                    frozenset())
