"""MAVLink frames -> local NED (SI), with plausibility checks.

One place converts global positions (degE7 / degrees, AMSL / above-home altitudes) and
SET_POSITION_TARGET_* messages into what VehicleApi takes. Bad input raises `FrameError` with a
human-readable reason; NaN lat/lon/alt pass through as NaN ("keep current") only where allowed.
"""
from __future__ import annotations

import math

from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.telemetry import yaw_of
from sitl.geo import geodetic_to_ned

MAX_RANGE_M = 200_000.0          # local tangent plane is meaningless beyond this
ALT_LIMITS_M = (-1000.0, 50_000.0)
MAX_SPEED_M_S = 500.0
MAX_ACCEL_M_S2 = 200.0
INT32_MAX = 2 ** 31 - 1

AMSL_FRAMES = frozenset((M.MAV_FRAME_GLOBAL, M.MAV_FRAME_GLOBAL_INT))
RELATIVE_FRAMES = frozenset((M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                             M.MAV_FRAME_GLOBAL_TERRAIN_ALT, M.MAV_FRAME_GLOBAL_TERRAIN_ALT_INT))
GLOBAL_FRAMES = AMSL_FRAMES | RELATIVE_FRAMES
LOCAL_FRAMES = frozenset((M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_LOCAL_OFFSET_NED,
                          M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED))


class FrameError(ValueError):
    pass


def _finite(*vals) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals)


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
        if not _finite(msg.yaw):
            raise FrameError("yaw must be finite")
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
