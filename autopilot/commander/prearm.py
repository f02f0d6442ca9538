"""Pre-arm checks, reported ArduPilot-style ("PreArm: ...")."""
from __future__ import annotations

from autopilot.commander.mode_table import ModeEntry


def prearm_failures(*, checks_enabled: bool, mode: ModeEntry, est_health: dict[str, bool],
                    have_gps_fix: bool, needs_gps: bool, battery_v: float, arm_volt: float,
                    battery_enabled: bool, throttle: float | None, landed: bool,
                    have_link: bool) -> list[str]:
    """Everything that stops arming now, as 'PreArm: ...' messages (empty list = ready).
    `mode`: the current mode's table entry (armable, needs a position, manual throttle)."""
    out: list[str] = []
    if not have_link:
        out.append("PreArm: waiting for the simulator")
        return out
    if not mode.armable:
        out.append(f"PreArm: Mode not armable ({mode.name})")
    if not landed:
        out.append("PreArm: vehicle is not landed")
    if not checks_enabled:
        return out
    if not est_health.get("attitude", False):
        out.append("PreArm: AHRS not healthy")
    if mode.needs_position and not est_health.get("position", False):
        out.append("PreArm: Need Position Estimate")
    if needs_gps and not have_gps_fix:
        out.append("PreArm: GPS: no 3D fix")
    if battery_enabled and battery_v < arm_volt:
        out.append(f"PreArm: Battery {battery_v:.1f}V below BATT_ARM_VOLT {arm_volt:.1f}V")
    if mode.manual_throttle and throttle is not None and throttle > 0.1:
        out.append("PreArm: Throttle too high")
    return out
