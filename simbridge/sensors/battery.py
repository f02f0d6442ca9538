"""Battery: open-circuit voltage linear in state of charge, sag I R, consumed charge.

E(soc) = cells (cell_empty + (cell_full - cell_empty) soc), terminal V = E - I R,
I = I_avionics + P_shaft / (efficiency V) with P_shaft = sum d W^3 (rotor drag torque x speed).
The two equations give V^2 - (E - I_av R) V + R P_shaft / eff = 0; V is the larger root.
"""
from __future__ import annotations

import math

from sitl.airframe import BatteryModel


class Battery:
    def __init__(self, bm: BatteryModel):
        self.bm = bm
        self.reset()

    def reset(self) -> None:
        self.consumed_mah = 0.0
        self.voltage = self.bm.cells * self.bm.cell_full_v
        self.current = self.bm.avionics_current_a

    @property
    def soc(self) -> float:
        return max(0.0, 1.0 - self.consumed_mah / self.bm.capacity_mah)

    def update(self, shaft_power_w: float, dt: float) -> None:
        bm = self.bm
        e = bm.cells * (bm.cell_empty_v + (bm.cell_full_v - bm.cell_empty_v) * self.soc)
        r = bm.internal_resistance_ohm
        p = shaft_power_w / bm.motor_efficiency
        a = e - bm.avionics_current_a * r
        disc = a * a - 4.0 * r * p
        v = 0.5 * (a + math.sqrt(disc)) if disc > 0.0 else 0.5 * a   # past max power: collapse
        self.voltage = v
        self.current = bm.avionics_current_a + (p / v if v > 0.0 else 0.0)
        self.consumed_mah += self.current * dt / 3.6
