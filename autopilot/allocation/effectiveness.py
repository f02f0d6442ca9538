"""Generic control allocation over a stacked effectiveness matrix (allocator `effectiveness`).

B (6 x m) is stacked from per-rotor blocks (`blocks.py`: fixed rotors, rotors on 1- or 2-DOF
hinges). The axes the airframe controls are the wrench axes that raise B's rank, taken in the
order Fz, tau_x, tau_y, tau_z, Fx, Fy (a flat multirotor: Fz and the torques; the BioTetra:
all six). Per frame:

  1. v = B_H^+ w over the controlled axes and the healthy rotors H (failed rotors' columns
     removed; pseudo-inverses cached per failure set). Unsaturated, B v = w exactly. Outside
     the fixed-rotor case every virtual input is a force (fixed rotors: b W^2).
  2. Desaturation.
     - Fixed rotors only (box limits on W^2), axes (Fz, tau): ArduCopter's priorities -- roll/
       pitch scaled only if their spread alone exceeds the W^2 range, then yaw scaled to what
       fits (bisection), then the collective shifted to the nearest value that fits. For a quad
       B is square and B^+ = B^-1: OS4 eq. 6 solved for the W_i^2.
     - Otherwise (hinged rotors, |v_i| <= f_max): torque first, v = k_t B^+[0; tau] +
       k_f B^+[F; 0] with the largest k_f (then k_t) in [0, 1] that fits, by bisection
       (seed 000 eq. 22-24 with priorities).
  3. Per rotor: W = sqrt(v) (fixed) or the hinge's recovery (`hinged_rotor.py`, eq. 16) and
     W = sqrt(f / b) (eq. 3); failed rotors at spin-arm idle.
  4. Arm joints (airframes with an arm): the wrench's joint torques pass through, each clamped
     to its motor's stall torque (0 N m when the motors are not running).
  5. One `OutputMapper` makes the servo-packet channels.
The achieved fraction per axis, saturation, thrust and failures go out in `AllocatorStatus`.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.allocation.blocks import EffectivenessLayout, effectiveness_matrix, layout_of
from autopilot.allocation.hinged_rotor import make_hinged
from autopilot.allocation.outputs import OutputMapper
from autopilot.types import (ActuatorCommand, ActuatorFeedback, AllocatorStatus, FlightPhase,
                             MotorState, Wrench)
from sitl.airframe import Airframe

RATE_FILTER_S = 0.02      # low-pass on the allocated angle rates used for the servo lead
AXIS_PRIORITY = (2, 3, 4, 5, 0, 1)
_EMPTY: frozenset[int] = frozenset()


def controlled_axes(b: np.ndarray, tol: float = 1e-9) -> tuple[int, ...]:
    """Wrench axes (0..5 = Fx, Fy, Fz, tx, ty, tz) that raise the rank of B, in AXIS_PRIORITY
    order, returned sorted."""
    scale = np.max(np.abs(b), axis=1, keepdims=True)
    bn = b / np.where(scale > 0, scale, 1.0)
    picked: list[int] = []
    for ax in AXIS_PRIORITY:
        if scale[ax, 0] <= 0:
            continue
        trial = picked + [ax]
        if np.linalg.matrix_rank(bn[trial, :], tol=tol) == len(trial):
            picked = trial
    return tuple(sorted(picked))


class EffectivenessAllocator:
    """Allocator contract (`autopilot.allocation.base.Allocator`) over stacked blocks."""
    param_prefixes = ("MOT_SPIN", "TILT_ALLOC_", "TILT_SERVO_", "TILT_LOCK_")

    def __init__(self, airframe: Airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10, layout: EffectivenessLayout | None = None):
        self.layout = layout if layout is not None else layout_of(airframe)
        lay = self.layout
        self.n = len(lay.rotors)
        self.rotor_max_speed = tuple(r.max_speed_rad_s for r in lay.rotors)
        self.k1 = tuple(r.thrust_coeff_b for r in lay.rotors)
        self.mapper = OutputMapper(lay)
        self.joint_limits = tuple(j.torque_limit_nm for j in lay.joints)
        self._joint_zero = (0.0,) * len(lay.joints)
        self._all = range(self.n)
        self._pct = 100.0 / self.rotor_max_speed[0] if len(set(self.rotor_max_speed)) == 1 \
            else None
        hinge_of = lay.hinge_of
        self.hinged = [make_hinged(hinge_of[i]) if i in hinge_of else None
                       for i in range(self.n)]
        self._hinges = [(i, h) for i, h in enumerate(self.hinged) if h is not None]
        self.n_servos = len(lay.servo_channels)
        self._servo_index = [(h.spec.servos, h) for _, h in self._hinges]
        self.drag_in_matrix = True
        self.project = True
        self.use_lead = True
        self._segments: list[tuple[int, int]] | None = None
        self.set_limits(spin_min, spin_max, spin_arm)
        self._failed: frozenset[int] = _EMPTY
        self.last_f = [0.0] * self.n
        self.clipped = False                 # box limits cut the priority scheme's result
        self._last_t: float | None = None
        self._build_matrix()

    # ---------------------------------------------------------------- configuration
    def configure(self, params) -> None:
        """MOT_SPIN_MIN/MAX/ARM; TILT_ALLOC_DRAG/PROJ, TILT_SERVO_LEAD, TILT_LOCK_DEG (hinges)."""
        drag = bool(params["TILT_ALLOC_DRAG"])
        if drag != self.drag_in_matrix:
            self.drag_in_matrix = drag
            self._build_matrix()
        self.project = bool(params["TILT_ALLOC_PROJ"])
        self.use_lead = bool(params["TILT_SERVO_LEAD"])
        lock = math.sin(math.radians(params["TILT_LOCK_DEG"]))
        for _, h in self._hinges:
            h.lock_sin = lock
        self.set_limits(params["MOT_SPIN_MIN"], params["MOT_SPIN_MAX"], params["MOT_SPIN_ARM"])

    def set_limits(self, spin_min: float, spin_max: float, spin_arm: float) -> None:
        """Throttle limits as fractions of each rotor's max speed (MOT_SPIN_MIN/MAX/ARM)."""
        wm = self.rotor_max_speed
        self.w_min = tuple(spin_min * w for w in wm)
        self.w_arm_i = tuple(spin_arm * w for w in wm)
        self.w2_lo_i = tuple(v * v for v in self.w_min)
        self.w2_hi_i = tuple((spin_max * w) ** 2 for w in wm)
        self.f_max_i = tuple(k * h for k, h in zip(self.k1, self.w2_hi_i))
        if self._segments is not None:
            self._set_failed(self._failed, force=True)

    def _build_matrix(self) -> None:
        self.B = effectiveness_matrix(self.layout, self.drag_in_matrix)
        self.axes = controlled_axes(self.B)
        segs, k = [], 0
        for i, h in enumerate(self.hinged):
            size = 1 if h is None else (3 if h.dof == 2 else 2)
            segs.append((k, size))
            k += size
        self._segments = segs
        self.box = not self._hinges and self.axes == (2, 3, 4, 5)
        self._pinv_cache: dict[frozenset[int], np.ndarray] = {}
        self._set_failed(self._failed, force=True)

    def pinv(self, failed: frozenset[int] | None = None) -> np.ndarray:
        """B_H^+ (m x axes): zero rows for the failed rotors."""
        failed = self._failed if failed is None else failed
        p = self._pinv_cache.get(failed)
        if p is None:
            a = self.B[list(self.axes), :].copy()
            if not self.box:
                # fixed rotors' inputs in newtons (b W^2), as the hinged ones, so that the
                # min-norm solution weighs all thrusts alike
                for i, (s0, n0) in enumerate(self._segments):
                    if n0 == 1:
                        a[:, s0] /= self.k1[i]
            for i in failed:
                s, n = self._segments[i]
                a[:, s:s + n] = 0.0
            p = np.linalg.pinv(a) if self.box else np.linalg.pinv(a, rcond=1e-10)
            self._pinv_cache[failed] = p
        return p

    def _set_failed(self, failed: frozenset[int], force: bool = False) -> None:
        if failed == self._failed and not force:
            return
        self._failed = failed
        p = self.pinv(failed)
        self._p = p
        self._healthy = [i for i in range(self.n) if i not in failed]
        if self.box:     # columns of the inverse as plain float lists (hot path without numpy)
            self._c_t = [float(v) for v in -p[:, 0]]          # per unit of thrust (N, up)
            self._c_x = [float(v) for v in p[:, 1]]
            self._c_y = [float(v) for v in p[:, 2]]
            self._c_z = [float(v) for v in p[:, 3]]
            self._idx = self._healthy
            b = self.B[list(self.axes)][:, self._healthy]
            _, sv, vt = np.linalg.svd(b)
            rank = int(np.sum(sv > 1e-9 * sv[0])) if sv.size else 0
            self._null = []                      # null-space directions of B_H (per rotor)
            for row in vt[rank:]:
                vec = [0.0] * self.n
                for k, i in enumerate(self._healthy):
                    vec[i] = float(row[k])
                self._null.append(vec)
            self.w2_lo = min((self.w2_lo_i[i] for i in self._healthy), default=0.0)
            self.w2_hi = min((self.w2_hi_i[i] for i in self._healthy), default=0.0)
        else:
            self._p_f = p[:, [j for j, ax in enumerate(self.axes) if ax < 3]]
            self._p_t = p[:, [j for j, ax in enumerate(self.axes) if ax >= 3]]
            self._ax_f = [ax for ax in self.axes if ax < 3]
            self._ax_t = [ax for ax in self.axes if ax >= 3]

    # ---------------------------------------------------------------- fixed rotors (box)
    def mix(self, thrust_n: float, tx: float, ty: float, tz: float):
        """Squared speeds with the priority scheme; returns (w2 list, (kT, kRP, kY))."""
        n, lo, hi = self._idx, self.w2_lo, self.w2_hi
        ct, cx, cy, cz = self._c_t, self._c_x, self._c_y, self._c_z
        if not n:
            return [0.0] * self.n, (0.0, 0.0, 0.0)
        w2 = [thrust_n * ct[i] + tx * cx[i] + ty * cy[i] + tz * cz[i] for i in self._all]
        if self._failed:
            if min(w2[i] for i in n) >= lo and max(w2[i] for i in n) <= hi:
                return w2, (1.0, 1.0, 1.0)
        elif min(w2) >= lo and max(w2) <= hi:
            return w2, (1.0, 1.0, 1.0)          # the usual case: nothing saturates
        if self._null:                          # more rotors than axes: move in B's null space
            shifted = self._null_shift(w2)
            if shifted is not None:
                return shifted, (1.0, 1.0, 1.0)
            free = self._yaw_free(thrust_n, tx, ty, tz)
            if free is not None:
                return free
        rp = [cx[i] * tx + cy[i] * ty for i in range(self.n)]
        yw = [cz[i] * tz for i in range(self.n)]
        avail = hi - lo
        k_rp = 1.0
        span = max(rp[i] for i in n) - min(rp[i] for i in n)
        if span > avail:
            k_rp = avail / span
            rp = [v * k_rp for v in rp]
        k_y = 1.0
        x = [rp[i] + yw[i] for i in range(self.n)]
        if self._spread(x) > avail:
            a, b = 0.0, 1.0                      # bisection on the yaw scale that fits
            for _ in range(12):
                m = 0.5 * (a + b)
                if self._spread([rp[i] + m * yw[i] for i in range(self.n)]) > avail:
                    b = m
                else:
                    a = m
            k_y = a
            x = [rp[i] + k_y * yw[i] for i in range(self.n)]
        # collective: t * c_t[i] added; find admissible t interval, clip the demand into it
        t_lo, t_hi = -math.inf, math.inf
        for i in n:
            c = ct[i]
            if c > 0:
                t_lo = max(t_lo, (lo - x[i]) / c)
                t_hi = min(t_hi, (hi - x[i]) / c)
        t = thrust_n
        if t_lo > t_hi:                          # cannot happen after the scaling above
            t = 0.5 * (t_lo + t_hi)
        elif t < t_lo:
            t = t_lo
        elif t > t_hi:
            t = t_hi
        k_t = t / thrust_n if thrust_n > 1e-9 else 1.0
        w2 = [x[i] + t * ct[i] for i in range(self.n)]
        tol = 1e-6 * hi
        self.clipped = any(w2[i] < lo - tol or w2[i] > hi + tol for i in n)
        w2 = [min(hi, max(lo, v)) for v in w2]
        return w2, (k_t, k_rp, k_y)

    def _yaw_free(self, thrust_n: float, tx: float, ty: float, tz: float):
        """Roll and pitch first, then thrust, then yaw, within the rotor limits: the bounded
        least squares min sum_k (c_k (B_k W^2 - d_k))^2 + eps^2 |W^2 - W_c^2|^2, lo <= W^2 <= hi
        over the healthy rotors, with c = 1e4 on tau_x, tau_y, 1e2 on Fz and 1 on tau_z (rows
        normalised), the small eps term making the solution unique and continuous in the demand
        (a rotor lag cannot follow jumps between vertices). Attitude before collective as in
        ArduCopter's mixer (the collective is what gives way). The exact polish of the free
        rotors is kept only where it meets its rows and stays within the limits. For airframes
        with more rotors than axes (a hexa or octo after a rotor failure)."""
        from scipy.optimize import lsq_linear
        idx, lo, hi = self._idx, self.w2_lo, self.w2_hi
        b = self.B[[2, 3, 4, 5]][:, idx] * hi          # in units of W^2 / hi
        scale = np.max(np.abs(b), axis=1)
        scale[scale == 0] = 1.0
        b = b / scale[:, None]
        dem = np.array([-thrust_n, tx, ty, tz]) / scale
        m = len(idx)
        wts = np.array([1e2, 1e4, 1e4, 1.0])
        eps = 1e-3
        centre = min(1.0, max(lo / hi, thrust_n / (scale[0] * m)))
        a = np.vstack([b * wts[:, None], eps * np.eye(m)])
        y = np.r_[dem * wts, eps * centre * np.ones(m)]
        res = lsq_linear(a, y, bounds=(lo / hi, 1.0), method="bvls")
        if not res.success:
            return None
        v = res.x
        free = (v > lo / hi + 1e-9) & (v < 1.0 - 1e-9)    # polish Fz, tau_x, tau_y (else
        for rows in ((0, 1, 2), (1, 2)):                   # tau_x, tau_y) exactly on the rotors
            if np.count_nonzero(free) < len(rows):         # not at a limit, if that fits
                continue
            r = list(rows)
            vp = v.copy()
            vp[free] += np.linalg.pinv(b[r][:, free]) @ (dem[r] - b[r] @ v)
            if np.all(vp[free] >= lo / hi - 1e-9) and np.all(vp[free] <= 1.0 + 1e-9) \
                    and np.allclose(b[r] @ vp, dem[r], rtol=0, atol=1e-9):
                v = vp
                break
        w2 = [0.0] * self.n
        for k, i in enumerate(idx):
            w2[i] = min(hi, max(lo, float(v[k]) * hi))
        got = (b @ v) * scale
        want = np.array([-thrust_n, tx, ty, tz])
        got = got.tolist()
        k_t = got[0] / want[0] if abs(want[0]) > 1e-9 else 1.0
        k_rp = min((got[j] / want[j] for j in (1, 2) if abs(want[j]) > 1e-9), default=1.0)
        k_y = max(0.0, min(1.0, got[3] / tz)) if abs(tz) > 1e-9 else 1.0
        got = np.asarray(got)
        self.clipped = bool(np.any(np.abs(got - want) > 1e-6 * np.maximum(np.abs(want), 1e-2)))
        return w2, (float(k_t), float(k_rp), float(k_y))

    def _null_shift(self, w2: list[float]) -> list[float] | None:
        """W^2 + sum s_k n_k (B n_k = 0: the same wrench) inside [lo, hi], each s_k the one
        nearest 0 in its admissible interval, taken direction by direction; None if none fits."""
        lo, hi, n = self.w2_lo, self.w2_hi, self._idx
        x = list(w2)
        for vec in self._null:
            s_lo, s_hi = -math.inf, math.inf
            for i in n:
                c = vec[i]
                if abs(c) < 1e-12:
                    if not lo <= x[i] <= hi:
                        s_lo, s_hi = math.inf, -math.inf
                    continue
                a, b = (lo - x[i]) / c, (hi - x[i]) / c
                if a > b:
                    a, b = b, a
                s_lo, s_hi = max(s_lo, a), min(s_hi, b)
            if s_lo > s_hi:
                continue
            s = 0.0 if s_lo <= 0.0 <= s_hi else (s_lo if s_lo > 0.0 else s_hi)
            x = [x[i] + s * vec[i] for i in range(self.n)]
        if min(x[i] for i in n) >= lo - 1e-9 * hi and max(x[i] for i in n) <= hi * (1 + 1e-9):
            return [min(hi, max(lo, v)) for v in x]
        return None

    def _spread(self, x) -> float:
        """Range of W^2 that per-rotor offsets x need once the collective is free."""
        ct, n = self._c_t, self._idx
        c_hi = max(ct[i] for i in n)
        if c_hi - min(ct[i] for i in n) < 1e-12 * c_hi:
            return max(x[i] for i in n) - min(x[i] for i in n)   # uniform c_t (symmetric frames)
        pos = [i for i in n if ct[i] > 1e-12 * c_hi]
        return max(x[i] / ct[i] for i in pos) * c_hi - min(x[i] / ct[i] for i in pos) * c_hi

    # ---------------------------------------------------------------- generic (hinges)
    def solve(self, wrench6) -> tuple[np.ndarray, float, float]:
        """v with B v = w if it fits, else torque first; (v, k_force, k_torque)."""
        w = np.asarray(wrench6, float)
        wa = w[list(self.axes)]
        u = self._p @ wa
        if self._fits(u):
            return u, 1.0, 1.0
        u_f = self._p_f @ w[self._ax_f]
        u_t = self._p_t @ w[self._ax_t]
        k_t = 1.0
        if not self._fits(u_t):                   # torque alone does not fit: scale it
            k_t = self._bisect(lambda k: k * u_t)
            return k_t * u_t, 0.0, k_t
        k_f = self._bisect(lambda k: u_t + k * u_f)
        return u_t + k_f * u_f, k_f, k_t

    def _fits(self, u: np.ndarray) -> bool:
        v = u.tolist()
        for i, (s, n) in enumerate(self._segments):
            if n == 1:
                if v[s] > self.f_max_i[i]:
                    return False
            elif n == 3:
                if math.sqrt(v[s] * v[s] + v[s + 1] * v[s + 1] + v[s + 2] * v[s + 2]) \
                        > self.f_max_i[i]:
                    return False
            elif math.sqrt(v[s] * v[s] + v[s + 1] * v[s + 1]) > self.f_max_i[i]:
                return False
        return True

    def _bisect(self, fn) -> float:
        lo, hi = 0.0, 1.0
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            if self._fits(fn(mid)):
                lo = mid
            else:
                hi = mid
        return lo

    # ---------------------------------------------------------------- the stage
    def allocate(self, wrench: Wrench, phase: FlightPhase, fb: ActuatorFeedback,
                 motors: MotorState) -> tuple[ActuatorCommand, AllocatorStatus]:
        if fb.failed is not self._failed and fb.failed != self._failed:
            self._set_failed(fb.failed)
        if self._hinges and fb.servo_angle_rad:
            self._take_servo_feedback(fb.servo_angle_rad)
        if motors is not MotorState.RUN:
            return self.idle(wrench.time_s, motors is MotorState.SPIN_ARM, fb)
        f = wrench.force_frd_n
        thrust = math.sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2])
        if self.box:
            w, achieved, sat = self._allocate_box(wrench)
            servos = ()
        else:
            w, achieved, sat = self._allocate_generic(wrench)
            servos = self._servo_angles()
        joints = self._joint_torques(wrench.joint_torque_nm)
        out = ActuatorCommand(wrench.time_s, w, self.mapper.pwm(w, servos, joints), servos,
                              joints)
        return out, AllocatorStatus(wrench.time_s, sat, achieved, thrust, self._throttle_pct(w),
                                    self._failed, fb.detected, fb.suspected)

    def _allocate_box(self, wrench: Wrench):
        tx, ty, tz = wrench.torque_frd_nm
        self.clipped = False
        w2, (k_t, k_rp, k_y) = self.mix(-wrench.force_frd_n[2], tx, ty, tz)
        if self._failed:
            arm = self.w_arm_i
            w = tuple(arm[i] if i in self._failed else math.sqrt(v) for i, v in enumerate(w2))
        else:
            sq = math.sqrt
            w = tuple([sq(v) for v in w2])
        sat = k_rp < 0.999 or k_y < 0.999 or abs(k_t - 1.0) > 1e-3 or self.clipped
        return w, (1.0, 1.0, k_t, k_rp, k_rp, k_y), sat

    def _allocate_generic(self, wrench: Wrench):
        u, k_f, k_t = self.solve(wrench.force_frd_n + wrench.torque_frd_nm)
        ul = u.tolist()
        clamped = False
        failed = self._failed
        t = wrench.time_s
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        k_rate = dt / (dt + RATE_FILTER_S) if 0.0 < dt < 0.1 else 0.0
        w_cmd = [0.0] * self.n
        f_out = [0.0] * self.n
        for i, (s, n) in enumerate(self._segments):
            h = self.hinged[i]
            if h is None:
                v = 0.0 if i in failed else min(self.w2_hi_i[i],
                                                max(self.w2_lo_i[i], ul[s] / self.k1[i]))
                f_out[i] = self.k1[i] * v
                w_cmd[i] = self.w_arm_i[i] if i in failed else math.sqrt(v)
                continue
            v = ul[s:s + n]
            f = math.sqrt(sum(x * x for x in v))
            f, c = h.step(v, f, i in failed, k_rate, dt, self.use_lead, self.project)
            clamped = clamped or c
            f_out[i] = f
            if i in failed:
                w_cmd[i] = self.w_arm_i[i]
            else:
                w_cmd[i] = min(self.rotor_max_speed[i], max(self.w_min[i],
                                                             math.sqrt(f / self.k1[i])))
        self.last_f = f_out
        sat = k_f < 0.999 or k_t < 0.999 or clamped
        return tuple(w_cmd), (k_f, k_f, k_f, k_t, k_t, k_t), sat

    def _joint_torques(self, tau) -> tuple[float, ...]:
        """The controller's joint torques clamped to each motor's stall torque (missing: 0)."""
        lim = self.joint_limits
        if not lim:
            return ()
        n = len(tau)
        return tuple(min(m, max(-m, float(tau[k]))) if k < n else 0.0
                     for k, m in enumerate(lim))

    def _take_servo_feedback(self, s) -> None:
        if len(s) < self.n_servos:
            return
        for idx, h in self._servo_index:
            h.meas = [s[j] for j in idx]

    def _servo_angles(self) -> tuple[float, ...]:
        out = [0.0] * self.n_servos
        for idx, h in self._servo_index:
            for k, j in enumerate(idx):
                out[j] = h.cmd[k]
        return tuple(out)

    def _throttle_pct(self, w) -> int:
        if not w:
            return 0
        if self._pct is not None:
            return int(max(w) * self._pct)
        wm = self.rotor_max_speed
        return int(100 * max(w[i] / wm[i] for i in self._all))

    def idle(self, time_s: float, armed: bool, fb: ActuatorFeedback | None = None
             ) -> tuple[ActuatorCommand, AllocatorStatus]:
        """Disarmed: motors off, servos centred. Armed on the ground: spin-arm speed, thrust axes
        vertical (ready for take-off)."""
        for _, h in self._hinges:
            h.idle(armed)
        self._last_t = None
        w = self.w_arm_i if armed else (0.0,) * self.n
        servos = self._servo_angles() if self._hinges else ()
        joints = self._joint_zero
        out = ActuatorCommand(time_s, tuple(w), self.mapper.pwm(w, servos, joints), servos,
                              joints)
        fb_det = fb.detected if fb is not None else _EMPTY
        return out, AllocatorStatus(time_s, False, (1.0,) * 6, 0.0, self._throttle_pct(w),
                                    self._failed, fb_det, _EMPTY)
