"""Wind, turbulence, pitot and power for the aerodynamic airframes (issue #11): the surfaces see
the air-relative velocity; turbulence is seeded and deterministic with the configured statistics;
the pitot follows ArduPilot's ARSPD_ semantics (noise, unhealthy below a few m/s) into
SensorFrame.airspeed; the battery's power is the rotors' shaft power over the motor efficiency,
momentum theory with the inflow for rotors with a disc."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autopilot.app.sensor_frame import parse_state
from sitl.airframe import load_airframe
from sitl.geometry import G, euler_to_quat
from simbridge.environment import atmosphere
from simbridge.environment.wind import Wind, WindConfig
from simbridge.sensors.noise import NormalStream
from simbridge.simulator import Simulator
from tests.unit.test_aero_surfaces import surface_wrench


# -- wind -------------------------------------------------------------------------------------
def test_a_wing_in_steady_wind_lifts_as_in_flight():
    """Hovering in a 12 m/s head wind is, for the surfaces, flying at 12 m/s in still air: the
    same wrench (the air-relative velocity, seed 002 v^a = v - v^w)."""
    af = load_airframe("tiltrotor")
    a = Simulator(af, wind=WindConfig(steady_ned_m_s=(-12.0, 0.0, 0.0)))
    b = Simulator(af)
    for sim, vel in ((a, [0.0, 0.0, 0.0]), (b, [12.0, 0.0, 0.0])):
        sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=vel, quat=list(euler_to_quat(0, 0.05, 0)),
                      rotor_speeds=[0.0] * 4)
    sa = a.step_frame([0.0] * 16, 1000)
    sb = b.step_frame([0.0] * 16, 1000)
    np.testing.assert_allclose(sa["imu"]["accel_body"], sb["imu"]["accel_body"], rtol=1e-9,
                               atol=1e-12)
    assert sa["imu"]["accel_body"][2] < -0.3 * G               # the wing carries a third of the weight


def test_turbulence_is_seeded_deterministic_and_has_its_statistics():
    cfg = WindConfig(steady_ned_m_s=(3.0, 0.0, 0.0), turbulence_sigma_m_s=1.5,
                     turbulence_time_s=2.0)
    def run(seed, n):
        w = Wind(cfg, NormalStream(seed))
        return np.array([w.update(0.01) for _ in range(n)])
    a, b, c = run(4, 2000), run(4, 2000), run(5, 2000)
    assert np.array_equal(a, b)
    assert np.abs(a - c).max() > 0.5
    x = run(11, 200_000)                     # 2000 s = 1000 correlation times
    g = x - np.array(cfg.steady_ned_m_s)
    assert np.allclose(g.std(axis=0), 1.5, rtol=0.08)
    assert np.allclose(g.mean(axis=0), 0.0, atol=0.25)
    lag = 200                                # 2 s: e^-1
    rho = [np.corrcoef(g[:-lag, k], g[lag:, k])[0, 1] for k in range(3)]
    assert np.allclose(rho, math.exp(-1.0), atol=0.08)


def test_simulator_turbulence_replays_with_the_seed():
    af = load_airframe("tiltrotor")
    cfg = WindConfig(turbulence_sigma_m_s=1.0)
    def run(seed):
        sim = Simulator(af, seed=seed, wind=cfg)
        sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[14.0, 0, 0], rotor_speeds=[0.0] * 4)
        return [sim.step_frame([0.0] * 16, 250)["imu"]["accel_body"] for _ in range(100)]
    assert run(3) == run(3)
    assert run(3) != run(4)


# -- pitot ------------------------------------------------------------------------------------
def _pitot_run(vel, n=2000, alt=50.0, seed=1):
    af = load_airframe("tiltrotor")
    sim = Simulator(af, seed=seed)
    out = []
    for _ in range(n):
        sim.set_state(pos_ned=[0, 0, -alt], vel_ned=vel, quat=[1, 0, 0, 0], omega_frd=[0, 0, 0],
                      rotor_speeds=[0.0] * 4)
        s = sim.step_frame([0.0] * 16, 250)
        if "airspeed" in s["sensors"]:
            out.append(s["sensors"]["airspeed"])
    return af, sim, out


def test_pitot_pressure_noise_ratio_and_rate():
    """dP = V_eas^2 / ARSPD_RATIO + noise (sigma noise_pa) at 20 Hz; the driver's airspeed
    sqrt(ratio dP) is the equivalent airspeed (true airspeed x sqrt(rho / rho_0))."""
    af, sim, out = _pitot_run([15.0, 0.0, 0.0], n=5000, alt=500.0)
    cfg = af.component("airspeed")
    assert len(out) == pytest.approx(5000 / 250 * cfg.rate_hz, abs=1)
    dp = np.array([o["diff_pressure_pa"] for o in out])
    rho = atmosphere.density(sim.home.alt_amsl_m + 500.0)
    veas = 15.0 * math.sqrt(rho / atmosphere.SEA_LEVEL_DENSITY)
    assert dp.mean() == pytest.approx(veas ** 2 / cfg.ratio, abs=3 * cfg.noise_pa / math.sqrt(len(dp)))
    assert dp.std() == pytest.approx(cfg.noise_pa, rel=0.15)
    asp = np.array([o["airspeed_m_s"] for o in out[20:]])       # after the filter's start
    assert asp.mean() == pytest.approx(veas, abs=0.05)
    assert all(o["healthy"] for o in out)


def test_pitot_is_unhealthy_in_hover_and_in_reverse_flow():
    """At 0 m/s and in air from behind (below min_healthy_m_s = 3) the reading is noise and
    flagged unhealthy in every sample, at 2 m/s in nearly every one (dP 2 Pa against 2 Pa of
    noise, filtered as ArduPilot does); air from behind gives a negative dP, airspeed ~0."""
    for v in (0.0, -8.0):
        _, _, out = _pitot_run([v, 0.0, 0.0], n=2500)
        assert not any(o["healthy"] for o in out)
        assert max(o["airspeed_m_s"] for o in out) < 3.0
    _, _, out = _pitot_run([2.0, 0.0, 0.0], n=2500)
    assert np.mean([o["healthy"] for o in out]) < 0.02
    _, _, out = _pitot_run([-8.0, 0.0, 0.0], n=500)
    assert np.mean([o["diff_pressure_pa"] for o in out]) < -20.0


def test_pitot_reaches_the_sensor_frame():
    """sensors.airspeed -> SensorFrame.airspeed (AirspeedSample); ArduPilot's scalar "airspeed"
    key too; None without a pitot (os4) and for a malformed reading."""
    _, sim, _ = _pitot_run([15.0, 0.0, 0.0], n=1)
    s = sim.step_frame([0.0] * 16, 250)
    while "airspeed" not in s["sensors"]:
        s = sim.step_frame([0.0] * 16, 250)
    f = parse_state(s, 1)
    assert f.airspeed is not None and f.airspeed.healthy
    assert f.airspeed.airspeed_m_s == pytest.approx(s["airspeed"])
    assert f.airspeed.diff_pressure_pa == pytest.approx(s["sensors"]["airspeed"]["diff_pressure_pa"])
    s2 = dict(s, sensors={k: v for k, v in s["sensors"].items() if k != "airspeed"})
    assert parse_state(s2, 1).airspeed.airspeed_m_s == pytest.approx(s["airspeed"])
    bad = dict(s, sensors={**s["sensors"], "airspeed": {"airspeed_m_s": "x"}})
    assert parse_state(bad, 1).airspeed is None
    o = Simulator(load_airframe("os4")).step_frame([0.0] * 4, 250)
    assert "airspeed" not in o and parse_state(o, 1).airspeed is None


# -- power ------------------------------------------------------------------------------------
def _battery_power(sim, s, af):
    b = s["battery"]
    return (b["current"] - af.battery.avionics_current_a) * b["voltage"]


def test_hover_power_is_shaft_power_over_efficiency():
    """Hover, no wind: P_elec = sum d W^3 / eta (the rotor model's torque d W^2 times W) and the
    hover figure of merit is the 0.60 the YAML claims (ideal T^1.5 / sqrt(2 rho A) per rotor)."""
    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    w = af.hover_speed_rad_s()
    sim.set_state(pos_ned=[0, 0, -50.0], rotor_speeds=[w] * 4)
    pwm = [0.0] * 16
    for r in af.rotors:
        pwm[r.channel] = 1000.0 + 1000.0 * w / r.model.max_speed_rad_s
    s = sim.step_frame(pwm, 250)
    m = af.rotors[0].model
    shaft = 4 * m.drag_coeff_d * w ** 3
    # (rel 1e-4: the 1e-5 m/s the body moved in the frame is an axial inflow of its own)
    assert _battery_power(sim, s, af) == pytest.approx(shaft / af.battery.motor_efficiency, rel=1e-4)
    t = m.thrust_coeff_b * w * w
    rho = atmosphere.density(sim.home.alt_amsl_m + 50.0)
    ideal = 4 * t ** 1.5 / math.sqrt(2 * rho * math.pi * m.radius_m ** 2)
    assert ideal / shaft == pytest.approx(0.60, abs=0.02)
    assert s["battery"]["current"] * s["battery"]["voltage"] == pytest.approx(365.0, rel=0.05)


def test_forward_inflow_power_follows_momentum_theory():
    """Rotors tilted forward (s_0 = 90 deg) in 15 m/s of axial inflow at a cruise thrust: the
    power is d W^3 (V + v_i) / v_h (useful T V plus induced, at the hover figure of merit), many
    times the static d W^3 at that speed, still far below hover power. (The tiltrotor's rotors
    without their advance-ratio coefficients: thrust b W^2 at any inflow, tests/unit/
    test_rotor_advance.py has them.)"""
    af = load_airframe("tiltrotor")
    af = af.with_rotor_model(dataclasses.replace(af.rotors[0].model, thrust_advance=(0.0,) * 3,
                                                 torque_advance=(0.0,) * 3))
    sim = Simulator(af)
    w, v = 250.0, 15.0
    sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[v, 0, 0], rotor_speeds=[w] * 4,
                  servo_angles=[math.pi / 2] * 4)
    pwm = [0.0] * 16
    for r in af.rotors:
        pwm[r.channel] = 1000.0 + 1000.0 * w / r.model.max_speed_rad_s
    for h in af.servos:
        pwm[h.axis.channel] = h.axis.pwm.angle_to_pwm(math.pi / 2)
    sim.step_frame(pwm, 1000)
    p = sim.parts["rotors"].power_w()
    m = af.rotors[0].model
    wn = sim.parts["rotors"].speeds()
    rho = atmosphere.density(sim.home.alt_amsl_m - sim.data.qpos[2])
    rm = np.array(sim.data.xmat[1]).reshape(3, 3)
    air = rm.T @ np.array(sim.data.qvel[0:3])
    om = np.array(sim.data.qvel[3:6])
    pos, axes = af.rotor_poses(sim.parts["hinges"].current(sim.data.qpos.tolist()))
    want = 0.0
    for x, pk, ak in zip(wn, pos, axes):
        vax = max(0.0, float((air + np.cross(om, pk)) @ ak))
        assert vax == pytest.approx(v, rel=0.01)
        t = m.thrust_coeff_b * x * x
        vh = math.sqrt(t / (2 * rho * math.pi * m.radius_m ** 2))
        vi = -vax / 2 + math.sqrt(vax ** 2 / 4 + vh ** 2)
        want += m.drag_coeff_d * x ** 3 * (vax + vi) / vh
    assert p == pytest.approx(want, rel=1e-9)
    static = sum(m.drag_coeff_d * x ** 3 for x in wn)
    assert p > 5 * static
    thrust = sum(m.thrust_coeff_b * x * x for x in wn)
    assert p > thrust * vax                                   # at least the useful power
    assert p < 0.35 * 4 * m.drag_coeff_d * af.hover_speed_rad_s() ** 3


def test_discrete_gust_is_one_minus_cosine_and_replays():
    """A 1-cosine gust of 6 m/s east from t = 1 s over 2 s: zero before and after, the peak at
    its middle, half at a quarter, on top of the steady wind; reset() replays it; the CLI parses
    --gust N,E,D@T[:DURATION]."""
    from simbridge.cli import parse_args
    from simbridge.environment.wind import Gust
    cfg = WindConfig(steady_ned_m_s=(2.0, 0.0, 0.0), gusts=(Gust(1.0, 2.0, (0.0, 6.0, 0.0)),))
    w = Wind(cfg, NormalStream(0))
    seq = [w.update(0.01) for _ in range(400)]                   # frame k: mid time (k + 0.5) 0.01
    t = (np.arange(400) + 0.5) * 0.01
    e = np.array([s[1] for s in seq])
    want = np.where((t >= 1.0) & (t <= 3.0), 3.0 * (1.0 - np.cos(np.pi * (t - 1.0))), 0.0)
    np.testing.assert_allclose(e, want, atol=1e-12)
    assert all(s[0] == 2.0 for s in seq)
    w.reset()
    assert [w.update(0.01) for _ in range(400)] == seq
    a = parse_args(["--gust", "0,6,0@1:2", "--gust=-3,0,1@5"])     # "=": a negative first
    assert a.gust == [Gust(1.0, 2.0, (0.0, 6.0, 0.0)), Gust(5.0, 2.0, (-3.0, 0.0, 1.0))]
    with pytest.raises(SystemExit):
        parse_args(["--gust", "0,6@1"])
