"""Pre-arm checks, reported ArduPilot-style ("PreArm: ...")."""
from __future__ import annotations

from autopilot.vehicle_api import CopterMode

ARMABLE_MODES = {CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.LOITER, CopterMode.GUIDED,
                 CopterMode.POSHOLD, CopterMode.BRAKE}
POSITION_MODES = {CopterMode.LOITER, CopterMode.GUIDED, CopterMode.POSHOLD, CopterMode.BRAKE,
                  CopterMode.AUTO, CopterMode.RTL}


def prearm_failures(*, checks_enabled: bool, mode: int, est_health: dict[str, bool],
                    have_gps_fix: bool, needs_gps: bool, battery_v: float, arm_volt: float,
                    battery_enabled: bool, throttle: float | None, landed: bool,
                    have_link: bool) -> list[str]:
    """Everything that stops arming now, as 'PreArm: ...' messages (empty list = ready)."""
    out: list[str] = []
    if not have_link:
        out.append("PreArm: waiting for the simulator")
        return out
    if mode not in ARMABLE_MODES:
        out.append(f"PreArm: Mode not armable ({CopterMode(mode).name if mode in CopterMode._value2member_map_ else mode})")
    if not landed:
        out.append("PreArm: vehicle is not landed")
    if not checks_enabled:
        return out
    if not est_health.get("attitude", False):
        out.append("PreArm: AHRS not healthy")
    if mode in POSITION_MODES and not est_health.get("position", False):
        out.append("PreArm: Need Position Estimate")
    if needs_gps and not have_gps_fix:
        out.append("PreArm: GPS: no 3D fix")
    if battery_enabled and battery_v < arm_volt:
        out.append(f"PreArm: Battery {battery_v:.1f}V below BATT_ARM_VOLT {arm_volt:.1f}V")
    if mode in (CopterMode.STABILIZE, CopterMode.ALT_HOLD) and throttle is not None and throttle > 0.1 \
            and mode == CopterMode.STABILIZE:
        out.append("PreArm: Throttle too high")
    return out
