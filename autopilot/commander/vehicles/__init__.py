"""Mode tables per vehicle type, selected by the airframe's `vehicle:` key (here, and only here).

A new vehicle type (the QuadPlane of the VTOL issue: ArduPlane's numbers) is one more module
with its ModeTable and one more line in TABLES.
"""
from __future__ import annotations

from autopilot.commander.mode_table import ModeTable
from autopilot.commander.vehicles.copter import COPTER_TABLE

TABLES: dict[str, ModeTable] = {t.vehicle: t for t in (COPTER_TABLE,)}


def mode_table_for(vehicle: str) -> ModeTable:
    """The mode table of a vehicle type (ValueError names the known ones)."""
    try:
        return TABLES[vehicle]
    except KeyError:
        raise ValueError(f"no mode table for vehicle {vehicle!r} (have: "
                         f"{', '.join(sorted(TABLES))})") from None
