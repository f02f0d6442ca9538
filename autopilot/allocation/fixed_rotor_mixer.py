"""Mixer for fixed-rotor multirotors: the inverse of OS4 eq. 6, from geometry, with saturation
handling that keeps attitude authority.

OS4 eq. 6 maps squared rotor speeds to (U1 thrust, U2, U3, U4); here the same map is built from
the airframe geometry (`Airframe.effectiveness_matrix`, rows Fz, tau_x, tau_y, tau_z), so "+"
and X quads (and hexa/octo later) share one code path: W^2 = pinv(B) [Fz, tau]. For a quad B is
square and pinv(B) = inv(B), which is eq. 6 solved for the W_i^2.

Saturation priority (as ArduCopter's mixer): roll/pitch first, then yaw, then collective thrust.
Roll/pitch are scaled only if their spread alone exceeds the available W^2 range; yaw is then
scaled to what fits; the collective is shifted to the nearest value that fits. The achieved
fraction of each axis is reported back for anti-windup.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.allocation.base import Allocator
from autopilot.types import ActuatorCommand, Estimate, Wrench
from sitl.airframe import Airframe
from sitl.jsonlink import throttle_to_pwm


class FixedRotorMixer(Allocator):
    def __init__(self, airframe: Airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10):
        b = airframe.effectiveness_matrix()[[2, 3, 4, 5], :]     # Fz, tx, ty, tz
        self.matrix = b
        inv = np.linalg.pinv(b)
        self.n = airframe.n_rotors
        # columns of the inverse as plain float lists (hot path without numpy)
        self._c_t = [float(v) for v in -inv[:, 0]]                # per unit of thrust (N, up)
        self._c_x = [float(v) for v in inv[:, 1]]
        self._c_y = [float(v) for v in inv[:, 2]]
        self._c_z = [float(v) for v in inv[:, 3]]
        self.w_max = airframe.rotor.max_speed_rad_s
        self.set_limits(spin_min, spin_max, spin_arm)
        self._idx = range(self.n)

    def set_limits(self, spin_min: float, spin_max: float, spin_arm: float) -> None:
        """Throttle limits as fractions of max rotor speed (MOT_SPIN_MIN/MAX/ARM)."""
        self.w2_lo = (spin_min * self.w_max) ** 2
        self.w2_hi = (spin_max * self.w_max) ** 2
        self.w_arm = spin_arm * self.w_max

    def mix(self, thrust_n: float, tx: float, ty: float, tz: float):
        """Squared speeds with the priority scheme; returns (w2 list, (kT, kRP, kY))."""
        n, lo, hi = self._idx, self.w2_lo, self.w2_hi
        ct, cx, cy, cz = self._c_t, self._c_x, self._c_y, self._c_z
        w2 = [thrust_n * ct[i] + tx * cx[i] + ty * cy[i] + tz * cz[i] for i in n]
        if min(w2) >= lo and max(w2) <= hi:          # the usual case: nothing saturates
            return w2, (1.0, 1.0, 1.0)
        rp = [self._c_x[i] * tx + self._c_y[i] * ty for i in n]
        yw = [self._c_z[i] * tz for i in n]
        avail = hi - lo
        k_rp = 1.0
        span = max(rp) - min(rp)
        if span > avail:
            k_rp = avail / span
            rp = [v * k_rp for v in rp]
        k_y = 1.0
        x = [rp[i] + yw[i] for i in n]
        if self._spread(x) > avail:
            a, b = 0.0, 1.0                      # bisection on the yaw scale that fits
            for _ in range(12):
                m = 0.5 * (a + b)
                if self._spread([rp[i] + m * yw[i] for i in n]) > avail:
                    b = m
                else:
                    a = m
            k_y = a
            x = [rp[i] + k_y * yw[i] for i in n]
        # collective: t * c_t[i] added; find admissible t interval, clip the demand into it
        t_lo, t_hi = -math.inf, math.inf
        for i in n:
            c = self._c_t[i]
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
        w2 = [min(hi, max(lo, x[i] + t * self._c_t[i])) for i in n]
        return w2, (k_t, k_rp, k_y)

    def _spread(self, x) -> float:
        """Range of W^2 that per-rotor offsets x need once the collective is free."""
        ct = self._c_t
        # for a uniform c_t (all fixed-rotor symmetric frames) this is max(x) - min(x)
        return max(x) - min(x) if max(ct) - min(ct) < 1e-12 * max(ct) else \
            max(x[i] / ct[i] for i in self._idx) * max(ct) - min(x[i] / ct[i] for i in self._idx) * max(ct)

    def allocate(self, wrench: Wrench, est: Estimate, armed: bool) -> ActuatorCommand:
        if not armed:
            return self.idle(wrench.time_s, armed)
        thrust = -wrench.force_frd_n[2]
        tx, ty, tz = wrench.torque_frd_nm
        w2, (k_t, k_rp, k_y) = self.mix(thrust, tx, ty, tz)
        w = tuple(math.sqrt(v) for v in w2)
        pwm = tuple(throttle_to_pwm(v / self.w_max) for v in w)
        sat = k_rp < 0.999 or k_y < 0.999 or abs(k_t - 1.0) > 1e-3
        return ActuatorCommand(time_s=wrench.time_s, rotor_speed_rad_s=w, pwm_us=pwm,
                               saturated=sat, wrench_achieved=(1.0, 1.0, k_t, k_rp, k_rp, k_y))

    def idle(self, time_s: float, armed: bool) -> ActuatorCommand:
        w = self.w_arm if armed else 0.0
        pwm = throttle_to_pwm(w / self.w_max) if armed else 1000.0
        return ActuatorCommand(time_s=time_s, rotor_speed_rad_s=(w,) * self.n,
                               pwm_us=(pwm,) * self.n)

    def forward(self, w2) -> np.ndarray:
        """(thrust up, tx, ty, tz) produced by squared speeds (for tests: B W^2)."""
        out = self.matrix @ np.asarray(w2, float)
        out[0] = -out[0]
        return out
