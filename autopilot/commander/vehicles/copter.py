"""ArduCopter's mode table (ArduCopter/mode.h `Mode::Number`): the identity a multicopter
presents, and the only place its mode numbers are written down.

HEARTBEAT base_mode as GCS_MAVLINK_Copter: STABILIZE_ENABLED | MANUAL_INPUT_ENABLED always,
GUIDED_ENABLED in the modes with position control. Standard modes as ArduCopter maps them:
LOITER = POSITION_HOLD, ALT_HOLD = ALTITUDE_HOLD, RTL = SAFE_RECOVERY, AUTO = MISSION,
LAND = LAND. Names are ArduCopter's upper-case names (AVAILABLE_MODES, pymavlink's map).
"""
from __future__ import annotations

from enum import IntEnum

from autopilot.commander.mode_table import ModeEntry, ModeRoles, ModeTable, StandardMode
from autopilot.commander.modes.auto import Auto
from autopilot.commander.modes.guided import Brake, Guided
from autopilot.commander.modes.land import Land
from autopilot.commander.modes.pilot import AltHold, Loiter, PosHold, Stabilize
from autopilot.commander.modes.rtl import Rtl

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
ARDUCOPTER_VERSION = (4, 5, 0)


class CopterMode(IntEnum):
    """ArduCopter custom_mode numbers (ArduCopter/mode.h)."""
    STABILIZE = 0
    ACRO = 1
    ALT_HOLD = 2
    AUTO = 3
    GUIDED = 4
    LOITER = 5
    RTL = 6
    CIRCLE = 7
    LAND = 9
    POSHOLD = 16
    BRAKE = 17


_M = CopterMode
_STD = StandardMode


def _e(mode: CopterMode, cls, **kw) -> ModeEntry:
    return ModeEntry(int(mode), mode.name, cls, **kw)


COPTER_TABLE = ModeTable(
    vehicle="copter",
    autopilot=MAV_AUTOPILOT_ARDUPILOTMEGA,
    firmware_version=ARDUCOPTER_VERSION,
    entries=(
        _e(_M.STABILIZE, Stabilize, armable=True, manual_throttle=True),
        _e(_M.ALT_HOLD, AltHold, armable=True, standard=_STD.ALTITUDE_HOLD),
        _e(_M.LOITER, Loiter, armable=True, needs_position=True, standard=_STD.POSITION_HOLD,
           guided=True),
        _e(_M.POSHOLD, PosHold, armable=True, needs_position=True, guided=True),
        _e(_M.GUIDED, Guided, armable=True, needs_position=True, guided=True),
        _e(_M.AUTO, Auto, needs_position=True, standard=_STD.MISSION, guided=True),
        _e(_M.RTL, Rtl, needs_position=True, standard=_STD.SAFE_RECOVERY, guided=True),
        _e(_M.LAND, Land, standard=_STD.LAND, guided=True),
        _e(_M.BRAKE, Brake, armable=True, needs_position=True, advanced=True, guided=True),
    ),
    roles=ModeRoles(boot=_M.STABILIZE, guided=_M.GUIDED, auto=_M.AUTO, rtl=_M.RTL,
                    land=_M.LAND, loiter=_M.LOITER, alt_hold=_M.ALT_HOLD),
    known={int(m): m.name for m in CopterMode},
)
