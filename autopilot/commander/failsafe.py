"""Failsafes ArduPilot users expect, as decisions (the commander carries them out).

- GCS heartbeat loss (FS_GCS_ENABLE, FS_GCS_TIMEOUT): armed and flying, a ground station was
  heard at least once, and none for FS_GCS_TIMEOUT seconds of WALL-CLOCK time (a ground
  station's traffic does not speed up with --speedup). 1/2/3/6 -> RTL, 4/5 -> LAND.
- Battery (BATT_LOW_VOLT/BATT_CRT_VOLT for 10 s, or BATT_LOW_MAH/BATT_CRT_MAH remaining):
  BATT_FS_LOW_ACT / BATT_FS_CRT_ACT: 0 warn only, 1 LAND, 2/3/6 RTL, 4/7 LAND, 5 terminate.
  Each level triggers once; critical overrides low.
- Geofence (FENCE_ENABLE, FENCE_ACTION): 0 report only, 1/3 RTL, 2/4/5 LAND (4 BRAKE first).
  Re-arms once the vehicle is back inside.
Every decision names its reason; RTL degrades to LAND when RTL is impossible (no home).
"""
from __future__ import annotations

from dataclasses import dataclass

RTL, LAND, TERMINATE, WARN, BRAKE_LAND = "RTL", "LAND", "TERMINATE", "WARN", "BRAKE_LAND"
BATT_LOW_TIMER_S = 10.0   # ArduPilot BATT_LOW_TIMER default


def gcs_action(v: int) -> str | None:
    return {1: RTL, 2: RTL, 3: RTL, 4: LAND, 5: LAND, 6: RTL}.get(int(v))


def batt_action(v: int) -> str:
    return {0: WARN, 1: LAND, 2: RTL, 3: RTL, 4: LAND, 5: TERMINATE, 6: RTL, 7: LAND}.get(int(v), WARN)


def fence_action(v: int) -> str:
    return {0: WARN, 1: RTL, 2: LAND, 3: RTL, 4: BRAKE_LAND, 5: RTL}.get(int(v), RTL)


@dataclass
class FailsafeState:
    gcs_lost: bool = False
    batt_level: int = 0                  # 0 ok, 1 low, 2 critical (latched)
    low_since: float | None = None       # sim time the voltage first read low
    crit_since: float | None = None
    fence_breach: int = 0                # current breach type (geofence.BREACH_*)
    fence_breach_count: int = 0
    fence_breach_time_s: float = 0.0
    fence_latched: bool = False          # action taken for this breach episode

    def gcs_check(self, enabled: int, timeout_s: float, last_hb_wall: float | None,
                  now_wall: float, flying: bool) -> tuple[str | None, str]:
        """(action or None, message) on a change of the GCS link state."""
        if last_hb_wall is None or not enabled:
            self.gcs_lost = False
            return None, ""
        lost = now_wall - last_hb_wall > timeout_s
        if lost and not self.gcs_lost:
            self.gcs_lost = True
            if flying:
                return gcs_action(enabled), "GCS Failsafe"
            return None, "GCS Failsafe (on the ground: no action)"
        if not lost and self.gcs_lost:
            self.gcs_lost = False
            return None, "GCS Failsafe Cleared"
        return None, ""

    def battery_check(self, t: float, voltage: float, remaining_mah: float, low_v: float,
                      crit_v: float, low_mah: float, crit_mah: float) -> int:
        """New battery level (1 low, 2 critical) when it rises, else 0."""
        def timed(cond: bool, since: float | None) -> tuple[bool, float | None]:
            if not cond:
                return False, None
            since = t if since is None else since
            return t - since >= BATT_LOW_TIMER_S, since
        crit_v_hit, self.crit_since = timed(crit_v > 0 and 0 < voltage < crit_v, self.crit_since)
        low_v_hit, self.low_since = timed(low_v > 0 and 0 < voltage < low_v, self.low_since)
        level = 0
        if crit_v_hit or (crit_mah > 0 and remaining_mah < crit_mah):
            level = 2
        elif low_v_hit or (low_mah > 0 and remaining_mah < low_mah):
            level = 1
        if level > self.batt_level:
            self.batt_level = level
            return level
        return 0
