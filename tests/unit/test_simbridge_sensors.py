"""simbridge sensors, environment and determinism."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.geometry import G
from sitl.jsonlink import encode_state
from simbridge.environment import atmosphere
from simbridge.environment.magfield import CANBERRA_NED_GAUSS
from simbridge.environment.wind import WindConfig
from simbridge.model_builder import start_height_m
from simbridge.simulator import Simulator

RATE = 250


@pytest.fixture(scope="module")
def os4():
    return load_airframe("os4")


def quiet(af):
    """No sensor noise or bias (rates and latency kept), no body drag."""
    s = {k: (0.0 if ("noise" in k or "bias" in k) else v) for k, v in af.sensors.items()}
    body = dataclasses.replace(af.body, drag_coeff_n_s2_m2=(0.0, 0.0, 0.0))
    return dataclasses.replace(af, sensors=s, body=body)


def pwm_sequence(k):
    return [1000 + 400 * (0.5 + 0.5 * math.sin(0.01 * k + i)) for i in range(4)]


def run(sim, n):
    return [encode_state(sim.step_frame(pwm_sequence(k), RATE)) for k in range(n)]


def test_same_seed_is_bit_identical_and_reset_replays(os4):
    wind = WindConfig((1.0, -2.0, 0.0), 0.5)
    a = run(Simulator(os4, seed=7, wind=wind), 400)
    sim = Simulator(os4, seed=7, wind=wind)
    assert run(sim, 400) == a
    sim.reset()
    assert run(sim, 400) == a
    assert run(Simulator(os4, seed=8, wind=wind), 400) != a


def test_state_dict_is_plain_json(os4):
    s = Simulator(os4).step_frame([1000] * 4, RATE)
    for key in ("timestamp", "imu", "position", "velocity", "quaternion", "frame_count",
                "battery", "rpm", "on_ground", "wind", "sensors"):
        assert key in s
    assert set(s["imu"]) == {"gyro", "accel_body"}
    assert set(s["sensors"]["imu"]) == {"gyro", "accel"}
    for v in (s["position"], s["velocity"], s["quaternion"], s["rpm"], s["wind"]):
        assert isinstance(v, list) and all(type(x) is float for x in v)
    assert type(s["timestamp"]) is float and type(s["on_ground"]) is bool


def test_gps_rate_and_latency(os4):
    af = quiet(os4)
    sim = Simulator(af)
    z0 = -100.0
    sim.set_state(pos_ned=[0, 0, z0], vel_ned=[0, 0, 0])
    fixes = []
    for _ in range(3 * RATE):
        s = sim.step_frame([1000] * 4, RATE)
        if "gps" in s["sensors"]:
            fixes.append((s["timestamp"], s["sensors"]["gps"]))
    rate, lat = af.sensors["gps_rate_hz"], af.sensors["gps_latency_s"]
    assert len(fixes) == pytest.approx(3 * rate, abs=1)
    times = [f["time_s"] for _, f in fixes]
    assert np.allclose(np.diff(times[1:]), 1 / rate, atol=1e-9)
    for t_rx, f in fixes:
        assert lat - 1e-9 <= t_rx - f["time_s"] < lat + 1 / RATE
        # free fall without drag: the fix is the truth at its time of validity
        n, e, d = geodetic_to_ned(DEFAULT_HOME, f["lat_deg"], f["lon_deg"], f["alt_amsl_m"])
        t = f["time_s"]
        assert d == pytest.approx(z0 + 0.5 * G * t * t, abs=1e-6)
        assert f["vel_ned_m_s"][2] == pytest.approx(G * t, abs=1e-6)
        assert f["fix_type"] == 3 and f["satellites"] == 12 and f["eph_m"] >= 0


def test_baro_altitude_and_rate(os4):
    sim = Simulator(os4, seed=3)
    samples = []
    for _ in range(RATE):
        s = sim.step_frame([1000] * 4, RATE)
        if "baro" in s["sensors"]:
            samples.append(s["sensors"]["baro"])
    assert len(samples) == pytest.approx(os4.sensors["baro_rate_hz"], abs=1)
    alt_true = DEFAULT_HOME.alt_amsl_m - start_height_m(os4)
    alts = np.array([b["alt_m"] for b in samples])
    assert abs(alts.mean() - alt_true) < 4 * os4.sensors["baro_noise_m"] / math.sqrt(len(alts))
    for b in samples:
        assert atmosphere.altitude_m(b["pressure_pa"]) == pytest.approx(b["alt_m"], abs=1e-6)
        assert b["temperature_c"] == pytest.approx(15.0 - 0.0065 * alt_true, abs=0.01)


def test_isa_reference_points():
    assert atmosphere.pressure_pa(0.0) == pytest.approx(101325.0)
    assert atmosphere.pressure_pa(11000.0) == pytest.approx(22632.1, rel=1e-4)
    assert atmosphere.temperature_k(11000.0) == pytest.approx(216.65)


def test_mag_is_field_in_body_axes(os4):
    sim = Simulator(quiet(os4))
    c = math.sqrt(0.5)
    sim.set_state(pos_ned=[0, 0, -50.0], quat=[c, 0, 0, c])   # yaw +90 deg: nose east
    for _ in range(10):
        s = sim.step_frame([1000] * 4, RATE)
        if "mag" in s["sensors"]:
            bn, be, bd = CANBERRA_NED_GAUSS
            assert np.allclose(s["sensors"]["mag"], [be, -bn, bd], atol=1e-9)
            return
    pytest.fail("no mag sample")


def test_imu_noise_and_truth(os4):
    sim = Simulator(os4, seed=1)
    g, a = [], []
    for _ in range(2000):
        s = sim.step_frame([1000] * 4, RATE)
        g.append(np.subtract(s["sensors"]["imu"]["gyro"], s["imu"]["gyro"]))
        a.append(np.subtract(s["sensors"]["imu"]["accel"], s["imu"]["accel_body"]))
    g, a = np.array(g), np.array(a)
    assert np.std(g, axis=0) == pytest.approx([os4.sensors["gyro_noise_rad_s"]] * 3, rel=0.15)
    assert np.std(a, axis=0) == pytest.approx([os4.sensors["accel_noise_m_s2"]] * 3, rel=0.15)
    assert np.all(np.abs(g.mean(axis=0)) < 5 * os4.sensors["gyro_bias_rad_s"])
    assert np.any(np.abs(g.mean(axis=0)) > 2e-4)     # a seeded bias is there


def test_battery_sag_and_consumption(os4):
    sim = Simulator(os4)
    w = os4.hover_speed_rad_s()
    sim.set_state(pos_ned=[0, 0, -10.0], rotor_speeds=[w] * 4)
    pwm = [1000 + 1000 * w / 600] * 4
    for _ in range(RATE):
        s = sim.step_frame(pwm, RATE)
    bm = os4.battery
    p = 4 * os4.rotor.drag_coeff_d * w ** 3 / bm.motor_efficiency
    v, i = s["battery"]["voltage"], s["battery"]["current"]
    assert i == pytest.approx(bm.avionics_current_a + p / v, rel=1e-9)
    e = bm.cells * (bm.cell_empty_v + (bm.cell_full_v - bm.cell_empty_v)
                    * (1 - s["battery"]["consumed_mah"] / bm.capacity_mah))
    assert v == pytest.approx(e - i * bm.internal_resistance_ohm, rel=1e-6)
    assert s["battery"]["consumed_mah"] == pytest.approx(i * 1.0 / 3.6, rel=0.05)


def test_steady_wind_drags_hovering_vehicle(os4):
    sim = Simulator(os4, wind=WindConfig((5.0, 0.0, 0.0)))
    w = os4.hover_speed_rad_s()
    sim.set_state(pos_ned=[0, 0, -10.0], rotor_speeds=[w] * 4)
    s = sim.step_frame([1000 + 1000 * w / 600] * 4, RATE)
    cx = os4.body.drag_coeff_n_s2_m2[0]
    assert s["imu"]["accel_body"][0] == pytest.approx(cx * 25.0 / os4.mass_kg, rel=0.01)
    assert s["wind"] == [5.0, 0.0, 0.0]


def test_turbulence_statistics(os4):
    sim = Simulator(os4, wind=WindConfig((0.0, 0.0, 0.0), 1.0, 0.2), seed=2)
    ws = np.array([sim.step_frame([1000] * 4, 50)["wind"] for _ in range(100 * 50)])
    assert np.std(ws, axis=0) == pytest.approx([1.0] * 3, rel=0.2)   # ~500 correlation times
    lag1 = np.mean([np.corrcoef(ws[:-1, i], ws[1:, i])[0, 1] for i in range(3)])
    assert lag1 == pytest.approx(math.exp(-0.02 / 0.2), abs=0.03)
    assert Simulator(os4).step_frame([1000] * 4, RATE)["wind"] == [0.0, 0.0, 0.0]
