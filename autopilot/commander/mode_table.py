"""A vehicle type's mode table: which flight modes exist, their numbers and their properties.

One table per vehicle type (ArduPilot's firmwares differ in their `Mode::Number` enums:
ArduCopter's STABILIZE is 0 and LAND 9, ArduPlane's MANUAL is 0 and QLAND 20). Everything that
names a mode number reads it here: the commander (which class flies a mode, which modes arm,
which need a position, where a failsafe or a MAV_CMD_NAV_* goes) and the MAVLink layer
(HEARTBEAT, CURRENT_MODE, AVAILABLE_MODES, DO_SET_MODE / SET_MODE, MISSION_CURRENT).
The tables themselves are in autopilot/commander/vehicles/ (one module per vehicle type).
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields
from enum import IntEnum
from typing import Mapping


class StandardMode(IntEnum):
    """MAV_STANDARD_MODE values (common.xml), the vehicle-independent mode names."""
    NON_STANDARD = 0
    POSITION_HOLD = 1
    ORBIT = 2
    CRUISE = 3
    ALTITUDE_HOLD = 4
    SAFE_RECOVERY = 5
    MISSION = 6
    LAND = 7
    TAKEOFF = 8


@dataclass(frozen=True, slots=True)
class ModeEntry:
    """One implemented mode of a table. `behaviour` is the Mode class that flies it
    (autopilot/commander/modes/); the same class may serve several tables under other numbers."""
    number: int                       # custom_mode on the wire
    name: str                         # the firmware's upper-case name
    behaviour: type
    armable: bool = False
    needs_position: bool = False      # refused (and not armable) without a position estimate
    standard: StandardMode = StandardMode.NON_STANDARD
    advanced: bool = False            # AVAILABLE_MODES property ADVANCED
    user_selectable: bool = True      # AVAILABLE_MODES property NOT_USER_SELECTABLE when False
    # HEARTBEAT base_mode flags in this mode (MAV_MODE_FLAG_*_ENABLED)
    manual_input: bool = True
    stabilize: bool = True
    guided: bool = False              # position control active
    manual_throttle: bool = False     # the throttle stick is collective thrust (pre-arm check)


@dataclass(frozen=True, slots=True)
class ModeRoles:
    """The mode each vehicle-independent request switches to."""
    boot: int                         # the mode at start-up
    guided: int                       # GCS targets, take-off, DO_REPOSITION
    auto: int                         # the stored mission (MISSION_START)
    rtl: int                          # NAV_RETURN_TO_LAUNCH, RTL failsafes
    land: int                         # NAV_LAND, LAND failsafes
    loiter: int                       # NAV_LOITER_UNLIM, AUTO without a plan
    alt_hold: int                     # EKF failsafe FS_EKF_ACTION = 2


def astuple_named(roles: ModeRoles) -> list[tuple[str, int]]:
    return [(f.name, getattr(roles, f.name)) for f in fields(roles)]


@dataclass(frozen=True)
class ModeTable:
    vehicle: str                      # the airframe's `vehicle:` key that selects this table
    autopilot: int                    # MAV_AUTOPILOT in HEARTBEAT
    firmware_version: tuple[int, int, int]    # AUTOPILOT_VERSION.flight_sw_version
    entries: tuple[ModeEntry, ...]    # in AVAILABLE_MODES order
    roles: ModeRoles
    known: Mapping[int, str] = field(default_factory=dict)   # every number the firmware has
    _by_number: dict = field(init=False, repr=False, compare=False)
    _by_standard: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        by_number = {e.number: e for e in self.entries}
        if len(by_number) != len(self.entries):
            raise ValueError(f"mode table {self.vehicle}: duplicate mode numbers")
        for role, n in astuple_named(self.roles):
            if n not in by_number:
                raise ValueError(f"mode table {self.vehicle}: role {role} -> {n} not a mode")
        std = {}
        for e in self.entries:
            if e.standard != StandardMode.NON_STANDARD:
                std.setdefault(int(e.standard), e.number)
        object.__setattr__(self, "_by_number", by_number)
        object.__setattr__(self, "_by_standard", std)

    def entry(self, number: int) -> ModeEntry | None:
        return self._by_number.get(number)

    def name(self, number: int) -> str:
        e = self._by_number.get(number)
        if e is not None:
            return e.name
        return self.known.get(number, str(number))

    def is_known(self, number: int) -> bool:
        return number in self._by_number or number in self.known

    def standard_of(self, number: int) -> int:
        e = self._by_number.get(number)
        return int(e.standard) if e is not None else int(StandardMode.NON_STANDARD)

    def from_standard(self, standard: int) -> int | None:
        """The custom mode a MAV_CMD_DO_SET_STANDARD_MODE asks for (None: not offered)."""
        return self._by_standard.get(int(standard))
