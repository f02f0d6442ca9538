"""7th-order (septic) reference profiles with analytic derivatives (notes 1.6).

The law needs x_d in C^3 with bounded snap (omega_d_dot and u_d_ddot use x_d''''), and r_d, y_d in
C^2 with bounded jerk; a quintic's jerk jumps at both ends (torque spikes). A septic matches
position, velocity, acceleration and jerk at both ends: from rest to rest it is
s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7 (tau = t/T); started from a moving reference
(a new target mid-move) it keeps the reference C^3.
"""
from __future__ import annotations

import numpy as np

# coefficients c4..c7 of p(tau) = sum c_k tau^k from the end residuals at tau = 1:
# rows: p(1), p'(1), p''(1), p'''(1) of tau^4..tau^7
_END = np.array([[1.0, 1.0, 1.0, 1.0],
                 [4.0, 5.0, 6.0, 7.0],
                 [12.0, 20.0, 30.0, 42.0],
                 [24.0, 60.0, 120.0, 210.0]])
_END_INV = np.linalg.inv(_END)
# d^k/dtau^k tau^j = j!/(j-k)! tau^(j-k): the falling factorials, (5, 8)
_FALLING = np.array([[float(np.prod(np.arange(j - k + 1, j + 1))) if j >= k else 0.0
                      for j in range(8)] for k in range(5)])


class SepticProfile:
    """An n-dimensional move from a state (p, v, a, j) at t0 to rest at p_f at t0 + T.
    `eval(t)` returns an array (5, n): position and its derivatives 1..4. T <= 0: a raw step."""

    def __init__(self, t0: float, p0, p_f, T: float, v0=None, a0=None, j0=None):
        p0 = np.atleast_1d(np.asarray(p0, float))
        self.n = p0.size
        self.t0 = float(t0)
        self.T = float(T)
        self.p_f = np.atleast_1d(np.asarray(p_f, float)).copy()
        z = np.zeros(self.n)
        v0 = z if v0 is None else np.atleast_1d(np.asarray(v0, float))
        a0 = z if a0 is None else np.atleast_1d(np.asarray(a0, float))
        j0 = z if j0 is None else np.atleast_1d(np.asarray(j0, float))
        self.c = np.zeros((8, self.n))
        if self.T > 0.0:
            T = self.T
            self.c[0] = p0
            self.c[1] = v0 * T
            self.c[2] = a0 * T * T / 2.0
            self.c[3] = j0 * T ** 3 / 6.0
            low = self.c[0:4]
            res = np.stack([self.p_f - low.sum(axis=0),
                            -(low[1] + 2 * low[2] + 3 * low[3]),
                            -(2 * low[2] + 6 * low[3]),
                            -(6 * low[3])])
            self.c[4:8] = _END_INV @ res
        self._final = None
        self._last_t = None
        self._last = None

    def done(self, t: float) -> bool:
        return t >= self.t0 + self.T

    def eval(self, t: float) -> np.ndarray:
        """(5, n): position and derivatives 1..4 at t (the last result is cached: read-only)."""
        if t == self._last_t:
            return self._last
        out = self._eval(t)
        self._last_t, self._last = t, out
        return out

    def _eval(self, t: float) -> np.ndarray:
        if self.T <= 0.0 or t >= self.t0 + self.T:
            if self._final is None:
                self._final = np.zeros((5, self.n))
                self._final[0] = self.p_f
            return self._final
        tau = max(0.0, (t - self.t0) / self.T)
        pw = [1.0, tau, tau * tau]
        for _ in range(5):
            pw.append(pw[-1] * tau)
        iT = 1.0 / self.T
        rows = []
        sc = 1.0
        for k in range(5):
            rows.append([0.0] * k + [pw[j - k] * sc for j in range(k, 8)])
            sc *= iT
        return (_FALLING * np.array(rows)) @ self.c


def rest_to_rest(t: float, T: float) -> float:
    """s(t/T) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7, clamped to [0, 1]."""
    tau = min(1.0, max(0.0, t / T))
    return tau ** 4 * (35.0 - 84.0 * tau + 70.0 * tau ** 2 - 20.0 * tau ** 3)
