"""Turn one JSON state line (dict) from the physics into a typed SensorFrame."""
from __future__ import annotations

from autopilot.types import AirspeedSample, GpsSample, SensorFrame


class StateLineError(ValueError):
    pass


def _v3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def parse_state(d: dict, frame_count: int) -> SensorFrame:
    """Mandatory ArduPilot keys must be present; our extra `sensors` are optional (a third-party
    JSON simulator without them gets the true IMU as the sensed one)."""
    try:
        imu = d["imu"]
        gyro_t = _v3(imu["gyro"])
        acc_t = _v3(imu["accel_body"])
        pos = _v3(d["position"])
        vel = _v3(d["velocity"])
        q = d.get("quaternion")
        if q is None:
            from sitl.geometry import euler_to_quat
            q = euler_to_quat(*_v3(d["attitude"]))
        q = (float(q[0]), float(q[1]), float(q[2]), float(q[3]))
        t = float(d["timestamp"])
    except (KeyError, TypeError, IndexError, ValueError) as exc:
        raise StateLineError(f"state line lacks a mandatory field: {exc!r}") from exc
    s = d.get("sensors") or {}
    simu = s.get("imu")
    gyro, acc = (_v3(simu["gyro"]), _v3(simu["accel"])) if simu else (gyro_t, acc_t)
    baro = s.get("baro")
    mag = s.get("mag")
    g = s.get("gps")
    gps = None
    if g:
        gps = GpsSample(time_s=float(g["time_s"]), lat_deg=float(g["lat_deg"]),
                        lon_deg=float(g["lon_deg"]), alt_amsl_m=float(g["alt_amsl_m"]),
                        vel_ned_m_s=_v3(g["vel_ned_m_s"]), fix_type=int(g.get("fix_type", 3)),
                        satellites=int(g.get("satellites", 10)), eph_m=float(g.get("eph_m", 1.0)),
                        epv_m=float(g.get("epv_m", 1.5)))
    bat = d.get("battery") or {}
    airspeed = _airspeed(s.get("airspeed"), d.get("airspeed"))
    try:
        j = d.get("joints") or {}
        joints = tuple(tuple(float(v) for v in (j.get(k) or ()))
                       for k in ("angle", "rate", "torque"))
    except (AttributeError, TypeError, ValueError) as exc:
        raise StateLineError(f"bad joints field: {exc!r}") from exc
    try:
        surfaces = tuple(float(v) for v in (d.get("surfaces") or ()))
    except (TypeError, ValueError) as exc:
        raise StateLineError(f"bad surfaces field: {exc!r}") from exc
    return SensorFrame(
        time_s=t, frame_count=frame_count, gyro_true_frd_rad_s=gyro_t, accel_true_frd_m_s2=acc_t,
        pos_ned_m=pos, vel_ned_m_s=vel, q_ned_frd=q, gyro_frd_rad_s=gyro, accel_frd_m_s2=acc,
        baro_alt_m=float(baro["alt_m"]) if baro else None,
        baro_pressure_pa=float(baro["pressure_pa"]) if baro else None,
        baro_temperature_c=float(baro.get("temperature_c", 15.0)) if baro else None,
        mag_frd_gauss=_v3(mag) if mag else None, gps=gps,
        battery_voltage_v=float(bat.get("voltage", 0.0)),
        battery_current_a=float(bat.get("current", 0.0)),
        rotor_speed_rad_s=tuple(d.get("rpm") or ()), on_ground=bool(d.get("on_ground", False)),
        servo_angle_rad=tuple(float(v) for v in (d.get("servos") or ())), airspeed=airspeed,
        joint_angle_rad=joints[0], joint_rate_rad_s=joints[1], joint_torque_nm=joints[2],
        surface_angle_rad=surfaces)


def _airspeed(sensor, scalar) -> AirspeedSample | None:
    """Our pitot (sensors.airspeed) or, from a third-party JSON simulator, ArduPilot's scalar
    "airspeed" [m/s] (taken as healthy, no pressure). A malformed reading is dropped (None)."""
    try:
        return _airspeed_sample(sensor, scalar)
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def _airspeed_sample(sensor, scalar) -> AirspeedSample | None:
    if sensor:
        dp, tc = sensor.get("diff_pressure_pa"), sensor.get("temperature_c")
        return AirspeedSample(airspeed_m_s=float(sensor["airspeed_m_s"]),
                              diff_pressure_pa=None if dp is None else float(dp),
                              temperature_c=None if tc is None else float(tc),
                              healthy=bool(sensor.get("healthy", True)))
    if scalar is not None:
        return AirspeedSample(airspeed_m_s=float(scalar))
    return None
