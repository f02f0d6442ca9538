"""Pure builders: VehicleStatus -> pymavlink message objects (the identity of the vehicle
type's mode table: autopilot, firmware version, mode numbers and base_mode flags).

Every builder takes `(status, ident)` and returns a message or None (nothing meaningful to
send, e.g. HOME_POSITION before home is set). Values are clamped to their wire types so packing
never fails. `time_boot_ms` is simulated time.
"""
from __future__ import annotations

import math
import time
import zlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from autopilot.commander.mode_table import ModeTable
from autopilot.commander.vehicles import mode_table_for
from autopilot.mavlink import standard_modes

from autopilot.mavlink.dialect import mavlink as M
from autopilot.types import SetpointKind
from sitl.geo import ned_to_geodetic
from sitl.geometry import quat_to_euler

if TYPE_CHECKING:
    from autopilot.mavlink.mission import MissionService

FIRMWARE_VERSION_TYPE_OFFICIAL = 255
VENDOR_ID = 0x1209                  # pid.codes open-source vendor id
PRODUCT_ID = 0x5741

# What is honestly implemented (see docs/mavlink.md); TERRAIN is not.
CAPABILITIES = (M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
                | M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
                | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT)

_SENSOR_ALIASES = {"GYRO": "3D_GYRO", "ACCEL": "3D_ACCEL", "MAG": "3D_MAG",
                   "ABS_PRESSURE": "ABSOLUTE_PRESSURE", "DIFF_PRESSURE": "DIFFERENTIAL_PRESSURE"}
PREARM_BIT = M.MAV_SYS_STATUS_PREARM_CHECK


def sensor_bit(name: str) -> int:
    """'GYRO' / '3D_GYRO' / 'MAV_SYS_STATUS_SENSOR_3D_GYRO' / 'PREARM_CHECK' -> bit (0 if unknown)."""
    n = name.upper()
    for prefix in ("MAV_SYS_STATUS_SENSOR_", "MAV_SYS_STATUS_"):
        if n.startswith(prefix):
            n = n[len(prefix):]
    n = _SENSOR_ALIASES.get(n, n)
    return int(getattr(M, "MAV_SYS_STATUS_SENSOR_" + n, 0) or getattr(M, "MAV_SYS_STATUS_" + n, 0))


_mask_cache: dict[frozenset, int] = {}


def sensor_mask(names: frozenset) -> int:
    m = _mask_cache.get(names)
    if m is None:
        m = 0
        for n in names:
            m |= sensor_bit(n)
        m &= 0xFFFFFFFF
        if len(_mask_cache) < 256:
            _mask_cache[names] = m
    return m


@dataclass
class Identity:
    """Who we are on the wire; built once by GcsService."""
    sysid: int
    mav_type: int
    name: str = "pysitl"
    uid: int = 0
    custom_version: bytes = b"pysitl\0\0"
    wall_time: callable = field(default=time.time)   # SYSTEM_TIME.time_unix_usec
    modes: ModeTable = field(default_factory=lambda: mode_table_for("copter"))
    missions: "MissionService | None" = None   # GcsService's (MISSION_CURRENT)
    arm_config: callable = field(default=lambda: None)   # GcsService's: the arm's PWM maps

    def __post_init__(self):
        if not self.uid:
            self.uid = (zlib.crc32(f"{self.name}:{self.sysid}".encode()) << 16) | 0x5053 | (1 << 60)


def _clamp_int(v: float, lo: int, hi: int, bad: int | None = None) -> int:
    if v != v or v in (math.inf, -math.inf):
        return lo if bad is None else bad
    v = int(round(v))
    return lo if v < lo else hi if v > hi else v


def _lat_e7(deg: float) -> int:
    """Latitude in degE7 for the wire (0 if not finite)."""
    return _clamp_int(deg * 1e7, -900000000, 900000000, 0)


def _lon_e7(deg: float) -> int:
    return _clamp_int(deg * 1e7, -1800000000, 1800000000, 0)


def _ms(t: float) -> int:
    return _clamp_int(t * 1000.0, 0, 0xFFFFFFFF)


def _f(v) -> float:
    """Float for the wire (None -> NaN)."""
    return float("nan") if v is None else float(v)


euler_from_quat = quat_to_euler      # (w, x, y, z) FRD->NED -> roll, pitch, yaw (ZYX)


def yaw_of(status) -> float:
    w, x, y, z = status.estimate.q_ned_frd
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _heading_cdeg(status) -> int:
    h = math.degrees(yaw_of(status)) % 360.0
    return _clamp_int(h * 100.0, 0, 35999, 65535)


def _home_alt(status) -> float:
    return status.home.alt_amsl_m if status.home is not None else status.origin.alt_amsl_m


# -- identity and state ------------------------------------------------------------------------
def base_mode(status, modes: ModeTable) -> int:
    """CUSTOM_MODE_ENABLED, the mode's flags from the table, GUIDED_ENABLED while position
    control is active, SAFETY_ARMED when armed."""
    m = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    e = modes.entry(status.custom_mode)
    if e is not None:
        if e.stabilize:
            m |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
        if e.manual_input:
            m |= M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
    if status.guided_active:
        m |= M.MAV_MODE_FLAG_GUIDED_ENABLED
    if status.armed:
        m |= M.MAV_MODE_FLAG_SAFETY_ARMED
    return m


def heartbeat(status, ident: Identity):
    return M.MAVLink_heartbeat_message(
        ident.mav_type, ident.modes.autopilot, base_mode(status, ident.modes),
        _clamp_int(status.custom_mode, 0, 0xFFFFFFFF), _clamp_int(status.system_status, 0, 255), 3)


def sys_status(status, ident: Identity):
    s = status.sensors
    present = sensor_mask(s.present) | PREARM_BIT
    enabled = sensor_mask(s.enabled) | PREARM_BIT
    health = sensor_mask(s.healthy) & ~PREARM_BIT
    if status.prearm_ok:
        health |= PREARM_BIT
    return M.MAVLink_sys_status_message(
        present, enabled, health, 0,
        _clamp_int(status.battery_voltage_v * 1000.0, 0, 65534, 65535),
        _clamp_int(status.battery_current_a * 100.0, -1, 32767, -1),
        _clamp_int(status.battery_remaining_pct, -1, 100, -1),
        0, 0, 0, 0, 0, 0)


def extended_sys_state(status, ident: Identity):
    return M.MAVLink_extended_sys_state_message(M.MAV_VTOL_STATE_UNDEFINED,
                                                _clamp_int(int(status.landed_state), 0, 4))


# -- attitude and position ---------------------------------------------------------------------
def attitude(status, ident: Identity):
    e = status.estimate
    r, p, y = euler_from_quat(e.q_ned_frd)
    w = e.omega_frd_rad_s
    return M.MAVLink_attitude_message(_ms(status.time_s), r, p, y, w[0], w[1], w[2])


def attitude_quaternion(status, ident: Identity):
    e = status.estimate
    q = e.q_ned_frd
    w = e.omega_frd_rad_s
    return M.MAVLink_attitude_quaternion_message(_ms(status.time_s), q[0], q[1], q[2], q[3],
                                                 w[0], w[1], w[2], (0.0, 0.0, 0.0, 0.0))


def global_position_int(status, ident: Identity):
    e = status.estimate
    n, ea, d = e.pos_ned_m
    lat, lon, alt = ned_to_geodetic(status.origin, n, ea, d)
    v = e.vel_ned_m_s
    rel = status.home_ned_m[2] - d
    I32 = 2 ** 31 - 1
    return M.MAVLink_global_position_int_message(
        _ms(status.time_s), _lat_e7(lat), _lon_e7(lon),
        _clamp_int(alt * 1000.0, -I32, I32, 0), _clamp_int(rel * 1000.0, -I32, I32, 0),
        _clamp_int(v[0] * 100.0, -32767, 32767, 0), _clamp_int(v[1] * 100.0, -32767, 32767, 0),
        _clamp_int(v[2] * 100.0, -32767, 32767, 0), _heading_cdeg(status))


def local_position_ned(status, ident: Identity):
    e = status.estimate
    p, v = e.pos_ned_m, e.vel_ned_m_s
    return M.MAVLink_local_position_ned_message(_ms(status.time_s), p[0], p[1], p[2],
                                                v[0], v[1], v[2])


def gps_raw_int(status, ident: Identity):
    g = status.gps
    t_us = _clamp_int(status.time_s * 1e6, 0, 2 ** 63 - 1)
    if g is None:
        return M.MAVLink_gps_raw_int_message(t_us, 0, 0, 0, 0, 65535, 65535, 65535, 65535, 255)
    vn, ve, vd = g.vel_ned_m_s
    gs = math.hypot(vn, ve)
    cog = _clamp_int((math.degrees(math.atan2(ve, vn)) % 360.0) * 100.0, 0, 35999, 65535) \
        if gs > 0.2 else 65535
    I32 = 2 ** 31 - 1
    return M.MAVLink_gps_raw_int_message(
        t_us, _clamp_int(g.fix_type, 0, 8), _lat_e7(g.lat_deg), _lon_e7(g.lon_deg),
        _clamp_int(g.alt_amsl_m * 1000.0, -I32, I32, 0),
        _clamp_int(g.eph_m * 100.0, 0, 65534, 65535), _clamp_int(g.epv_m * 100.0, 0, 65534, 65535),
        _clamp_int(gs * 100.0, 0, 65534, 65535), cog, _clamp_int(g.satellites, 0, 254, 255),
        _clamp_int(g.alt_amsl_m * 1000.0, -I32, I32, 0),
        _clamp_int(g.eph_m * 1000.0, 0, 2 ** 32 - 1, 0), _clamp_int(g.epv_m * 1000.0, 0, 2 ** 32 - 1, 0),
        0, 0, 0)


def vfr_hud(status, ident: Identity):
    e = status.estimate
    v = e.vel_ned_m_s
    _, _, alt = ned_to_geodetic(status.origin, *e.pos_ned_m)
    hdg = _clamp_int(math.degrees(yaw_of(status)) % 360.0, 0, 359, 0)
    return M.MAVLink_vfr_hud_message(_f(status.airspeed_m_s), math.hypot(v[0], v[1]), hdg,
                                     _clamp_int(status.throttle_pct, 0, 100, 0), alt, -v[2])


def aoa_ssa(status, ident: Identity):
    """AOA_SSA (ardupilotmega): angle of attack and sideslip [deg] of the airspeed stage
    (airframes with wings or a pitot; nothing on the others)."""
    a = status.estimate.airspeed
    if a is None:
        return None
    return M.MAVLink_aoa_ssa_message(_clamp_int(status.time_s * 1e6, 0, 2 ** 63 - 1),
                                     _f(math.degrees(a.aoa_rad)), _f(math.degrees(a.ssa_rad)))


def home_position(status, ident: Identity):
    h = status.home
    if h is None:
        return None
    x, y, z = status.home_ned_m
    I32 = 2 ** 31 - 1
    return M.MAVLink_home_position_message(
        _lat_e7(h.lat_deg), _lon_e7(h.lon_deg),
        _clamp_int(h.alt_amsl_m * 1000.0, -I32, I32, 0), x, y, z, (1.0, 0.0, 0.0, 0.0),
        0.0, 0.0, 0.0, _clamp_int(status.time_s * 1e6, 0, 2 ** 63 - 1))


def gps_global_origin(status, ident: Identity):
    """The EKF origin: LOCAL_POSITION_NED (0, 0, 0)."""
    o = status.origin
    I32 = 2 ** 31 - 1
    return M.MAVLink_gps_global_origin_message(
        _lat_e7(o.lat_deg), _lon_e7(o.lon_deg), _clamp_int(o.alt_amsl_m * 1000.0, -I32, I32, 0),
        _clamp_int(status.time_s * 1e6, 0, 2 ** 63 - 1))


# -- targets the controllers track (armed only) -----------------------------------------------
# POSITION_TARGET_TYPEMASK bits: 1, 2, 4 x y z; 8, 16, 32 vx vy vz; 64..256 ax ay az; 2048 yaw rate
_IGNORE_XY, _IGNORE_Z, _IGNORE_VXY, _IGNORE_ACC = 0b011, 0b100, 0b011000, 0b111000000
_IGNORE_YAW_RATE = 2048


def position_target_local_ned(status, ident: Identity):
    """The setpoint the position loop tracks (what PX4 streams in offboard): position, velocity and
    acceleration feed-forward, yaw and yaw rate, in MAV_FRAME_LOCAL_NED. Nothing when disarmed or
    when no position loop runs (STABILIZE); ALT_HOLD reports its climb rate as vz only. Airframes
    with an arm: the position is the CoM reference x_d(t) the controller tracks (its ARM_MOVE_T
    septic), velocity and acceleration marked ignored."""
    sp = status.setpoint
    if sp is None or sp.kind in (SetpointKind.IDLE, SetpointKind.ATTITUDE):
        return None
    p, v, a = sp.pos_ned_m, sp.vel_ned_m_s, sp.accel_ned_m_s2
    if sp.kind == SetpointKind.ATTITUDE_ALT:               # climb rate only
        mask = _IGNORE_XY | _IGNORE_Z | _IGNORE_VXY | _IGNORE_ACC | _IGNORE_YAW_RATE
        v = (0.0, 0.0, -sp.climb_rate_m_s)
    else:
        mask = _IGNORE_YAW_RATE if sp.yaw_rate_rad_s == 0.0 else 0
        if not sp.use_position_xy:                         # a velocity command in xy
            mask |= _IGNORE_XY
        if not sp.use_position_z:
            mask |= _IGNORE_Z
    if status.arm is not None and sp.kind == SetpointKind.POSITION:
        tel = status.arm()                                 # an arm airframe: the CoM reference
        if tel is not None and tel.com_target_ned_m is not None:   # x_d(t) the law tracks
            p = tel.com_target_ned_m
            mask |= _IGNORE_VXY | 0b100000 | _IGNORE_ACC
    return M.MAVLink_position_target_local_ned_message(
        _ms(status.time_s), M.MAV_FRAME_LOCAL_NED, mask, p[0], p[1], p[2], v[0], v[1], v[2],
        a[0], a[1], a[2], sp.yaw_rad, sp.yaw_rate_rad_s)


def attitude_target(status, ident: Identity):
    """The attitude the controller tracks (from the position loop, the sticks or an offboard
    SET_ATTITUDE_TARGET), its body-rate feed-forward and the collective thrust as a fraction of
    the airframe's maximum. Nothing when disarmed."""
    at = status.attitude_target() if status.attitude_target is not None else None
    if at is None:
        return None
    q, w, thrust = at
    return M.MAVLink_attitude_target_message(_ms(status.time_s), 0, q, w[0], w[1], w[2],
                                             max(0.0, min(1.0, thrust)))


# -- power, time, sensors, outputs ------------------------------------------------------------
def battery_status(status, ident: Identity):
    """Battery 0 as ArduPilot sends it: cell-sum voltage in voltages[0], current [cA], charge
    [mAh] and energy [hJ] drawn since boot (the autopilot's integrals of I and V I), remaining %."""
    volts = [65535] * 10
    volts[0] = _clamp_int(status.battery_voltage_v * 1000.0, 0, 65534, 65535)
    return M.MAVLink_battery_status_message(
        0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767, volts,
        _clamp_int(status.battery_current_a * 100.0, -1, 32767, -1),
        _clamp_int(status.battery_consumed_mah, -1, 2 ** 31 - 1, -1),
        _clamp_int(status.battery_energy_j / 100.0, -1, 2 ** 31 - 1, -1),
        _clamp_int(status.battery_remaining_pct, -1, 100, -1), 0, M.MAV_BATTERY_CHARGE_STATE_OK,
        (0, 0, 0, 0), 0, 0)


def system_time(status, ident: Identity):
    return M.MAVLink_system_time_message(_clamp_int(ident.wall_time() * 1e6, 0, 2 ** 63 - 1),
                                         _ms(status.time_s))


def scaled_pressure(status, ident: Identity):
    p = status.baro_pressure_pa
    if p is None:
        return None
    t = status.baro_temperature_c
    return M.MAVLink_scaled_pressure_message(
        _ms(status.time_s), _f(p) / 100.0, 0.0,
        _clamp_int((t if t is not None else 25.0) * 100.0, -32767, 32767, 0), 0)


_RC_NEUTRAL = (1500, 1500, 1000, 1500, 1500, 1500, 1500, 1500) + (65535,) * 10


def rc_channels(status, ident: Identity):
    return M.MAVLink_rc_channels_message(_ms(status.time_s), 8, *_RC_NEUTRAL, 255)


def servo_output_raw(status, ident: Identity):
    """The outputs sent to the physics (motors first), channels 1-16; with an arm, each joint's
    channel (9, 10) shows the measured joint angle through its SERVOn PWM map."""
    pwm = [_clamp_int(p, 0, 65535, 0) for p in status.pwm_us[:16]]
    pwm += [0] * (16 - len(pwm))
    cfg = ident.arm_config() if status.arm is not None else None
    tel = status.arm() if cfg is not None else None
    if tel is not None:
        for joint, r in zip(cfg.joints, tel.joint_rad):
            if 1 <= joint.servo <= 16:
                pwm[joint.servo - 1] = _clamp_int(joint.rad_to_pwm(r), 0, 65535, 0)
    return M.MAVLink_servo_output_raw_message(_clamp_int(status.time_s * 1e6, 0, 2 ** 32 - 1) & 0xFFFFFFFF,
                                              0, *pwm)


def mission_count_for(status) -> int:
    """ArduPilot identity: home is item 0 once it is known; no real mission yet."""
    return 1 if status.home is not None else 0


def mission_current(status, ident: Identity):
    svc = ident.missions
    if svc is not None:
        return svc.mission_current(status)
    return M.MAVLink_mission_current_message(0, mission_count_for(status),
                                             M.MISSION_STATE_NO_MISSION, 0)


def autopilot_version(status, ident: Identity):
    major, minor, patch = ident.modes.firmware_version
    sw = (major << 24) | (minor << 16) | (patch << 8) | FIRMWARE_VERSION_TYPE_OFFICIAL
    custom = list(ident.custom_version[:8].ljust(8, b"\0"))
    return M.MAVLink_autopilot_version_message(
        CAPABILITIES, sw, 0, 0, 0, custom, [0] * 8, [0] * 8, VENDOR_ID, PRODUCT_ID,
        ident.uid & 0xFFFFFFFFFFFFFFFF, [0] * 18)


def flight_information(status, ident: Identity):
    arm_us = int(status.extra.get("arming_time_utc_us", 0) or 0)
    return M.MAVLink_flight_information_message(_ms(status.time_s), arm_us, 0, 0, 0)


def statustext_chunks(severity: int, text: str, msg_id: int) -> list:
    """STATUSTEXT(s): <= 50 chars in one message (id 0); longer text in chunks (MAVLink 2 id,
    chunk_seq), ending with a NUL-terminated chunk."""
    raw = text.encode("ascii", errors="replace")
    sev = _clamp_int(severity, 0, 7, 6)
    if len(raw) <= 50:
        return [M.MAVLink_statustext_message(sev, raw, 0, 0)]
    chunks = [raw[i:i + 50] for i in range(0, len(raw), 50)]
    if len(chunks[-1]) == 50:
        chunks.append(b"")
    chunks = chunks[:256]
    return [M.MAVLink_statustext_message(sev, c, msg_id, i) for i, c in enumerate(chunks)]


def _truth(status):
    """(frame, roll, pitch, yaw, lat, lon, alt AMSL) of the simulator's truth, or None."""
    f = status.truth
    if f is None:
        return None
    r, p, yw = quat_to_euler(f.q_ned_frd)
    lat, lon, alt = ned_to_geodetic(status.origin, *f.pos_ned_m)
    return f, r, p, yw, lat, lon, alt


def simstate(status, ident: Identity):
    """ArduPilot's SIMSTATE: the simulator's true attitude, specific force and body rates (FRD)
    and position, as ArduPilot's SITL streams it (SIM::simstate_send)."""
    t = _truth(status)
    if t is None:
        return None
    f, r, p, yw, lat, lon, _ = t
    a, g = f.accel_true_frd_m_s2, f.gyro_true_frd_rad_s
    return M.MAVLink_simstate_message(_f(r), _f(p), _f(yw), _f(a[0]), _f(a[1]), _f(a[2]),
                                      _f(g[0]), _f(g[1]), _f(g[2]), _lat_e7(lat), _lon_e7(lon))


def sim_state(status, ident: Identity):
    """SIM_STATE (common): the simulator's truth with quaternion, altitude and NED velocity.
    lat/lon in degrees as the message defines them (ArduPilot's SITL puts degE7 in the float
    fields), lat_int/lon_int in degE7; std_dev_* 0 (truth)."""
    t = _truth(status)
    if t is None:
        return None
    f, r, p, yw, lat, lon, alt = t
    q, a, g, v = f.q_ned_frd, f.accel_true_frd_m_s2, f.gyro_true_frd_rad_s, f.vel_ned_m_s
    return M.MAVLink_sim_state_message(
        _f(q[0]), _f(q[1]), _f(q[2]), _f(q[3]), _f(r), _f(p), _f(yw), _f(a[0]), _f(a[1]),
        _f(a[2]), _f(g[0]), _f(g[1]), _f(g[2]), _f(lat), _f(lon), _f(alt), 0.0, 0.0,
        _f(v[0]), _f(v[1]), _f(v[2]), _lat_e7(lat), _lon_e7(lon))


# id -> builder: everything the streams can send and REQUEST_MESSAGE can ask for.
def _ekf(status) -> dict:
    return status.extra.get("ekf") or {"flags": 1024}


def ekf_status_report(status, ident: Identity):
    """ArduPilot's EKF_STATUS_REPORT: what QGroundControl's EKF indicator shows."""
    r = _ekf(status)
    return M.MAVLink_ekf_status_report_message(
        int(r.get("flags", 0)) & 0xFFFF, _f(r.get("velocity_variance", 0.0)),
        _f(r.get("pos_horiz_variance", 0.0)), _f(r.get("pos_vert_variance", 0.0)),
        _f(r.get("compass_variance", 0.0)), _f(r.get("terrain_alt_variance", 0.0)), 0.0)


def estimator_status(status, ident: Identity):
    """ESTIMATOR_STATUS (common): the same ratios, plus 1-sigma accuracies when known."""
    r = _ekf(status)
    sig = r.get("sigma") or {}
    pos = sig.get("pos") or (math.nan, math.nan, math.nan)
    flags = int(r.get("flags", 0))
    est_flags = flags & 0x3FF                     # bits 1..512 mean the same in both enums
    if flags & 32768:
        est_flags |= 1024                         # GPS glitch
    return M.MAVLink_estimator_status_message(
        int(status.time_s * 1e6), est_flags, _f(r.get("velocity_variance", 0.0)),
        _f(r.get("pos_horiz_variance", 0.0)), _f(r.get("pos_vert_variance", 0.0)),
        _f(r.get("compass_variance", 0.0)), _f(r.get("terrain_alt_variance", 0.0)), 0.0,
        _f(math.hypot(pos[0], pos[1])), _f(pos[2]))


def current_mode(status, ident: Identity):
    return standard_modes.current_mode(ident.modes, status.custom_mode)


BUILDERS = {
    M.MAVLINK_MSG_ID_HEARTBEAT: heartbeat,
    M.MAVLINK_MSG_ID_SYS_STATUS: sys_status,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: extended_sys_state,
    M.MAVLINK_MSG_ID_ATTITUDE: attitude,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: attitude_quaternion,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: global_position_int,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: local_position_ned,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: gps_raw_int,
    M.MAVLINK_MSG_ID_VFR_HUD: vfr_hud,
    M.MAVLINK_MSG_ID_AOA_SSA: aoa_ssa,
    M.MAVLINK_MSG_ID_HOME_POSITION: home_position,
    M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN: gps_global_origin,
    M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: position_target_local_ned,
    M.MAVLINK_MSG_ID_ATTITUDE_TARGET: attitude_target,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: battery_status,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: system_time,
    M.MAVLINK_MSG_ID_SCALED_PRESSURE: scaled_pressure,
    M.MAVLINK_MSG_ID_RC_CHANNELS: rc_channels,
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: servo_output_raw,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: mission_current,
    M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: autopilot_version,
    M.MAVLINK_MSG_ID_FLIGHT_INFORMATION: flight_information,
    M.MAVLINK_MSG_ID_CURRENT_MODE: current_mode,
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: ekf_status_report,
    M.MAVLINK_MSG_ID_ESTIMATOR_STATUS: estimator_status,
    M.MAVLINK_MSG_ID_SIMSTATE: simstate,
    M.MAVLINK_MSG_ID_SIM_STATE: sim_state,
}
