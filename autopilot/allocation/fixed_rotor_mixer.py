"""`fixed_rotor_mixer`: the effectiveness allocator on an airframe of fixed rotors only (the
inverse of OS4 eq. 6, from geometry, with ArduCopter's saturation priorities; see
`autopilot/allocation/effectiveness.py`). Kept as a name for airframe files and tests."""
from __future__ import annotations

import numpy as np

from autopilot.allocation.effectiveness import EffectivenessAllocator
from sitl.airframe import Airframe


class FixedRotorMixer(EffectivenessAllocator):
    def __init__(self, airframe: Airframe, spin_min: float = 0.15, spin_max: float = 1.0,
                 spin_arm: float = 0.10):
        super().__init__(airframe, spin_min, spin_max, spin_arm)
        if not self.box:
            raise ValueError(f"airframe {airframe.name}: not a flat fixed-rotor multirotor")
        self.matrix = self.B[[2, 3, 4, 5], :]              # Fz, tx, ty, tz
        self.w_max = self.rotor_max_speed[0]

    def forward(self, w2) -> np.ndarray:
        """(thrust up, tx, ty, tz) produced by squared speeds (for tests: B W^2)."""
        out = self.matrix @ np.asarray(w2, float)
        out[0] = -out[0]
        return out
