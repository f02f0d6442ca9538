"""Mission items as stored and executed: one frozen dataclass per MISSION_ITEM(_INT).

The wire form (MISSION_ITEM_INT: x/y as degE7 integers for global frames) is kept as received,
so a download returns exactly what was uploaded (QGroundControl compares). `lat_deg`/`lon_deg`
convert for the executor. Parameters may be NaN ("use the default"), as MAVSDK and PX4 send.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum


class MissionType(IntEnum):
    MISSION = 0
    FENCE = 1
    RALLY = 2


# MAV_FRAME values used by missions
FRAME_GLOBAL = 0
FRAME_LOCAL_NED = 1
FRAME_MISSION = 2
FRAME_GLOBAL_RELATIVE_ALT = 3
FRAME_LOCAL_ENU = 4
FRAME_GLOBAL_INT = 5
FRAME_GLOBAL_RELATIVE_ALT_INT = 6
FRAME_GLOBAL_TERRAIN_ALT = 10
FRAME_GLOBAL_TERRAIN_ALT_INT = 11
GLOBAL_FRAMES = {FRAME_GLOBAL, FRAME_GLOBAL_INT}
RELATIVE_FRAMES = {FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT,
                   FRAME_GLOBAL_TERRAIN_ALT, FRAME_GLOBAL_TERRAIN_ALT_INT}   # terrain: as relative
POSITION_FRAMES = GLOBAL_FRAMES | RELATIVE_FRAMES
SUPPORTED_FRAMES = POSITION_FRAMES | {FRAME_MISSION}


@dataclass(frozen=True, slots=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int            # latitude degE7 for global frames (MISSION_ITEM_INT.x)
    y: int            # longitude degE7
    z: float          # altitude [m] in the frame's reference
    mission_type: int = 0

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    @property
    def has_position(self) -> bool:
        return self.frame in POSITION_FRAMES and not (self.x == 0 and self.y == 0)

    def param(self, i: int, default: float) -> float:
        """param1..4 with NaN meaning `default`."""
        v = (self.param1, self.param2, self.param3, self.param4)[i - 1]
        return default if not math.isfinite(v) else v

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__slots__}

    @staticmethod
    def from_dict(d: dict) -> "MissionItem":
        return MissionItem(**{k: d[k] for k in MissionItem.__slots__})


def mission_id(items) -> int:
    """A 32-bit id that changes when the plan's content changes (MISSION_ACK/COUNT opaque_id)."""
    import zlib
    h = 0
    for it in items:
        h = zlib.crc32(repr(tuple(it.to_dict().values())).encode(), h)
    return h or 1 if items else 0
