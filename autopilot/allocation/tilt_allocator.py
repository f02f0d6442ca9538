"""`tilt_modules`: the effectiveness allocator on 2-DOF tilting rotor modules (BioTetra, seed
000 eq. 16-24), kept as a name for airframe files and tests.

Virtual input (eq. 17): u = [u_1; ...; u_n], u_i = f_i g(alpha_i, beta_i) the force of module i in
its base frame; w = A u (eq. 18), A from geometry (`blocks.py`, constant: it does not depend on
the tilt). The seed solves u = Q^+ (M y - h) (eq. 22-24) with Q = blkdiag(R, I) A; since
blkdiag(R, I) is orthogonal, Q^+ = A^+ blkdiag(R^T, I), i.e. the same as solving A u = w for the
body wrench w the controller hands over (autopilot/control/full_pose.py). The steps (torque-first
saturation, eq. 16 recovery with continuity, servo lead, projection on the measured axis) are in
`effectiveness.py` and `hinged_rotor.py`; failures come from `rotor_monitor.py`.
"""
from __future__ import annotations

import numpy as np

from autopilot.allocation.effectiveness import EffectivenessAllocator
from sitl.airframe import Airframe
from sitl.tilt_modules import tilt_direction, tilt_modules_of


class TiltAllocator(EffectivenessAllocator):
    def __init__(self, airframe: Airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10):
        tm = tilt_modules_of(airframe)
        if tm is None:
            raise ValueError(f"airframe {airframe.name}: no tilt_modules section")
        self.tm = tm
        super().__init__(airframe, spin_min, spin_max, spin_arm)
        self.ranges_a = tm.alpha_servo.range_rad
        self.ranges_b = tm.beta_servo.range_rad

    # views of the per-module state (tests, logs)
    @property
    def A(self) -> np.ndarray:
        return self.B

    @property
    def f_max(self) -> float:
        return self.f_max_i[0]

    @property
    def w_arm(self) -> float:
        return self.w_arm_i[0]

    @property
    def alpha_tgt(self) -> list[float]:
        return [h.tgt[0] for _, h in self._hinges]

    @property
    def beta_tgt(self) -> list[float]:
        return [h.tgt[1] for _, h in self._hinges]

    @property
    def alpha_cmd(self) -> list[float]:
        return [h.cmd[0] for _, h in self._hinges]

    @property
    def beta_cmd(self) -> list[float]:
        return [h.cmd[1] for _, h in self._hinges]

    @property
    def _level_angles(self) -> list[tuple[float, float]]:
        return [tuple(h.level) for _, h in self._hinges]

    def forward(self, f, alpha, beta) -> np.ndarray:
        """Body wrench of module thrusts f at tilt (alpha, beta) through the full A (eq. 18)."""
        u = np.concatenate([f[i] * tilt_direction(alpha[i], beta[i]) for i in range(self.n)])
        return self.A @ u
