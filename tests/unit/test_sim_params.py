"""Run-time SIM_* parameters (ArduPilot's names): one definition in the schema, applied in the
physics on change (simbridge.sim_params), each one's effect through Simulator.step_frame against a
twin simulator with the same seed (the same draws, so differences are exactly the parameter's)."""
from __future__ import annotations

import math

import pytest

from autopilot.app.physics_link import PhysicsLink
from autopilot.params.store import load_schema
from sitl import sim_params as schema
from sitl.airframe import load_airframe
from sitl.jsonlink import pack_servo
from simbridge.link.server import PhysicsServer
from simbridge.sim_params import GROUP_OF, wind_ned
from simbridge.simulator import Simulator
from tests.unit.simbridge_link_fixtures import server  # noqa: F401

RATE = 250
PWM = [1000.0] * 4          # motors stopped: on the gear


@pytest.fixture(scope="module")
def os4():
    return load_airframe("os4")


@pytest.fixture
def twins(os4):
    return Simulator(os4, seed=3), Simulator(os4, seed=3)


def run(sim, n):
    return [sim.step_frame(PWM, RATE) for _ in range(n)]


def test_one_definition_each():
    names = schema.names()
    assert names == set(GROUP_OF)                         # every schema entry is applied
    metas = load_schema()                                 # ... and is a normal parameter
    for n in names:
        assert n.startswith("SIM_") and metas[n].default == schema.specs()[n].default


def test_defaults_change_nothing(twins):
    a, b = twins
    assert a.sim_params.apply(schema.defaults()) == {}
    assert run(a, 200) == run(b, 200)
    a.reset(), b.reset()
    assert run(a, 20) == run(b, 20)


@pytest.mark.parametrize("upd, word", [({"SIM_NOPE": 1}, "unknown"),
                                       ({"SIM_WIND_SPD": -1}, "SIM_WIND_SPD"),
                                       ({"SIM_WIND_SPD": float("nan")}, "number"),
                                       ({"SIM_GPS1_ENABLE": 0.5}, "integer"),
                                       ({"SIM_GPS1_ENABLE": True}, "number"), ([1], "object")])
def test_invalid_changes_nothing(os4, upd, word):
    sim = Simulator(os4)
    sim.sim_params.apply({"SIM_WIND_SPD": 3.0})
    before = sim.sim_params.to_dict()
    with pytest.raises(schema.SimParamError, match=word):
        sim.sim_params.apply({"SIM_BARO_GLITCH": 5.0, **upd} if isinstance(upd, dict) else upd)
    assert sim.sim_params.to_dict() == before and sim.baro.sim_glitch_m == 0.0


def test_wind_direction_is_where_it_comes_from(os4):
    assert wind_ned(5.0, 0.0, 0.0) == pytest.approx((-5.0, 0.0, 0.0))      # from the north
    assert wind_ned(5.0, 90.0, 0.0) == pytest.approx((0.0, -5.0, 0.0), abs=1e-12)
    assert wind_ned(2.0, 0.0, 90.0) == pytest.approx((0.0, 0.0, -2.0), abs=1e-12)   # updraft
    sim = Simulator(os4)
    sim.sim_params.apply({"SIM_WIND_SPD": 4.0, "SIM_WIND_DIR": 270.0, "SIM_WIND_TC": 1.0})
    w = [s["wind"] for s in run(sim, 2500)]                               # 10 s
    # SIM_WIND_TC: the change takes effect as a first-order lag, 4 (1 - e^-1) after 1 s
    assert w[249][1] == pytest.approx(4.0 * (1.0 - math.exp(-1.0)), abs=1e-9)
    assert w[-1] == pytest.approx([0.0, 4.0 * (1.0 - math.exp(-10.0)), 0.0], abs=1e-9)  # east
    sim.reset()                                                # a restart: in force at once
    assert run(sim, 1)[0]["wind"] == pytest.approx([0.0, 4.0, 0.0], abs=1e-12)
    sim.sim_params.apply({"SIM_WIND_TURB": 2.0})
    w = [s["wind"][1] - 4.0 for s in run(sim, 5000)]                      # 20 s
    sd = math.sqrt(sum(x * x for x in w) / len(w))
    assert 1.0 < sd < 3.0                   # a Gauss-Markov of sigma 2, tau 2 s (--turbulence's)


def test_gps_disable_glitch_and_satellites(twins):
    a, b = twins
    a.sim_params.apply({"SIM_GPS1_ENABLE": 0})
    sa, sb = run(a, 250), run(b, 250)
    assert not any("gps" in s["sensors"] for s in sa) and any("gps" in s["sensors"] for s in sb)
    assert [s["sensors"]["imu"] for s in sa] == [s["sensors"]["imu"] for s in sb]   # same draws
    a.sim_params.apply({"SIM_GPS1_ENABLE": 1, "SIM_GPS1_GLTCH_X": 1e-4, "SIM_GPS1_GLTCH_Z": 7.0,
                        "SIM_GPS1_NUMSATS": 6})
    ga = [s["sensors"]["gps"] for s in run(a, 250) if "gps" in s["sensors"]]
    gb = [s["sensors"]["gps"] for s in run(b, 250) if "gps" in s["sensors"]]
    by_t = {g["time_s"]: g for g in gb}            # fixes taken while disabled never come
    assert len(ga) >= 3 and all(g["time_s"] in by_t for g in ga)
    for x in ga:
        y = by_t[x["time_s"]]
        assert x["lat_deg"] - y["lat_deg"] == pytest.approx(1e-4, abs=1e-9)
        assert x["lon_deg"] == y["lon_deg"] and x["satellites"] == 6
        assert x["alt_amsl_m"] - y["alt_amsl_m"] == pytest.approx(7.0, abs=1e-9)


def test_baro_glitch_drift_disable(twins):
    a, b = twins
    run(a, 250), run(b, 250)
    a.sim_params.apply({"SIM_BARO_GLITCH": 3.0, "SIM_BARO_DRIFT": 0.5})
    t0 = a.time_s
    for sa, sb in zip(run(a, 500), run(b, 500)):
        if "baro" in sa["sensors"]:
            err = sa["sensors"]["baro"]["alt_m"] - sb["sensors"]["baro"]["alt_m"]
            assert err == pytest.approx(3.0 + 0.5 * (sa["timestamp"] - t0), abs=1e-6)
    t1 = a.time_s
    a.sim_params.apply({"SIM_BARO_DRIFT": 0.0})            # what has drifted stays
    s = [(x, y) for x, y in zip(run(a, 50), run(b, 50)) if "baro" in x["sensors"]][-1]
    assert s[0]["sensors"]["baro"]["alt_m"] - s[1]["sensors"]["baro"]["alt_m"] == \
        pytest.approx(3.0 + 0.5 * (t1 - t0), abs=1e-6)
    a.sim_params.apply({"SIM_BARO_DISABLE": 1})
    assert not any("baro" in x["sensors"] for x in run(a, 100))


def test_mag_offset_and_failure(twins):
    a, b = twins
    a.sim_params.apply({"SIM_MAG1_OFS_X": 200.0, "SIM_MAG1_OFS_Z": -100.0})     # mGauss
    for sa, sb in zip(run(a, 100), run(b, 100)):
        if "mag" in sa["sensors"]:
            d = [x - y for x, y in zip(sa["sensors"]["mag"], sb["sensors"]["mag"])]
            assert d == pytest.approx([-0.2, 0.0, 0.1], abs=1e-12)   # subtracted
    a.sim_params.apply({"SIM_MAG1_FAIL": 1})
    assert not any("mag" in x["sensors"] for x in run(a, 100))


def test_imu_bias_and_noise(twins, os4):
    a, b = twins
    a.sim_params.apply({"SIM_GYR1_BIAS_Z": 0.02, "SIM_ACC1_BIAS_X": -0.3})
    for sa, sb in zip(run(a, 50), run(b, 50)):
        dg = [x - y for x, y in zip(sa["sensors"]["imu"]["gyro"], sb["sensors"]["imu"]["gyro"])]
        da = [x - y for x, y in zip(sa["sensors"]["imu"]["accel"], sb["sensors"]["imu"]["accel"])]
        assert dg == pytest.approx([0.0, 0.0, 0.02], abs=1e-12)
        assert da == pytest.approx([-0.3, 0.0, 0.0], abs=1e-12)
    a.sim_params.apply({"SIM_GYR1_BIAS_Z": 0.0, "SIM_ACC1_BIAS_X": 0.0})
    assert a.imu.gyro_bias == pytest.approx(b.imu.gyro_bias, abs=1e-15)
    g0 = os4.sensors.get("gyro_noise_rad_s", 0.0)
    a.sim_params.apply({"SIM_GYR1_RND": 1.0, "SIM_ACC1_RND": 0.5})
    assert a.imu.gyro_noise == pytest.approx(math.hypot(g0, math.radians(1.0)))
    truth = [s["imu"]["gyro"][0] for s in run(b, 2000)]
    meas = [s["sensors"]["imu"]["gyro"][0] for s in run(a, 2000)]
    err = [m - t for m, t in zip(meas, truth)]
    mean = sum(err) / len(err)
    sd = math.sqrt(sum((e - mean) ** 2 for e in err) / len(err))
    assert sd == pytest.approx(a.imu.gyro_noise, rel=0.1)


def test_battery_voltage_and_capacity(os4):
    sim = Simulator(os4)
    bm = os4.battery
    half = bm.cells * 0.5 * (bm.cell_full_v + bm.cell_empty_v)
    sim.sim_params.apply({"SIM_BATT_VOLTAGE": half, "SIM_BATT_CAP_AH": 5.0})
    assert sim.battery.bm.capacity_mah == 5000.0
    assert sim.battery.soc == pytest.approx(0.5) and sim.battery.consumed_mah == pytest.approx(2500)
    assert run(sim, 1)[0]["battery"]["voltage"] == pytest.approx(half, abs=0.05)
    sim.sim_params.apply({"SIM_BATT_VOLTAGE": 0.0, "SIM_BATT_CAP_AH": 0.0})
    assert sim.battery.soc == 1.0 and sim.battery.bm == bm


def test_control_datagram_and_physics_link(server):   # noqa: F811
    host, port = server.address
    link = PhysicsLink(host, port, 250)
    try:
        link.exchange(PWM, give_up_s=2.0)
        link.send_control({"sim_params": {"SIM_WIND_SPD": 6.0, "SIM_WIND_DIR": 0.0,
                                          "SIM_WIND_TC": 0.1}})
        link.send_control({"sim_params": {"SIM_WIND_SPD": 500.0}})          # rejected whole
        for k in range(1, 40):
            s = link.exchange(PWM, give_up_s=2.0)
            assert s["frame_count"] == k and "sim_params_ack" not in s
        # applied before frame 1: 39 frames of the 0.1 s lag
        assert s["wind"] == pytest.approx([-6.0 * (1.0 - math.exp(-39 / RATE / 0.1)), 0.0, 0.0])
        ack = link.last_sim_params_ack
        assert "SIM_WIND_SPD" in ack["error"] and ack["sim_params_ack"]["SIM_WIND_SPD"] == 6.0
        assert server.control_stats["applied"] == 1 and server.control_stats["rejected"] == 1
    finally:
        link.close()


def test_control_never_steps(os4):
    srv = PhysicsServer(Simulator(os4), "127.0.0.1", 0, logger=lambda m: None)
    try:
        srv.handle(pack_servo(250, 5, PWM))
        cached, t = srv.cached, srv.sim.time_s
        reply = srv.handle(b'{"sim_params": {"SIM_BARO_GLITCH": 2.0}}')
        assert b'"changed":["SIM_BARO_GLITCH"]' in reply
        assert srv.sim.time_s == t and srv.cached is cached and srv.last_frame == 5
    finally:
        srv.close()
