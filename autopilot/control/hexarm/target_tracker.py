"""The CoM / yaw reference of the hexarm law from the commander's setpoints: target steps get the
7th-order profile, moving targets are tracked directly.

The reference is x_ref(t) = g(t) + e(t): g is the target trajectory of the last setpoint sample,
g(t) = p + v (t - t_s) + a (t - t_s)^2 / 2 (derivatives v + a (t - t_s), a, 0, 0), e a septic
residual (`SepticProfile`) from the reference-minus-target state at the last jump to rest at 0
after ARM_MOVE_T. A jump restarts e from the current reference state (position..jerk
continuous), so
- a target without feed-forward (v = a = 0) that moves is a step: e is the septic of a
  rest-to-rest move from the current reference to it (the seed's references, notes 1.6);
- a sample with feed-forward (the commander's shaper, a position+velocity stream) or a
  velocity-driven axis (use_position False: LAND, GUIDED velocity targets) is a trajectory:
  its samples replace g without touching e as long as they agree with the previous sample's
  extrapolation to within JUMP_POS_M in position and JUMP_VEL_M_S in velocity; a bigger
  disagreement (a new goal, a velocity step such as LAND's start) is a jump blended in over
  ARM_MOVE_T.
A velocity-driven axis's target position is its own extrapolation (the commanded velocity
integrated from where the reference was, shifted at a jump by (v_ref - v) T/2, where a septic
velocity blend from v_ref to v over T would put it, so the blend does not overshoot the
commanded velocity to catch up), never the estimate: no creep, no re-plan per step.
"""
from __future__ import annotations

import numpy as np

from autopilot.control.hexarm.reference import SepticProfile

JUMP_POS_M = 0.01        # a trajectory sample this far from the last one's extrapolation: a jump
JUMP_VEL_M_S = 0.05      # (m/s, or rad/s for the yaw) a velocity step bigger than this: a jump


class TargetTracker:
    """n-dimensional reference: `reset`, `update` with each setpoint sample, `eval` (5, n)."""

    def __init__(self, n: int):
        self.n = n
        self.t_s = 0.0
        self.p = np.zeros(n)
        self.v = np.zeros(n)
        self.a = np.zeros(n)
        self.res = SepticProfile(0.0, self.p, self.p, 0.0)
        self.jumps = 0                          # number of residual restarts (tests, telemetry)
        self._out_t = None
        self._out = None

    def reset(self, t: float, p) -> None:
        """Reference and target at rest at p."""
        self.t_s = float(t)
        self.p = np.array(p, float).reshape(self.n)
        self.v = np.zeros(self.n)
        self.a = np.zeros(self.n)
        self.res = SepticProfile(t, np.zeros(self.n), np.zeros(self.n), 0.0)
        self._out_t = None

    def target_at(self, t: float):
        """(p, v) of the target trajectory extrapolated to t."""
        h = t - self.t_s
        return self.p + self.v * h + 0.5 * self.a * h * h, self.v + self.a * h

    def eval(self, t: float) -> np.ndarray:
        """(5, n): the reference and its derivatives 1..4 at t (read-only, cached)."""
        if t == self._out_t:
            return self._out
        h = t - self.t_s
        out = self.res.eval(t).copy()
        out[0] += self.p + self.v * h + 0.5 * self.a * h * h
        out[1] += self.v + self.a * h
        out[2] += self.a
        self._out_t, self._out = t, out
        return out

    def restart(self, t: float, ref_jet, T: float) -> None:
        """Blend from the reference state ref_jet (rows p, v, a, j) to the target over T."""
        ref_jet = np.asarray(ref_jet, float)
        h = t - self.t_s
        g0 = self.p + self.v * h + 0.5 * self.a * h * h
        g1 = self.v + self.a * h
        self.res = SepticProfile(t, ref_jet[0] - g0, np.zeros(self.n), T, ref_jet[1] - g1,
                                 ref_jet[2] - self.a, ref_jet[3])
        self.jumps += 1
        self._out_t = None

    def update(self, t: float, p, v, a, use_pos, T: float) -> bool:
        """A setpoint sample at t: position p (ignored on axes where use_pos is False),
        velocity v and acceleration a feed-forward. Returns True if it was a jump."""
        p = np.asarray(p, float)
        v = np.asarray(v, float)
        a = np.asarray(a, float)
        use_pos = np.asarray(use_pos, bool)
        p_ex, v_ex = self.target_at(t)
        p_new = np.where(use_pos, p, p_ex)
        moving = (~use_pos) | (v != 0.0) | (a != 0.0)
        dp = np.abs(p_new - p_ex)
        dv = np.abs(v - v_ex)
        jump = bool(np.any(np.where(moving, dp > JUMP_POS_M, dp > 1e-9))
                    or np.any(dv > JUMP_VEL_M_S))
        if not jump and not np.any(dp > 0.0) and not np.any(dv > 0.0) \
                and np.array_equal(a, self.a):
            return False                       # the same trajectory: nothing to do
        ref = self.eval(t) if jump else None
        if jump:   # a velocity axis's target starts where a velocity blend over T would put it
            p_new = np.where(use_pos, p_new, p_new + (ref[1] - v) * (0.5 * T))
        self.t_s = float(t)
        self.p, self.v, self.a = p_new, v.copy(), a.copy()
        self._out_t = None
        if jump:
            self.restart(t, ref[0:4], T)
        return jump
