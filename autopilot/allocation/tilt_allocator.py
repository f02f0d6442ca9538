"""Allocation for 2-DOF tilting rotor modules (BioTetra, seed 000 eq. 16-24), reusable by any
airframe whose rotors tilt on two servos (`sitl.tilt_modules`).

Virtual input (eq. 17): u = [u_1; ...; u_n], u_i = f_i g(alpha_i, beta_i) the force of module i in
its base frame. The body wrench is linear in u, w = A u (eq. 18), with A built from geometry by
`TiltModuleSet.wrench_matrix` (constant: it does not depend on the tilt). The seed solves
u = Q^+ (M y - h) (eq. 22-24) with Q = blkdiag(R, I) A; since blkdiag(R, I) is orthogonal,
Q^+ = A^+ blkdiag(R^T, I), i.e. the same as solving A u = w for the body wrench w the controller
hands over (autopilot/control/full_pose.py computes w = (R^T (M y_p - m g), J y_w + w x J w)).

Steps per frame:
  1. u = A_H^+ w over the healthy modules H (failed modules' columns removed; pseudo-inverses
     cached per failure set). Unsaturated, A u = w exactly (tests: within 1e-9).
  2. Saturation (some |u_i| > f_max): priority scaling, torque first (attitude), then force:
     u = k_t A^+ [0; tau] + k_f A^+ [F; 0] with the largest k_f (then k_t) in [0, 1] that fits,
     by bisection. The achieved fractions go back in ActuatorCommand.wrench_achieved and
     `saturated` (anti-windup).
  3. Recovery (eq. 16): f_i = |u_i|, alpha_i = asin(P^b/f), beta_i = atan2(P^a, P^c) (the printed
     "arcsin(P_i^a, f_i)" is a typo). Continuity: of the two solutions (alpha, beta) and
     (pi - alpha, beta + pi), each unwrapped to the equivalent angle nearest the servo's measured
     (or last commanded) angle, the one needing the smaller servo motion is taken; ranged servos
     only take solutions inside their range. So angles never jump at +-180 deg and no sub-targets
     are needed for a full turn (seed Sec. V-A split its 360 deg turn into six for this reason).
     Near alpha = +-90 deg (gimbal lock: the beta axis is along the thrust, beta undefined) beta
     is held and alpha is the best angle on the held beta's circle.
  4. Servo lead (TILT_SERVO_LEAD): the servos are sent target + T * d(target)/dt (T their time
     constant, the rate low-passed over 20 ms), which removes the ramp lag of a first-order servo.
  5. Thrust: optionally the force projected on the measured (lagging) thrust axis,
     f_i = max(0, u_i . g(alpha_meas, beta_meas)), so a servo still on its way does not push
     in the wrong direction; rotor speed W_i = sqrt(f_i / k1) (eq. 3). A servo more than 3 deg
     from its allocated angle (slew-rate limited) is reported as saturation, like a tilt range
     without a solution, so the position integrator does not wind up meanwhile.

Failures: told (`set_told_failures`, from MAV_CMD_INJECT_FAILURE) or detected from the motor
speed feedback (measured speed below half its command for TILT_FAIL_TIME while commanded above
idle). A failed motor is commanded to idle speed; it is taken back when its speed follows the
idle command again.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.allocation.base import Allocator
from autopilot.types import ActuatorCommand, Estimate, SensorFrame, Wrench
from sitl.airframe import Airframe
from sitl.jsonlink import throttle_to_pwm
from sitl.tilt_modules import angle_to_pwm, tilt_direction, tilt_modules_of

TWO_PI = 2.0 * math.pi
RATE_FILTER_S = 0.02      # low-pass on the allocated angle rates used for the servo lead
ALIGNED_COS = math.cos(math.radians(3.0))   # measured axis within 3 deg of the allocated one


def _nearest(angle: float, ref: float) -> float:
    """The angle equivalent to `angle` (mod 2 pi) nearest `ref`."""
    return ref + (angle - ref + math.pi) % TWO_PI - math.pi


class TiltAllocator(Allocator):
    def __init__(self, airframe: Airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10):
        tm = tilt_modules_of(airframe)
        if tm is None:
            raise ValueError(f"airframe {airframe.name}: no tilt_modules section")
        self.tm = tm
        self.n = tm.n
        self.k1 = airframe.rotor.thrust_coeff_b
        self.k2 = airframe.rotor.drag_coeff_d / airframe.rotor.thrust_coeff_b
        self.w_max = airframe.rotor.max_speed_rad_s
        self.base = [tm.base_frd[i] for i in range(self.n)]
        self.ranges_a = tm.alpha_servo.range_rad
        self.ranges_b = tm.beta_servo.range_rad
        self.channels = max(tm.motor_channels + tm.alpha_channels + tm.beta_channels) + 1
        # options (parameters TILT_*; see configure)
        self.drag_in_matrix = True
        self.project = True
        self.lock_sin = math.sin(math.radians(3.0))
        self.detect = True
        self.fail_time_s = 0.1
        self.set_limits(spin_min, spin_max, spin_arm)
        self._build_matrix()
        # state
        self.told_failed: frozenset[int] = frozenset()
        self.detected_failed: set[int] = set()
        self._under_since = [None] * self.n
        self._recover_since = [None] * self.n
        self.alpha_cmd = [0.0] * self.n      # what the servos are sent (target + lead)
        self.beta_cmd = [0.0] * self.n
        self.alpha_tgt = [0.0] * self.n      # allocated angles (eq. 16)
        self.beta_tgt = [0.0] * self.n
        self._rate_a = [0.0] * self.n        # filtered target rates for the servo lead
        self._rate_b = [0.0] * self.n
        self._last_t: float | None = None
        self.lead_s = (tm.alpha_servo.time_constant_s, tm.beta_servo.time_constant_s)
        if tm.ideal_actuators:
            self.lead_s = (0.0, 0.0)
        self.max_rate = (tm.alpha_servo.max_rate_rad_s, tm.beta_servo.max_rate_rad_s)
        self.use_lead = True
        self._clamped = False
        self.alpha_meas: list[float] | None = None
        self.beta_meas: list[float] | None = None
        self.rotor_meas: tuple[float, ...] = ()
        self.last_w_cmd = [0.0] * self.n
        self.last_f = [0.0] * self.n
        self._level_angles = self._angles_for_direction(np.array([0.0, 0.0, -1.0]))

    # ---------------------------------------------------------------- configuration
    def _build_matrix(self) -> None:
        self.A = self.tm.wrench_matrix(self.k2 if self.drag_in_matrix else 0.0)
        self._pinv_cache: dict[frozenset[int], np.ndarray] = {}

    def configure(self, params) -> None:
        """Read TILT_* options (and MOT_SPIN_*) from a parameter store."""
        drag = bool(params["TILT_ALLOC_DRAG"])
        if drag != self.drag_in_matrix:
            self.drag_in_matrix = drag
            self._build_matrix()
        self.project = bool(params["TILT_ALLOC_PROJ"])
        self.use_lead = bool(params["TILT_SERVO_LEAD"])
        self.lock_sin = math.sin(math.radians(params["TILT_LOCK_DEG"]))
        self.detect = bool(params["TILT_FAIL_DETECT"])
        self.fail_time_s = float(params["TILT_FAIL_TIME"])
        self.set_limits(params["MOT_SPIN_MIN"], params["MOT_SPIN_MAX"], params["MOT_SPIN_ARM"])

    def set_limits(self, spin_min: float, spin_max: float, spin_arm: float) -> None:
        self.f_max = self.k1 * (spin_max * self.w_max) ** 2
        self.w_min = spin_min * self.w_max
        self.w_arm = spin_arm * self.w_max

    def set_told_failures(self, failed: frozenset[int]) -> None:
        self.told_failed = frozenset(int(i) for i in failed if 0 <= int(i) < self.n)

    @property
    def failed(self) -> frozenset[int]:
        return self.told_failed | frozenset(self.detected_failed)

    def pinv(self, failed: frozenset[int] | None = None) -> np.ndarray:
        """A_H^+ (3n x 6): zero rows for the failed modules."""
        failed = self.failed if failed is None else failed
        p = self._pinv_cache.get(failed)
        if p is None:
            a = self.A.copy()
            for i in failed:
                a[:, 3 * i:3 * i + 3] = 0.0
            p = np.linalg.pinv(a, rcond=1e-10)
            self._pinv_cache[failed] = p
        return p

    # ---------------------------------------------------------------- feedback
    def observe(self, frame: SensorFrame, armed: bool) -> None:
        """Servo angle and rotor speed feedback of this frame; motor failure detection."""
        s = frame.servo_angle_rad
        if len(s) >= 2 * self.n:
            self.alpha_meas = list(s[:self.n])
            self.beta_meas = list(s[self.n:2 * self.n])
        self.rotor_meas = frame.rotor_speed_rad_s
        if not (self.detect and armed) or len(self.rotor_meas) < self.n:
            if not armed:
                self.detected_failed.clear()
                self._under_since = [None] * self.n
            return
        t = frame.time_s
        for i in range(self.n):
            cmd, meas = self.last_w_cmd[i], self.rotor_meas[i]
            if i in self.detected_failed:
                # commanded at idle: back when it follows that command again
                ok = cmd > 0 and abs(meas - cmd) < 0.2 * cmd
                if ok:
                    if self._recover_since[i] is None:
                        self._recover_since[i] = t
                    elif t - self._recover_since[i] >= 5 * self.fail_time_s:
                        self.detected_failed.discard(i)
                        self._recover_since[i] = None
                else:
                    self._recover_since[i] = None
                continue
            under = cmd > 1.5 * self.w_min and meas < 0.5 * cmd
            if under:
                if self._under_since[i] is None:
                    self._under_since[i] = t
                elif t - self._under_since[i] >= self.fail_time_s:
                    self.detected_failed.add(i)
                    self._under_since[i] = None
            else:
                self._under_since[i] = None

    # ---------------------------------------------------------------- allocation
    def solve(self, wrench6) -> tuple[np.ndarray, float, float]:
        """Steps 1-2: u with A u = w if it fits, else priority-scaled; (u, k_force, k_torque)."""
        w = np.asarray(wrench6, float)
        p = self.pinv()
        u = p @ w
        if self._max_norm(u) <= self.f_max:
            return u, 1.0, 1.0
        u_f = p[:, :3] @ w[:3]
        u_t = p[:, 3:] @ w[3:]
        k_t = 1.0
        if self._max_norm(u_t) > self.f_max:          # torque alone does not fit: scale it
            k_t = self._bisect(lambda k: k * u_t)
            return k_t * u_t, 0.0, k_t
        k_f = self._bisect(lambda k: u_t + k * u_f)
        return u_t + k_f * u_f, k_f, k_t

    def _max_norm(self, u: np.ndarray) -> float:
        v = u.tolist()
        return math.sqrt(max(v[k] * v[k] + v[k + 1] * v[k + 1] + v[k + 2] * v[k + 2]
                             for k in range(0, 3 * self.n, 3)))

    def _bisect(self, fn) -> float:
        lo, hi = 0.0, 1.0
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            if self._max_norm(fn(mid)) <= self.f_max:
                lo = mid
            else:
                hi = mid
        return lo

    def _pick(self, i: int, f: float, ui: np.ndarray, ref_a: float, ref_b: float):
        """Step 3 for module i: continuous (alpha, beta) of base-frame force ui."""
        pa, pb, pc = float(ui[0]), float(ui[1]), float(ui[2])
        h = math.hypot(pa, pc)
        if h < self.lock_sin * f:            # gimbal lock: hold beta, best alpha on its circle
            b = ref_b
            a0 = math.atan2(pb, pa * math.sin(b) + pc * math.cos(b))
            return _nearest(a0, ref_a), b
        a0 = math.asin(max(-1.0, min(1.0, pb / f)))
        b0 = math.atan2(pa, pc)
        if self.ranges_a is None and self.ranges_b is None:     # continuous servos: fast path
            a1, b1 = _nearest(a0, ref_a), _nearest(b0, ref_b)
            a2, b2 = _nearest(math.pi - a0, ref_a), _nearest(b0 + math.pi, ref_b)
            if abs(a2 - ref_a) + abs(b2 - ref_b) < abs(a1 - ref_a) + abs(b1 - ref_b):
                return a2, b2
            return a1, b1
        best = None
        for a, b in ((a0, b0), (math.pi - a0, b0 + math.pi)):
            a, ok_a = self._fit(a, ref_a, self.ranges_a)
            b, ok_b = self._fit(b, ref_b, self.ranges_b)
            cost = abs(a - ref_a) + abs(b - ref_b) + (0.0 if ok_a and ok_b else 100.0)
            if best is None or cost < best[0]:
                best = (cost, a, b)
        if best[0] >= 100.0:
            self._clamped = True         # no in-range solution: the wrench is not met
        return best[1], best[2]

    @staticmethod
    def _fit(a: float, ref: float, rng) -> tuple[float, bool]:
        """The equivalent of a (mod 2 pi) nearest ref inside the range; (clamped, False) if
        no equivalent is inside."""
        a = _nearest(a, ref)
        if rng is None:
            return a, True
        inside = [a + k * TWO_PI for k in (-2, -1, 0, 1, 2) if rng[0] <= a + k * TWO_PI <= rng[1]]
        if inside:
            return min(inside, key=lambda x: abs(x - ref)), True
        return min(rng[1], max(rng[0], a)), False

    def _angles_for_direction(self, d_frd: np.ndarray) -> list[tuple[float, float]]:
        out = []
        for i in range(self.n):
            ui = self.base[i].T @ d_frd
            out.append(self._pick(i, 1.0, ui, 0.0, 0.0))
        return out

    def allocate(self, wrench: Wrench, est: Estimate, armed: bool) -> ActuatorCommand:
        if not armed:
            return self.idle(wrench.time_s, armed)
        u, k_f, k_t = self.solve(wrench.force_frd_n + wrench.torque_frd_nm)
        ul = u.tolist()
        self._clamped = False
        failed = self.failed
        w_cmd = [0.0] * self.n
        f_out = [0.0] * self.n
        am, bm = self.alpha_meas, self.beta_meas
        t = wrench.time_s
        dt = 0.0 if self._last_t is None else t - self._last_t
        self._last_t = t
        k_rate = dt / (dt + RATE_FILTER_S) if 0.0 < dt < 0.1 else 0.0
        lead_a, lead_b = self.lead_s if self.use_lead else (0.0, 0.0)
        for i in range(self.n):
            ui = ul[3 * i:3 * i + 3]
            f = math.sqrt(ui[0] * ui[0] + ui[1] * ui[1] + ui[2] * ui[2])
            ref_a = am[i] if am is not None else self.alpha_tgt[i]
            ref_b = bm[i] if bm is not None else self.beta_tgt[i]
            if i in failed or f < 1e-6:
                a, b = self.alpha_tgt[i], self.beta_tgt[i]
                if i in failed:
                    f = 0.0
            else:
                a, b = self._pick(i, f, ui, ref_a, ref_b)
            if k_rate > 0.0:                  # target rates, within the servos' slew limits
                ra, rb = self.max_rate
                self._rate_a[i] = max(-ra, min(ra, self._rate_a[i] + k_rate * (
                    (a - self.alpha_tgt[i]) / dt - self._rate_a[i])))
                self._rate_b[i] = max(-rb, min(rb, self._rate_b[i] + k_rate * (
                    (b - self.beta_tgt[i]) / dt - self._rate_b[i])))
            self.alpha_tgt[i], self.beta_tgt[i] = a, b
            # servo lag compensation: a first-order servo of time constant T follows
            # target + T * target' with no steady lag on a ramp
            self.alpha_cmd[i] = a + lead_a * self._rate_a[i]
            self.beta_cmd[i] = b + lead_b * self._rate_b[i]
            if self.project and am is not None and f > 0.0:
                ca = math.cos(am[i])
                g = (ca * math.sin(bm[i]), math.sin(am[i]), ca * math.cos(bm[i]))
                along = ui[0] * g[0] + ui[1] * g[1] + ui[2] * g[2]
                if along < ALIGNED_COS * f:
                    self._clamped = True      # a servo is still slewing: wrench not met
                f = max(0.0, along)
            f_out[i] = f
            if i in failed:
                w_cmd[i] = self.w_arm
            else:
                w_cmd[i] = min(self.w_max, max(self.w_min, math.sqrt(f / self.k1)))
        self.last_w_cmd = w_cmd
        self.last_f = f_out
        sat = k_f < 0.999 or k_t < 0.999 or self._clamped
        return ActuatorCommand(time_s=wrench.time_s, rotor_speed_rad_s=tuple(w_cmd),
                               pwm_us=self._pwm(w_cmd), saturated=sat,
                               wrench_achieved=(k_f, k_f, k_f, k_t, k_t, k_t))

    def _pwm(self, w_cmd) -> tuple[float, ...]:
        tm = self.tm
        pwm = [0.0] * self.channels
        for i in range(self.n):
            pwm[tm.motor_channels[i]] = throttle_to_pwm(w_cmd[i] / self.w_max) if w_cmd[i] > 0 \
                else 1000.0
            pwm[tm.alpha_channels[i]] = angle_to_pwm(self.alpha_cmd[i])
            pwm[tm.beta_channels[i]] = angle_to_pwm(self.beta_cmd[i])
        return tuple(pwm)

    def idle(self, time_s: float, armed: bool) -> ActuatorCommand:
        """Disarmed: motors off, servos centred. Armed on the ground: spin-arm speed, thrust axes
        vertical (ready for take-off)."""
        if armed:
            for i, (a, b) in enumerate(self._level_angles):
                ref_a = self.alpha_meas[i] if self.alpha_meas is not None else self.alpha_cmd[i]
                ref_b = self.beta_meas[i] if self.beta_meas is not None else self.beta_cmd[i]
                self.alpha_cmd[i], self.beta_cmd[i] = _nearest(a, ref_a), _nearest(b, ref_b)
            w = [self.w_arm] * self.n
        else:
            self.alpha_cmd = [0.0] * self.n
            self.beta_cmd = [0.0] * self.n
            w = [0.0] * self.n
        self.alpha_tgt, self.beta_tgt = list(self.alpha_cmd), list(self.beta_cmd)
        self._rate_a = [0.0] * self.n
        self._rate_b = [0.0] * self.n
        self._last_t = None
        self.last_w_cmd = w
        return ActuatorCommand(time_s=time_s, rotor_speed_rad_s=tuple(w), pwm_us=self._pwm(w))

    # ---------------------------------------------------------------- checks (tests, logs)
    def forward(self, f, alpha, beta) -> np.ndarray:
        """Body wrench of module thrusts f at tilt (alpha, beta) through the full A (eq. 18)."""
        u = np.concatenate([f[i] * tilt_direction(alpha[i], beta[i]) for i in range(self.n)])
        return self.A @ u
