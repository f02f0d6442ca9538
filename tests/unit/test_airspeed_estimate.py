"""The airspeed stage (autopilot/estimation/airspeed.py): pitot when used and healthy, else
ground velocity minus the wind estimate; AoA / sideslip of v^a in body axes; VFR_HUD and AOA_SSA
from it; absent on rotor-only airframes."""
from __future__ import annotations

import math

import pytest

from autopilot.estimation.airspeed import AirspeedStage, aoa_ssa, make_airspeed_stage
from autopilot.types import AirspeedSample, Estimate, SensorFrame
from sitl.airframe import load_airframe
from sitl.geometry import euler_to_quat

PARAMS = {"ARSPD_USE": 1, "ARSPD_WIND_TAU": 2.0}


def _est(t, v, q=(1.0, 0.0, 0.0, 0.0)):
    return Estimate(t, (0.0, 0.0, -20.0), v, q, (0.0, 0.0, 0.0))


def _frame(t, sample=None):
    z = (0.0, 0.0, 0.0)
    return SensorFrame(t, 0, z, z, z, z, (1.0, 0.0, 0.0, 0.0), z, z, airspeed=sample)


def _fly(stage, v_ground, wind, yaw=0.0, seconds=20.0, healthy=True, rate=250, pitot_hz=20):
    """Level flight at ground velocity v_ground in `wind` (NED): the pitot reads the body-x
    component of v - wind."""
    q = euler_to_quat(0.0, 0.0, yaw)
    out = None
    n_pitot = rate // pitot_hz
    for k in range(int(seconds * rate)):
        t = k / rate
        air_n = [v_ground[i] - wind[i] for i in range(3)]
        axial = air_n[0] * math.cos(yaw) + air_n[1] * math.sin(yaw)
        s = AirspeedSample(axial, healthy=healthy) if k % n_pitot == 0 else None
        out = stage.update(_est(t, v_ground, q), _frame(t, s))
    return out.airspeed


def test_aoa_ssa_of_body_velocity():
    a, b = aoa_ssa((10.0, 0.0, 1.0))
    assert a == pytest.approx(math.atan2(1.0, 10.0))
    assert b == 0.0
    a, b = aoa_ssa((10.0, 2.0, 0.0))
    assert b == pytest.approx(math.asin(2.0 / math.hypot(10.0, 2.0)))
    assert aoa_ssa((0.0, 0.0, 0.0)) == (0.0, 0.0)


def test_pitot_learns_the_headwind_then_synthetic_airspeed_uses_it():
    st = AirspeedStage(PARAMS)
    wind = (-4.0, 0.0, 0.0)                        # 4 m/s from the north
    a = _fly(st, (10.0, 0.0, 0.0), wind)
    assert a.from_sensor and a.airspeed_m_s == pytest.approx(14.0)
    assert a.wind_ned_m_s[0] == pytest.approx(-4.0, abs=0.05)
    assert a.air_vel_frd_m_s[0] == pytest.approx(14.0, abs=0.05)
    # sensor disabled: the synthetic airspeed |v - w| with the wind learnt
    st.use_sensor = False
    a = _fly(st, (10.0, 0.0, 0.0), wind, seconds=1.0)
    assert not a.from_sensor and a.airspeed_m_s == pytest.approx(14.0, abs=0.05)


def test_unhealthy_pitot_falls_back_to_ground_speed_minus_wind():
    st = AirspeedStage(PARAMS)
    a = _fly(st, (8.0, 0.0, 0.0), (0.0, 0.0, 0.0), healthy=False, seconds=2.0)
    assert not a.from_sensor
    assert a.airspeed_m_s == pytest.approx(8.0)
    assert a.wind_ned_m_s == (0.0, 0.0, 0.0)
    # a pitot silent for longer than 0.5 s is not used either
    st2 = AirspeedStage(PARAMS)
    st2.update(_est(0.0, (9.0, 0.0, 0.0)), _frame(0.0, AirspeedSample(9.0)))
    a = st2.update(_est(0.6, (12.0, 0.0, 0.0)), _frame(0.6)).airspeed
    assert not a.from_sensor and a.airspeed_m_s == pytest.approx(12.0)


def test_crosswind_is_observable_when_heading_changes():
    """One axial reading observes the wind along the nose; flying two headings gives both
    components (the ArduPilot wind estimator's reason for turns)."""
    st = AirspeedStage(PARAMS)
    wind = (0.0, 3.0, 0.0)
    _fly(st, (12.0, 3.0, 0.0), wind, yaw=0.0, seconds=10.0)
    a = _fly(st, (0.0, 15.0, 0.0), wind, yaw=math.pi / 2, seconds=20.0)
    assert a.wind_ned_m_s[0] == pytest.approx(0.0, abs=0.2)
    assert a.wind_ned_m_s[1] == pytest.approx(3.0, abs=0.1)
    assert a.airspeed_m_s == pytest.approx(12.0)


def test_stage_only_on_airframes_with_wings():
    from autopilot.params.store import ParamStore, load_schema
    p = ParamStore(load_schema(), {}, None)
    assert make_airspeed_stage(load_airframe("os4"), p) is None
    st = make_airspeed_stage(load_airframe("tiltrotor"), p)
    assert st is not None and st.has_sensor and st.use_sensor


def test_vfr_hud_and_aoa_ssa_from_the_estimate():
    from dataclasses import replace
    from types import SimpleNamespace
    from autopilot.mavlink import telemetry as tm
    st = AirspeedStage(PARAMS)
    q = euler_to_quat(0.0, math.radians(5.0), 0.0)        # nose 5 deg up, level flight
    est = st.update(_est(1.0, (15.0, 0.0, 0.0), q), _frame(1.0, AirspeedSample(15.0)))
    status = SimpleNamespace(time_s=1.0, estimate=est)
    msg = tm.aoa_ssa(status, None)
    assert msg.AOA == pytest.approx(5.0, abs=1e-3) and msg.SSA == pytest.approx(0.0, abs=1e-6)
    assert tm.aoa_ssa(SimpleNamespace(time_s=1.0, estimate=replace(est, airspeed=None)),
                      None) is None
