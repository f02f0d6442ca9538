"""OS4 control laws in closed loop with the physics (one process, no sockets)."""
import math

import pytest

from autopilot.allocation.fixed_rotor_mixer import FixedRotorMixer
from autopilot.app.offline import OfflineLoop
from sitl.geometry import euler_to_quat, quat_to_euler
from autopilot.control.os4_attitude import os4_lyapunov
from autopilot.control.os4_controller import Os4Controller, os4_config_from_params
from autopilot.estimation.truth import TruthEstimator
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Setpoint, SetpointKind
from autopilot.app.sensor_frame import parse_state
from autopilot.vehicle_api import CopterMode
from sitl.airframe import load_airframe
from simbridge.simulator import Simulator
from sitl.geometry import G

RATE = 250
HOVER, RUN, FB = FlightPhase.HOVER, MotorState.RUN, ActuatorFeedback(0.0)


def _attitude_run(params: dict, seconds: float, q0, yaw_d=0.0):
    af = load_airframe("os4")
    p = ParamStore(load_schema())
    for k, v in params.items():
        assert p.set(k, v, persist=False)[0]
    ctl = Os4Controller(af, os4_config_from_params(p))
    mix = FixedRotorMixer(af)
    sim = Simulator(af, seed=1)
    w = af.hover_speed_rad_s()
    sim.set_state(pos_ned=(0, 0, -50.0), quat=q0, rotor_speeds=[w] * 4)
    est = TruthEstimator()
    out, st = mix.allocate(ctl.update(est.update(parse_state(sim.step_frame([1500] * 4, RATE), 0)),
                                      Setpoint(0, SetpointKind.IDLE)), HOVER, FB, RUN)
    vs = []
    z_hold = -50.0
    for i in range(int(seconds * RATE)):
        f = parse_state(sim.step_frame(out.pwm_us, RATE), i)
        e = est.update(f)
        sp = Setpoint(f.time_s, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0, 0, z_hold), yaw_rad=yaw_d)
        out, st = mix.allocate(ctl.update(e, sp, st), HOVER, FB, RUN)
        vs.append(os4_lyapunov(e.q_ned_frd, e.omega_frd_rad_s, 0.0, 0.0, yaw_d,
                               p["OS4_ATT_KP_RP"], p["OS4_ATT_KP_Y"]))
    return vs, f


def test_lyapunov_function_decreases_along_closed_loop_run():
    q0 = euler_to_quat(0.35, -0.25, 0.6)
    vs, f = _attitude_run({}, 4.0, q0)
    v0 = vs[0]
    rises = [b - a for a, b in zip(vs, vs[1:]) if b > a]
    # eq. 16: dV/dt <= 0; the first-order motor lag (not in the seed's model) may add tiny rises
    assert max(rises, default=0.0) < 0.01 * v0
    assert vs[-1] < 1e-3 * v0
    roll, pitch, yaw = quat_to_euler(f.q_ned_frd)
    assert abs(roll) < 0.01 and abs(pitch) < 0.01 and abs(yaw) < 0.01


def test_seed_gains_kp_1_converge_slowly_as_eq13_predicts():
    """kp = 1 is eq. 13/15 verbatim: a ~1 rad/s closed loop, still monotone in V."""
    q0 = euler_to_quat(0.2, 0.0, 0.0)
    k1 = 2 * 1.0 * 3.4e-3 / 0.20          # critical damping of phi'' = -e - (l k1/Ix) phi'
    vs, f = _attitude_run({"OS4_ATT_KP_RP": 1.0, "OS4_ATT_KP_Y": 1.0, "OS4_ATT_K1": k1,
                           "OS4_ATT_K2": k1, "OS4_ATT_K3": 2 * 6.6e-3}, 12.0, q0)
    assert max((b - a for a, b in zip(vs, vs[1:])), default=0) < 0.01 * vs[0]
    assert vs[RATE * 1] > 0.3 * vs[0]          # slow: after 1 s much error remains
    assert vs[-1] < 0.01 * vs[0]


def test_height_control_eq18_tracks_a_step():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(0.5)
    c = L.commander
    assert c.set_mode(CopterMode.GUIDED).result == 0
    assert c.arm().result == 0
    assert c.takeoff(5.0).result == 0
    z_target = c.home_ned[2] - 5.0            # take-off altitude is relative to home
    zs = []
    L.run_for(12.0, lambda f, _: zs.append(f.pos_ned_m[2]))
    assert min(zs) > z_target - 0.15           # overshoot below 15 cm
    assert zs[-1] == pytest.approx(z_target, abs=0.03)
    zs = []
    L.run_for(5.0, lambda f, _: zs.append(f.pos_ned_m[2]))
    assert max(abs(z - z_target) for z in zs) < 0.03


def test_hover_thrust_and_rotor_speed_in_closed_loop():
    af = load_airframe("os4")
    L = OfflineLoop(af)
    L.run_for(0.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(3.0)
    f = L.run_for(15.0)
    w_h = math.sqrt(af.mass_kg * G / (4 * af.rotor.thrust_coeff_b))
    for w in f.rotor_speed_rad_s:
        assert w == pytest.approx(w_h, rel=0.02)
    assert L.ap.controller.last_thrust_n == pytest.approx(af.mass_kg * G, rel=0.02)


def test_seed_mode_30hz_with_delays_still_hovers():
    L = OfflineLoop(load_airframe("os4"), params={"OS4_SEED_MODE": 1, "OS4_ATT_KP_RP": 16,
                                                  "OS4_ATT_K1": 0.12, "OS4_ATT_K2": 0.12})
    L.run_for(0.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(2.0)
    zs = []
    L.run_for(20.0, lambda f, _: zs.append(f.pos_ned_m[2]))
    assert abs(zs[-1] + 2.0) < 0.1
    # the controller only changes its output at 30 Hz
    ctl = L.ap.controller
    assert ctl.cfg.seed_mode and ctl.cfg.seed_hz == 30.0


def test_flight_on_the_complementary_estimator():
    """Sensor-based estimate (noisy IMU, baro, mag, 5 Hz GPS with latency) flies the same way."""
    L = OfflineLoop(load_airframe("os4"), params={"AHRS_EKF_TYPE": 0})
    assert L.ap.estimator.name == "complementary"
    L.run_for(2.0)
    c = L.commander
    assert c.set_mode(CopterMode.GUIDED).result == 0
    assert c.arm().result == 0, c.prearm_failures()
    c.takeoff(10.0)
    L.run_for(15.0)
    target = (c.home_ned[0], c.home_ned[1], c.home_ned[2] - 10.0)
    errs = []
    L.run_for(10.0, lambda f, _: errs.append(math.dist(f.pos_ned_m, target)))
    assert max(errs) < 1.5                      # GPS noise 0.3 m, baro 0.05 m
    c.set_guided_target((30.0, 0.0, target[2]), None, None, None, None)
    f = L.run_for(20.0)
    assert math.dist(f.pos_ned_m, (30.0, 0.0, target[2])) < 1.5


def test_drag_feed_forward_of_eq7_arrives_without_offset():
    """Seed 002 eq. 7 keeps F0 (body drag); with it the 5 m/s leg ends on the point."""
    # paper reproduction: the 5 cm end-point bound is the control law's, so the truth estimator
    # (AHRS_EKF_TYPE 10); on the default EKF the end point carries the GPS-aided estimate's error
    # (measured 8 cm)
    L = OfflineLoop(load_airframe("os4"), params={"AHRS_EKF_TYPE": 10})
    L.run_for(0.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(10.0)
    L.run_for(10.0)
    z = c.home_ned[2] - 10.0
    c.set_guided_target((50.0, 0.0, z), None, None, None, None)
    speeds = []
    f = L.run_for(20.0, lambda f, _: speeds.append(f.vel_ned_m_s[0]))
    assert max(speeds) == pytest.approx(c.p["WPNAV_SPEED"] / 100.0, rel=0.02)
    assert math.dist(f.pos_ned_m, (50.0, 0.0, z)) < 0.05


def test_controller_drag_model_matches_the_physics():
    from autopilot.control.position import body_drag_ned
    from simbridge.aero.drag import body_drag
    from sitl.geometry import rotate_frd_to_ned
    q = euler_to_quat(0.1, -0.2, 0.7)
    v_ned = (4.0, -2.0, 1.0)
    c = (0.01, 0.02, 0.03)
    w, x, y, z = q
    v_frd = rotate_frd_to_ned((w, -x, -y, -z), v_ned)
    expect = rotate_frd_to_ned(q, body_drag(*c, *v_frd))
    assert body_drag_ned(q, v_ned, c) == pytest.approx(expect, abs=1e-12)


def test_x_layout_flies_the_same_way():
    """os4x (rotors at 45 degrees, ArduPilot X order) through the same geometry-built mixer."""
    L = OfflineLoop(load_airframe("os4x"))
    L.run_for(0.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(10.0)
    L.run_for(12.0)
    z = c.home_ned[2] - 10.0
    c.set_guided_target((30.0, 20.0, z), None, None, None, None)
    f = L.run_for(20.0)
    assert math.dist(f.pos_ned_m, (30.0, 20.0, z)) < 0.05
