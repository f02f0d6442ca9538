"""The flight battery (simbridge/sensors/battery.py models it).

    battery: {cells: 3, capacity_mah: 1300, cell_full_v: 4.2, cell_empty_v: 3.3,
              internal_resistance_ohm: 0.05, avionics_current_a: 0.3, motor_efficiency: 0.6}
"""
from __future__ import annotations

from dataclasses import dataclass

from sitl.components.registry import component
from sitl.components.source import Section


@dataclass(frozen=True)
class BatteryModel:
    cells: int
    capacity_mah: float
    cell_full_v: float
    cell_empty_v: float
    internal_resistance_ohm: float
    avionics_current_a: float
    motor_efficiency: float


@component("battery")
def parse_battery(top: Section, parsed: dict) -> BatteryModel:
    b = top.section("battery")
    out = BatteryModel(
        cells=b.integer("cells", 3, 1, 24), capacity_mah=b.num("capacity_mah", 2200, positive=True),
        cell_full_v=b.num("cell_full_v", 4.2, positive=True),
        cell_empty_v=b.num("cell_empty_v", 3.3, positive=True),
        internal_resistance_ohm=b.num("internal_resistance_ohm", 0.05, nonneg=True),
        avionics_current_a=b.num("avionics_current_a", 0.3, nonneg=True),
        motor_efficiency=b.num("motor_efficiency", 0.6, positive=True))
    b.done()
    return out
