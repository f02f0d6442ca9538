"""The pitot-static airspeed sensor (simbridge/components/airspeed.py simulates it).

    airspeed:
      position_frd_m: [0.30, 0.0, 0.0]   # probe tip (body FRD, m): omega x r adds to its air speed
      axis_frd: [1, 0, 0]                # the direction it points (total pressure along it)
      rate_hz: 20                        # samples per second (JSON: only frames with a sample)
      noise_pa: 1.0                      # 1-sigma white noise on the differential pressure
      offset_pa: 0.0                     # constant zero offset (ArduPilot calibrates it at boot)
      ratio: 1.9936                      # ARSPD_RATIO: airspeed = sqrt(ratio * diff_pressure)
      min_healthy_m_s: 3.0               # below it the reading is flagged unhealthy

ArduPilot semantics (AP_Airspeed, SITL's airspeed model): the probe gives a differential
pressure dP = V_eas^2 / ratio (+ offset, noise), and the autopilot's airspeed is
sqrt(ARSPD_RATIO dP_f) of the low-passed pressure (AP_Airspeed's 0.7/0.3 filter per sample), an
equivalent (indicated) airspeed. V_eas = V_ax sqrt(rho / rho_0), V_ax
the air-relative speed along the probe axis (negative when the air comes from behind: dP < 0).
Below `min_healthy_m_s` a pitot's reading is noise (at 2 m/s dP is 2 Pa, the size of the
noise): the sensor reports `healthy: false` there, what an ArduPilot/PX4 user sees as the
airspeed "not usable" in hover (ArduPlane's Q-assist and transitions then use the synthetic
airspeed).
"""
from __future__ import annotations

from dataclasses import dataclass

from sitl.components.registry import component
from sitl.components.source import Section


@dataclass(frozen=True)
class PitotModel:
    position_frd_m: tuple[float, float, float]
    axis_frd: tuple[float, float, float]
    rate_hz: float
    noise_pa: float
    offset_pa: float
    ratio: float
    min_healthy_m_s: float


@component("airspeed")
def parse_airspeed(top: Section, parsed: dict) -> PitotModel | None:
    if top.raw("airspeed", None) is None:
        return None
    a = top.section("airspeed")
    out = PitotModel(position_frd_m=a.vec("position_frd_m", 3, (0.0, 0.0, 0.0)),
                     axis_frd=a.unit3("axis_frd", (1.0, 0.0, 0.0)),
                     rate_hz=a.num("rate_hz", 20.0, positive=True),
                     noise_pa=a.num("noise_pa", 1.0, nonneg=True),
                     offset_pa=a.num("offset_pa", 0.0),
                     ratio=a.num("ratio", 1.9936, positive=True),
                     min_healthy_m_s=a.num("min_healthy_m_s", 3.0, nonneg=True))
    a.done()
    return out
