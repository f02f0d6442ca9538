"""The commander's parameters in SI units, read once from the parameter store.

ArduPilot's names keep ArduPilot's units on the wire (cm, cm/s, cdeg, deg/s, ms); the modes and
failsafes work in m, m/s, rad and s. `ModeConfig.from_params` converts every one of them once;
the commander builds a new config when a parameter changes (ParamStore.on_change), never per
step.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from autopilot.commander.trajectory import ShaperLimits

CM = 100.0                          # cm per m (divided, as ArduPilot's own conversions)
SHAPER_ACCEL_Z_M_S2 = 2.5          # vertical acceleration limit of the target shaper


@dataclass(frozen=True, slots=True)
class ModeConfig:
    angle_max_rad: float              # ANGLE_MAX
    pilot_yaw_rate_rad_s: float       # PILOT_Y_RATE
    pilot_speed_up_m_s: float         # PILOT_SPEED_UP
    pilot_speed_dn_m_s: float         # PILOT_SPEED_DN
    pilot_takeoff_alt_m: float        # PILOT_TKOFF_ALT
    loiter_speed_m_s: float           # LOIT_SPEED
    wpnav_speed_m_s: float            # WPNAV_SPEED
    wpnav_speed_up_m_s: float         # WPNAV_SPEED_UP
    wpnav_speed_dn_m_s: float         # WPNAV_SPEED_DN
    wpnav_accel_m_s2: float           # WPNAV_ACCEL
    wpnav_radius_m: float             # WPNAV_RADIUS
    land_speed_m_s: float             # LAND_SPEED
    land_speed_high_m_s: float        # LAND_SPEED_HIGH (0: WPNAV_SPEED_DN)
    land_alt_low_m: float             # LAND_ALT_LOW
    rtl_alt_m: float                  # RTL_ALT
    rtl_speed_m_s: float              # RTL_SPEED (0: WPNAV_SPEED)
    rtl_loiter_time_s: float          # RTL_LOIT_TIME
    guided_timeout_s: float           # GUID_TIMEOUT (wall clock)
    # airframes with an arm: GUIDED position targets this close to the current one go to the
    # controller as a step (its ARM_MOVE_T septic shapes the move, seed 001 Fig. 2-3)
    arm_step_max_m: float             # ARM_STEP_MAX
    disarm_delay_s: float             # DISARM_DELAY
    limits: ShaperLimits              # the shaper's limits at WPNAV_SPEED*
    # the fence, as far as RTL needs it (RTL_ALT is kept under an enabled altitude fence)
    fence_enable: bool                # FENCE_ENABLE
    fence_type: int                   # FENCE_TYPE bitmask (1 max altitude, 2 circle, 4 polygon, 8 min altitude)
    fence_alt_max_m: float            # FENCE_ALT_MAX
    fence_alt_min_m: float            # FENCE_ALT_MIN
    fence_radius_m: float             # FENCE_RADIUS
    fence_margin_m: float             # FENCE_MARGIN
    fence_action: int                 # FENCE_ACTION

    @staticmethod
    def from_params(p) -> "ModeConfig":
        speed_up, speed_dn = p["WPNAV_SPEED_UP"] / CM, p["WPNAV_SPEED_DN"] / CM
        accel = p["WPNAV_ACCEL"] / CM
        return ModeConfig(
            angle_max_rad=math.radians(p["ANGLE_MAX"] / CM),
            pilot_yaw_rate_rad_s=math.radians(p["PILOT_Y_RATE"]),
            pilot_speed_up_m_s=p["PILOT_SPEED_UP"] / CM,
            pilot_speed_dn_m_s=p["PILOT_SPEED_DN"] / CM,
            pilot_takeoff_alt_m=p["PILOT_TKOFF_ALT"] / CM,
            loiter_speed_m_s=p["LOIT_SPEED"] / CM,
            wpnav_speed_m_s=p["WPNAV_SPEED"] / CM,
            wpnav_speed_up_m_s=speed_up, wpnav_speed_dn_m_s=speed_dn,
            wpnav_accel_m_s2=accel,
            wpnav_radius_m=p["WPNAV_RADIUS"] / CM,
            land_speed_m_s=p["LAND_SPEED"] / CM,
            land_speed_high_m_s=p["LAND_SPEED_HIGH"] / CM,
            land_alt_low_m=p["LAND_ALT_LOW"] / CM,
            rtl_alt_m=p["RTL_ALT"] / CM,
            rtl_speed_m_s=p["RTL_SPEED"] / CM,
            rtl_loiter_time_s=p["RTL_LOIT_TIME"] / 1000.0,
            guided_timeout_s=float(p["GUID_TIMEOUT"]),
            arm_step_max_m=float(p["ARM_STEP_MAX"]),
            disarm_delay_s=float(p["DISARM_DELAY"]),
            limits=ShaperLimits(speed_xy=p["WPNAV_SPEED"] / CM, speed_up=speed_up,
                                speed_dn=speed_dn, accel_xy=accel,
                                accel_z=SHAPER_ACCEL_Z_M_S2),
            fence_enable=bool(int(p["FENCE_ENABLE"])), fence_type=int(p["FENCE_TYPE"]),
            fence_alt_max_m=float(p["FENCE_ALT_MAX"]), fence_alt_min_m=float(p["FENCE_ALT_MIN"]),
            fence_radius_m=float(p["FENCE_RADIUS"]), fence_margin_m=float(p["FENCE_MARGIN"]),
            fence_action=int(p["FENCE_ACTION"]))


@dataclass(frozen=True, slots=True)
class FailsafeConfig:
    gcs_enable: int                   # FS_GCS_ENABLE
    gcs_timeout_s: float              # FS_GCS_TIMEOUT (wall clock)
    ekf_action: int                   # FS_EKF_ACTION
    batt_monitor: bool                # BATT_MONITOR != 0
    batt_capacity_mah: float          # BATT_CAPACITY
    batt_low_v: float                 # BATT_LOW_VOLT
    batt_crit_v: float                # BATT_CRT_VOLT
    batt_low_mah: float               # BATT_LOW_MAH
    batt_crit_mah: float              # BATT_CRT_MAH
    batt_low_action: int              # BATT_FS_LOW_ACT
    batt_crit_action: int             # BATT_FS_CRT_ACT
    batt_arm_v: float                 # BATT_ARM_VOLT
    arming_check: bool                # ARMING_CHECK != 0

    @staticmethod
    def from_params(p) -> "FailsafeConfig":
        return FailsafeConfig(
            gcs_enable=int(p["FS_GCS_ENABLE"]), gcs_timeout_s=float(p["FS_GCS_TIMEOUT"]),
            ekf_action=int(p["FS_EKF_ACTION"]), batt_monitor=int(p["BATT_MONITOR"]) != 0,
            batt_capacity_mah=float(p["BATT_CAPACITY"]), batt_low_v=float(p["BATT_LOW_VOLT"]),
            batt_crit_v=float(p["BATT_CRT_VOLT"]), batt_low_mah=float(p["BATT_LOW_MAH"]),
            batt_crit_mah=float(p["BATT_CRT_MAH"]), batt_low_action=int(p["BATT_FS_LOW_ACT"]),
            batt_crit_action=int(p["BATT_FS_CRT_ACT"]), batt_arm_v=float(p["BATT_ARM_VOLT"]),
            arming_check=int(p["ARMING_CHECK"]) != 0)
