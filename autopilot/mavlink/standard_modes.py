"""Standard modes (MAVLink's mode-discovery protocol): AVAILABLE_MODES, CURRENT_MODE and
MAV_CMD_DO_SET_STANDARD_MODE, from the vehicle type's mode table (commander/mode_table.py).

QGroundControl asks for AVAILABLE_MODES during connect (MAVLINK_COMPAT §1.2, §4.8); each
implemented mode is listed once, in the table's order, with its `custom_mode`, the standard mode
it is (if any) and the table's upper-case name.
"""
from __future__ import annotations

from autopilot.commander.mode_table import ModeTable
from autopilot.mavlink.dialect import mavlink as M


def _properties(entry) -> int:
    p = 0
    if entry.advanced:
        p |= M.MAV_MODE_PROPERTY_ADVANCED
    if not entry.user_selectable:
        p |= M.MAV_MODE_PROPERTY_NOT_USER_SELECTABLE
    return p


def available_modes(table: ModeTable, index: int) -> list:
    """AVAILABLE_MODES for mode `index` (1-based), or all of them for index 0; [] if out of range."""
    modes = table.entries
    n = len(modes)
    picks = range(1, n + 1) if index == 0 else ([index] if 1 <= index <= n else [])
    out = []
    for i in picks:
        e = modes[i - 1]
        out.append(M.MAVLink_available_modes_message(n, i, int(e.standard), e.number,
                                                     _properties(e), e.name.encode()))
    return out


def current_mode(table: ModeTable, custom_mode: int, intended: int | None = None):
    return M.MAVLink_current_mode_message(table.standard_of(int(custom_mode)), int(custom_mode),
                                          int(custom_mode if intended is None else intended))
