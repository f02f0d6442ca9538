"""simbridge.faults: the spec, its validation, and each fault's effect through Simulator.step_frame."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.jsonlink import encode_state
from simbridge.faults import FaultError, FaultState, parse_fault_arg
from simbridge.simulator import Simulator

RATE = 250
PWM = [1000.0] * 4          # motors stopped: the vehicle sits on its gear


@pytest.fixture(scope="module")
def os4():
    return load_airframe("os4")


def frames(sim, seconds):
    return [sim.step_frame(PWM, RATE) for _ in range(int(round(seconds * RATE)))]


def gps_errors(states):
    out = []
    for s in states:
        g = s["sensors"].get("gps")
        if g is not None:
            n, e, _ = geodetic_to_ned(DEFAULT_HOME, g["lat_deg"], g["lon_deg"], g["alt_amsl_m"])
            out.append((n - s["position"][0], e - s["position"][1]))
    return np.array(out)


# -- the spec ---------------------------------------------------------------------------------
def test_default_state_is_healthy_and_serialisable():
    f = FaultState()
    assert f.active() == [] and f.gps is f.mag is f.baro is f.imu is None
    d = f.to_dict()
    assert d["gps"]["mode"] == "ok" and d["mag"]["disturbance_gauss"] == [0.0, 0.0, 0.0]
    encode_state(d)


@pytest.mark.parametrize("spec, word", [
    ([], "object"), ({"wind": {}}, "unknown fault key"), ({"gps": {"mode": "bad"}}, "gps.mode"),
    ({"gps": {"noise_scale": -1}}, "noise_scale"), ({"gps": {"fix_type": 2.5}}, "integer"),
    ({"gps": {"satellites": True}}, "satellites"), ({"mag": {"disturbance_gauss": [1, 2]}}, "3"),
    ({"mag": {"frame": "ned"}}, "mag.frame"), ({"baro": {"drift_m_per_s": float("nan")}}, "drift"),
    ({"imu": {"gyro_bias_step_rad_s": "x"}}, "gyro"), ({"clear": 1}, "clear"),
    ({"gps": "lost"}, "gps"), ({"baro": {"rate": 1}}, "baro.rate")])
def test_invalid_specs_raise_and_change_nothing(spec, word):
    f = FaultState()
    f.apply({"gps": {"mode": "lost"}}, 1.0)
    before = f.to_dict()
    with pytest.raises(FaultError, match=word):
        f.apply(spec, 2.0)
    assert f.to_dict() == before


def test_merge_clear_and_atomicity():
    f = FaultState()
    f.apply({"imu": {"gyro_bias_step_rad_s": [0.1, 0, 0]}}, 0.0)
    f.apply({"imu": {"accel_bias_step_m_s2": [0, 0, 1]}}, 0.0)        # merged, gyro kept
    assert f.imu.gyro_bias_step_rad_s == (0.1, 0.0, 0.0) and f.imu.accel_bias_step_m_s2[2] == 1
    f.apply({"imu": {"gyro_bias_step_rad_s": [0, 0, 0]}}, 0.0)
    assert f.imu is not None                                          # accel still stepped
    f.apply({"imu": {"clear": True}}, 0.0)
    assert f.imu is None
    f.apply({"gps": {"mode": "degraded"}, "mag": {"disturbance_gauss": [0.3, 0, 0]}}, 0.0)
    assert f.active() == ["gps", "mag"]
    with pytest.raises(FaultError):          # one bad section: nothing of the spec applies
        f.apply({"baro": {"offset_m": 3}, "imu": {"gyro_bias_step_rad_s": [1]}}, 0.0)
    assert f.baro is None
    f.apply({"clear": True}, 0.0)
    assert f.active() == []


def test_baro_error_rebases_continuously():
    f = FaultState()
    f.apply({"baro": {"drift_m_per_s": 0.5}}, 10.0)
    assert f.baro.error_m(14.0) == pytest.approx(2.0)
    f.apply({"baro": {"drift_m_per_s": 0.0}}, 14.0)                  # error frozen at 2 m
    assert f.baro.error_m(20.0) == pytest.approx(2.0)
    f.apply({"baro": {"offset_m": -1.0}}, 20.0)
    assert f.baro.error_m(30.0) == pytest.approx(-1.0)
    f.apply({"baro": {"clear": True}}, 30.0)
    assert f.baro is None


@pytest.mark.parametrize("text, t, spec", [
    ("gps.mode=lost@30", 30.0, {"gps": {"mode": "lost"}}),
    ("gps.noise_scale=3@1.5", 1.5, {"gps": {"noise_scale": 3}}),
    ("mag.disturbance_gauss=0.3,0,-0.1@10", 10.0, {"mag": {"disturbance_gauss": [0.3, 0.0, -0.1]}}),
    ("mag.frame=earth@0", 0.0, {"mag": {"frame": "earth"}}),
    ("baro.clear@60", 60.0, {"baro": {"clear": True}}),
    ("clear@90", 90.0, {"clear": True}),
    ("clear=true@9", 9.0, {"clear": True})])
def test_parse_fault_arg(text, t, spec):
    assert parse_fault_arg(text) == (t, spec)


@pytest.mark.parametrize("text, word", [
    ("gps.mode=lost", "@TIME"), ("gps.mode=lost@x", "bad time"), ("gps.mode=lost@-1", ">= 0"),
    ("gps=lost@1", "SECTION.FIELD"), ("gps.mode@1", "KEY=VALUE"), ("gps.mode=gone@1", "gps.mode"),
    ("foo.bar=1@1", "unknown fault key"), ("mag.disturbance_gauss=1,a,2@1", "vector")])
def test_parse_fault_arg_errors(text, word):
    with pytest.raises(FaultError, match=word):
        parse_fault_arg(text)


# -- effects through the simulator ------------------------------------------------------------
def test_gps_lost_delivers_nothing_then_recovers(os4):
    sim = Simulator(os4, seed=1)
    assert any("gps" in s["sensors"] for s in frames(sim, 1.0))
    sim.faults.apply({"gps": {"mode": "lost"}}, sim.time_s)
    assert not any("gps" in s["sensors"] for s in frames(sim, 2.0))
    sim.faults.apply({"gps": {"mode": "ok"}}, sim.time_s)
    back = frames(sim, 1.0)
    assert any("gps" in s["sensors"] for s in back)
    # fixes taken during the loss are not delivered late: the first one is taken after recovery
    first = next(s["sensors"]["gps"] for s in back if "gps" in s["sensors"])
    assert first["time_s"] >= back[0]["timestamp"] - 1.0 / RATE - 1e-9


def test_gps_degraded_scales_the_same_draws(os4):
    ok, bad = Simulator(os4, seed=2), Simulator(os4, seed=2)
    bad.faults.apply({"gps": {"mode": "degraded", "noise_scale": 4.0}}, 0.0)
    s_ok, s_bad = frames(ok, 4.0), frames(bad, 4.0)
    e_ok, e_bad = gps_errors(s_ok), gps_errors(s_bad)
    assert len(e_ok) == len(e_bad) >= 15
    assert np.allclose(e_bad, 4.0 * e_ok, atol=1e-6)          # same seeded stream, x k
    assert e_bad.std() > 3.0 * e_ok.std()
    fix = next(s["sensors"]["gps"] for s in s_bad if "gps" in s["sensors"])
    assert fix["fix_type"] == 2 and fix["satellites"] == 5
    assert fix["eph_m"] == pytest.approx(4.0 * os4.sensors["gps_noise_h_m"])
    # nothing else changed: other sensors bit-identical
    for a, b in zip(s_ok, s_bad):
        assert a["sensors"]["imu"] == b["sensors"]["imu"]
        assert a["sensors"].get("mag") == b["sensors"].get("mag")


def test_mag_disturbance_body_and_earth(os4):
    ref, body, earth = Simulator(os4, seed=3), Simulator(os4, seed=3), Simulator(os4, seed=3)
    body.faults.apply({"mag": {"disturbance_gauss": [0.3, 0.0, 0.0]}}, 0.0)
    earth.faults.apply({"mag": {"disturbance_gauss": [0.0, 0.0, 0.2], "frame": "earth"}}, 0.0)
    n = 0
    for r, b, e in zip(frames(ref, 0.5), frames(body, 0.5), frames(earth, 0.5)):
        if "mag" not in r["sensors"]:
            continue
        n += 1
        mr, mb, me = r["sensors"]["mag"], b["sensors"]["mag"], e["sensors"]["mag"]
        assert mb[0] - mr[0] == pytest.approx(0.3, abs=1e-12)
        assert mb[1:] == pytest.approx(mr[1:], abs=1e-12)
        qw, qx, qy, qz = r["quaternion"]              # earth: R^T (0, 0, 0.2)
        rt_d = [2 * (qx * qz - qw * qy), 2 * (qy * qz + qw * qx), 1 - 2 * (qx * qx + qy * qy)]
        assert [me[i] - mr[i] for i in range(3)] == pytest.approx([0.2 * v for v in rt_d],
                                                                  abs=1e-9)
    assert n >= 40


def test_baro_drift_grows_linearly(os4):
    ref, drift = Simulator(os4, seed=4), Simulator(os4, seed=4)
    frames(ref, 0.2)
    frames(drift, 0.2)
    t0 = drift.time_s
    drift.faults.apply({"baro": {"drift_m_per_s": 0.5, "offset_m": 1.0}}, t0)
    errs = []
    for r, d in zip(frames(ref, 2.0), frames(drift, 2.0)):
        if "baro" in r["sensors"]:
            errs.append((d["timestamp"] - t0, d["sensors"]["baro"]["alt_m"]
                         - r["sensors"]["baro"]["alt_m"]))
            assert d["sensors"]["baro"]["pressure_pa"] < r["sensors"]["baro"]["pressure_pa"]
    t, e = np.array(errs).T
    assert len(t) >= 90
    assert np.allclose(e, 1.0 + 0.5 * t, atol=1e-9)


def test_imu_bias_step_shifts_the_mean(os4):
    ref, step = Simulator(os4, seed=5), Simulator(os4, seed=5)
    gb, ab = [0.05, -0.02, 0.01], [0.5, 0.0, -0.3]
    step.faults.apply({"imu": {"gyro_bias_step_rad_s": gb, "accel_bias_step_m_s2": ab}}, 0.0)
    sr, ss = frames(ref, 1.0), frames(step, 1.0)
    g = np.array([s["sensors"]["imu"]["gyro"] for s in ss]) \
        - np.array([s["sensors"]["imu"]["gyro"] for s in sr])
    a = np.array([s["sensors"]["imu"]["accel"] for s in ss]) \
        - np.array([s["sensors"]["imu"]["accel"] for s in sr])
    assert np.allclose(g.mean(axis=0), gb, atol=1e-12) and np.allclose(g.std(axis=0), 0, atol=1e-12)
    assert np.allclose(a.mean(axis=0), ab, atol=1e-12)
    # the truth keys are unaffected
    assert sr[-1]["imu"] == ss[-1]["imu"]


def test_scheduled_faults_apply_at_their_time_and_reset_clears(os4):
    sim = Simulator(os4, seed=6)
    sim.faults.add_scheduled(0.5, {"gps": {"mode": "lost"}})
    sim.faults.add_scheduled(1.0, {"gps": {"mode": "ok"}})
    with pytest.raises(FaultError):
        sim.faults.add_scheduled(-1, {"gps": {"mode": "ok"}})
    with pytest.raises(FaultError):
        sim.faults.add_scheduled(2, {"gps": {"mode": "nope"}})
    st = frames(sim, 1.6)
    lost = [s["timestamp"] for s in st if 0.5 <= s["timestamp"] < 1.0 and "gps" in s["sensors"]]
    assert lost == []
    assert any("gps" in s["sensors"] for s in st if s["timestamp"] < 0.5)
    assert any("gps" in s["sensors"] for s in st if s["timestamp"] >= 1.0)
    assert sim.faults.applied == 2 and sim.faults.schedule == []
    sim.faults.apply({"mag": {"disturbance_gauss": [1, 0, 0]}}, sim.time_s)
    sim.reset()
    assert sim.faults.active() == []


def test_faulted_runs_are_deterministic(os4):
    def run():
        sim = Simulator(os4, seed=7)
        sim.faults.add_scheduled(0.2, {"gps": {"mode": "degraded"}, "baro": {"drift_m_per_s": 1}})
        sim.faults.add_scheduled(0.6, {"clear": True, "imu": {"gyro_bias_step_rad_s": [0, 0, 1]}})
        return [encode_state(s) for s in frames(sim, 1.0)]
    assert run() == run()
