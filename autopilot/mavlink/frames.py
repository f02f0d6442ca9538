"""MAVLink frames -> local NED (SI), with plausibility checks.

One place converts global positions (degE7 / degrees, AMSL / above-home altitudes) and
SET_POSITION_TARGET_* messages into what VehicleApi takes. Bad input raises `FrameError` with a
human-readable reason; NaN lat/lon/alt pass through as NaN ("keep current") only where allowed.
"""
from __future__ import annotations

import math
import struct

from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.telemetry import yaw_of
from sitl.geo import geodetic_to_ned
from sitl.geometry import finite as _finite

MAX_RANGE_M = 200_000.0          # local tangent plane is meaningless beyond this
ALT_LIMITS_M = (-1000.0, 50_000.0)
MAX_SPEED_M_S = 500.0
MAX_ACCEL_M_S2 = 200.0
# a yaw beyond this is a units or encoding error, not an angle (3.4e38 rad wraps to noise; at
# 1 kHz such targets spun the vehicle off its hover point in the fuzz test)
MAX_YAW_RAD = 100.0
INT32_MAX = 2 ** 31 - 1

AMSL_FRAMES = frozenset((M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT))
RELATIVE_FRAMES = frozenset((M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                             M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT))
GLOBAL_FRAMES = AMSL_FRAMES | RELATIVE_FRAMES
LOCAL_FRAMES = frozenset((M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_LOCAL_OFFSET_NED,
                          M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED))


class FrameError(ValueError):
    pass


def home_alt_amsl(status) -> float:
    return status.home.alt_amsl_m if status.home is not None else status.origin.alt_amsl_m


def global_to_ned(status, lat_deg: float, lon_deg: float, alt_m: float, frame: int,
                  allow_nan: bool = True) -> tuple[float, float, float]:
    """Global point -> NED from the EKF origin. NaN lat+lon / alt -> NaN components."""
    if frame not in GLOBAL_FRAMES:
        raise FrameError(f"unsupported frame {frame}")
    nan_h = lat_deg != lat_deg or lon_deg != lon_deg
    nan_v = alt_m != alt_m
    if (nan_h or nan_v) and not allow_nan:
        raise FrameError("position must be finite")
    if nan_h and not (lat_deg != lat_deg and lon_deg != lon_deg):
        raise FrameError("latitude and longitude must both be set or both be NaN")
    if not nan_h:
        if not _finite(lat_deg, lon_deg) or abs(lat_deg) > 90.0 or abs(lon_deg) > 180.0:
            raise FrameError(f"bad latitude/longitude {lat_deg:g}, {lon_deg:g}")
    if not nan_v:
        if not _finite(alt_m) or not ALT_LIMITS_M[0] <= alt_m <= ALT_LIMITS_M[1]:
            raise FrameError(f"bad altitude {alt_m:g} m")
        alt_amsl = alt_m + home_alt_amsl(status) if frame in RELATIVE_FRAMES else alt_m
    else:
        alt_amsl = status.origin.alt_amsl_m
    if nan_h:
        n = e = math.nan
        _, _, d = geodetic_to_ned(status.origin, status.origin.lat_deg, status.origin.lon_deg,
                                  alt_amsl)
    else:
        n, e, d = geodetic_to_ned(status.origin, lat_deg, lon_deg, alt_amsl)
        if math.hypot(n, e) > MAX_RANGE_M:
            raise FrameError(f"target {math.hypot(n, e) / 1000:.0f} km away")
    return (n, e, math.nan if nan_v else d)


def degE7(v: int) -> float:
    """COMMAND_INT / *_INT latitude or longitude -> degrees (INT32_MAX = unset -> NaN)."""
    return math.nan if v == INT32_MAX else v * 1e-7


# -- SET_POSITION_TARGET_* ---------------------------------------------------------------------
_POS_IGNORE = 0b111
_VEL_IGNORE = 0b111000
_ACC_IGNORE = 0b111000000
_FORCE = 1 << 9
_YAW_IGNORE = 1 << 10
_YAW_RATE_IGNORE = 1 << 11


def _rot_yaw(v, yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


def _check(vec, limit, what):
    if not _finite(*vec):
        raise FrameError(f"{what} must be finite")
    if max(abs(c) for c in vec) > limit:
        raise FrameError(f"{what} out of range")
    return vec


def _common_tail(msg, type_mask):
    """velocity, acceleration, yaw, yaw rate (NED, not yet rotated)."""
    if type_mask & _FORCE and not type_mask & _ACC_IGNORE:     # ArduCopter's rule; QGC sends
        raise FrameError("force setpoints are not supported")  # 0xFFF8 (force bit, no accel)
    vel = None if type_mask & _VEL_IGNORE else _check((msg.vx, msg.vy, msg.vz), MAX_SPEED_M_S,
                                                       "velocity")
    acc = None if type_mask & _ACC_IGNORE else _check((msg.afx, msg.afy, msg.afz),
                                                       MAX_ACCEL_M_S2, "acceleration")
    yaw = None
    if not type_mask & _YAW_IGNORE:
        if not _finite(msg.yaw) or abs(msg.yaw) > MAX_YAW_RAD:
            raise FrameError("yaw must be finite" if not _finite(msg.yaw) else "yaw out of range")
        yaw = float(msg.yaw)
    yaw_rate = None
    if not type_mask & _YAW_RATE_IGNORE:
        if not _finite(msg.yaw_rate) or abs(msg.yaw_rate) > 100.0:
            raise FrameError("yaw rate must be finite")
        yaw_rate = float(msg.yaw_rate)
    return vel, acc, yaw, yaw_rate


def local_target(status, msg):
    """SET_POSITION_TARGET_LOCAL_NED -> (pos, vel, acc, yaw, yaw_rate) in NED (ArduCopter rules:
    any ignored position axis ignores the whole position, likewise velocity/acceleration)."""
    frame, tm = msg.coordinate_frame, msg.type_mask
    if frame not in LOCAL_FRAMES:
        raise FrameError(f"unsupported frame {frame}")
    vel, acc, yaw, yaw_rate = _common_tail(msg, tm)
    body = frame in (M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED)
    cur_yaw = yaw_of(status) if (body or yaw is not None) else 0.0
    pos = None
    if not tm & _POS_IGNORE:
        pos = _check((msg.x, msg.y, msg.z), MAX_RANGE_M, "position")
        if body:
            pos = _rot_yaw(pos, cur_yaw)
        if frame != M.MAV_FRAME_LOCAL_NED:
            p0 = status.estimate.pos_ned_m
            pos = (p0[0] + pos[0], p0[1] + pos[1], p0[2] + pos[2])
    if body:
        if vel is not None:
            vel = _rot_yaw(vel, cur_yaw)
        if acc is not None:
            acc = _rot_yaw(acc, cur_yaw)
    if yaw is not None and frame == M.MAV_FRAME_BODY_OFFSET_NED:
        yaw = math.remainder(cur_yaw + yaw, 2.0 * math.pi)
    return pos, vel, acc, yaw, yaw_rate


def global_target(status, msg):
    """SET_POSITION_TARGET_GLOBAL_INT -> (pos, vel, acc, yaw, yaw_rate) in NED."""
    frame, tm = msg.coordinate_frame, msg.type_mask
    if frame not in GLOBAL_FRAMES:
        raise FrameError(f"unsupported frame {frame}")
    vel, acc, yaw, yaw_rate = _common_tail(msg, tm)
    pos = None
    if not tm & _POS_IGNORE:
        pos = global_to_ned(status, msg.lat_int * 1e-7, msg.lon_int * 1e-7, float(msg.alt), frame,
                            allow_nan=False)
    return pos, vel, acc, yaw, yaw_rate


# -- sample times and SET_ATTITUDE_TARGET ------------------------------------------------------
TIME_BOOT_PLAUSIBLE_S = 1.0      # a time_boot_ms within this of ours is taken as the sample time


def sample_time_s(status, time_boot_ms) -> float:
    """Sim time a streamed target is valid at: the message's time_boot_ms when it is within
    TIME_BOOT_PLAUSIBLE_S of ours (a client stamping with our clock, e.g. from our telemetry or
    TIMESYNC), else the receive time (status.time_s). Our time_boot_ms is sim time."""
    now = float(status.time_s)
    try:
        t = float(time_boot_ms) / 1000.0
    except (TypeError, ValueError):
        return now
    return t if math.isfinite(t) and abs(t - now) <= TIME_BOOT_PLAUSIBLE_S else now


ATT_RATES_IGNORE = 0b111          # ATTITUDE_TARGET_TYPEMASK_BODY_{ROLL,PITCH,YAW}_RATE_IGNORE
ATT_THRUST_BODY_SET = 32          # ATTITUDE_TARGET_TYPEMASK_THRUST_BODY_SET (not in pymavlink's
ATT_THROTTLE_IGNORE = 64          # bundled common.xml)
ATT_ATTITUDE_IGNORE = 128
MAX_BODY_RATE_RAD_S = 30.0
_MAVLINK2_STX = 0xFD
_MAVLINK2_HEADER_LEN = 10
_THRUST_BODY = struct.Struct("<3f")


def attitude_body_rates(msg):
    """SET_ATTITUDE_TARGET body rates (FRD, rad/s) or None when all three are ignored; an
    ignored axis reads 0. FrameError when a used rate is not finite or absurd."""
    mask = int(msg.type_mask)
    if mask & ATT_RATES_IGNORE == ATT_RATES_IGNORE:
        return None
    w = tuple(0.0 if mask & (1 << i) else float(v) for i, v in
              enumerate((msg.body_roll_rate, msg.body_pitch_rate, msg.body_yaw_rate)))
    return _check(w, MAX_BODY_RATE_RAD_S, "body rates")


def attitude_thrust_body(msg):
    """The upstream `thrust_body` extension of SET_ATTITUDE_TARGET (float[3], normalised FRD
    thrust, PX4 offboard attitude + 3-D thrust) or None when type_mask lacks THRUST_BODY_SET.

    pymavlink's bundled dialects stop at `thrust`, and decode() drops any longer payload, so the
    extension is read from the received packet itself: pymavlink has already checked its CRC
    (extensions do not change CRC_EXTRA) and parsed its header; the three floats follow the
    base fields (MAVLink 2 puts extensions after them in declaration order) and MAVLink 2 may
    have truncated their trailing zero bytes. A MAVLink 1 packet cannot carry them: FrameError
    (zeros would command no thrust at all)."""
    if not int(msg.type_mask) & ATT_THRUST_BODY_SET:
        return None
    buf = msg.get_msgbuf()
    if not buf or buf[0] != _MAVLINK2_STX or len(buf) < _MAVLINK2_HEADER_LEN:
        raise FrameError("thrust_body needs MAVLink 2")
    base = M.MAVLink_set_attitude_target_message.unpacker.size       # 39: the base fields
    plen = buf[1]
    payload = bytes(buf[_MAVLINK2_HEADER_LEN:_MAVLINK2_HEADER_LEN + plen])
    tail = payload[base:base + _THRUST_BODY.size].ljust(_THRUST_BODY.size, b"\0")
    return _check(_THRUST_BODY.unpack(tail), 1.0, "thrust_body")


ARM_TIP_LIMIT_M = 1000.0          # tip targets: anything farther from the origin / CoM is nonsense


def arm_tip_target(msg):
    """SET_POSITION_TARGET_LOCAL_NED addressed to the arm component -> (tip_ned, tip_frd), one
    of them None: MAV_FRAME_LOCAL_NED = the tip position in the frame of LOCAL_POSITION_NED,
    MAV_FRAME_BODY_FRD = the tip offset from the CoM in body axes. The position must be set
    (type_mask bits 0-2 clear); velocity / acceleration / yaw fields are not used (the controller
    makes the reference trajectory, ARM_MOVE_T)."""
    frame, tm = int(msg.coordinate_frame), int(msg.type_mask)
    if frame not in (M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_BODY_FRD):
        raise FrameError(f"arm tip target: unsupported frame {frame} (LOCAL_NED 1, BODY_FRD 12)")
    if tm & _POS_IGNORE:
        raise FrameError("arm tip target: position ignored in type_mask")
    pos = _check((float(msg.x), float(msg.y), float(msg.z)), ARM_TIP_LIMIT_M
                 if frame == M.MAV_FRAME_BODY_FRD else MAX_RANGE_M, "arm tip position")
    return (pos, None) if frame == M.MAV_FRAME_LOCAL_NED else (None, pos)
