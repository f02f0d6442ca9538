"""Sensor rates and noise (simbridge/sensors/*): a flat mapping of known numeric keys.

    sensors: {imu_rate_hz: 1000, gyro_noise_rad_s: 0.003, ..., gps_vel_noise_m_s: 0.05}
"""
from __future__ import annotations

from sitl.components.registry import component
from sitl.components.source import Section

SENSOR_KEYS = (
    "imu_rate_hz", "gyro_noise_rad_s", "gyro_bias_rad_s", "accel_noise_m_s2", "accel_bias_m_s2",
    "gyro_bias_rw_rad_s_sqrt_s", "accel_bias_rw_m_s2_sqrt_s",
    "baro_rate_hz", "baro_noise_m", "mag_rate_hz", "mag_noise_gauss",
    "gps_rate_hz", "gps_latency_s", "gps_noise_h_m", "gps_noise_v_m", "gps_vel_noise_m_s",
)


@component("sensors")
def parse_sensors(top: Section, parsed: dict) -> dict[str, float]:
    s = top.section("sensors")
    out = {k: s.num(k, nonneg=True) for k in SENSOR_KEYS if s.has(k)}
    for k in SENSOR_KEYS:
        s.raw(k, None)               # known keys (for the error message)
    s.done()
    return out
