"""Standard modes (MAVLink's mode-discovery protocol): AVAILABLE_MODES, CURRENT_MODE and
MAV_CMD_DO_SET_STANDARD_MODE, for our ArduCopter mode numbers.

QGroundControl asks for AVAILABLE_MODES during connect (MAVLINK_COMPAT §1.2, §4.8); each mode is
listed once with its ArduCopter `custom_mode` and, where one exists, the standard mode it is
(ArduCopter's own mapping: LOITER = POSITION_HOLD, ALT_HOLD = ALTITUDE_HOLD, RTL = SAFE_RECOVERY,
AUTO = MISSION, LAND = LAND). Names are ArduCopter's upper-case names.
"""
from __future__ import annotations

from autopilot.mavlink.dialect import mavlink as M
from autopilot.vehicle_api import CopterMode

# (mode, standard mode, properties) in the order they are enumerated
MODES: tuple[tuple[CopterMode, int, int], ...] = (
    (CopterMode.STABILIZE, M.MAV_STANDARD_MODE_NON_STANDARD, 0),
    (CopterMode.ALT_HOLD, M.MAV_STANDARD_MODE_ALTITUDE_HOLD, 0),
    (CopterMode.LOITER, M.MAV_STANDARD_MODE_POSITION_HOLD, 0),
    (CopterMode.POSHOLD, M.MAV_STANDARD_MODE_NON_STANDARD, 0),
    (CopterMode.GUIDED, M.MAV_STANDARD_MODE_NON_STANDARD, 0),
    (CopterMode.AUTO, M.MAV_STANDARD_MODE_MISSION, 0),
    (CopterMode.RTL, M.MAV_STANDARD_MODE_SAFE_RECOVERY, 0),
    (CopterMode.LAND, M.MAV_STANDARD_MODE_LAND, 0),
    (CopterMode.BRAKE, M.MAV_STANDARD_MODE_NON_STANDARD, M.MAV_MODE_PROPERTY_ADVANCED),
)
STANDARD_TO_CUSTOM = {std: int(mode) for mode, std, _ in MODES
                      if std != M.MAV_STANDARD_MODE_NON_STANDARD}
CUSTOM_TO_STANDARD = {int(mode): std for mode, std, _ in MODES}


def available_modes(index: int) -> list:
    """AVAILABLE_MODES for mode `index` (1-based), or all of them for index 0; [] if out of range."""
    n = len(MODES)
    picks = range(1, n + 1) if index == 0 else ([index] if 1 <= index <= n else [])
    out = []
    for i in picks:
        mode, std, props = MODES[i - 1]
        out.append(M.MAVLink_available_modes_message(n, i, std, int(mode), props,
                                                     mode.name.encode()))
    return out


def current_mode(custom_mode: int, intended: int | None = None):
    return M.MAVLink_current_mode_message(CUSTOM_TO_STANDARD.get(int(custom_mode), 0),
                                          int(custom_mode),
                                          int(custom_mode if intended is None else intended))
