"""simbridge physics against closed forms (OS4 seed 003 eq. 2, 4-10)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.geometry import G, quat_to_rot
from simbridge.actuators import RotorSet
from simbridge.model_builder import start_height_m
from simbridge.simulator import Simulator

RATE = 250


@pytest.fixture(scope="module")
def os4():
    return load_airframe("os4")


def no_drag(af):
    return dataclasses.replace(af, body=dataclasses.replace(af.body, drag_coeff_n_s2_m2=(0, 0, 0)))


def pwm_for(af, w):
    return [1000.0 + 1000.0 * w / af.rotor.max_speed_rad_s] * af.n_rotors


def ang_mom_world(state, inertia, h_body=(0.0, 0.0, 0.0)):
    r = np.array(quat_to_rot(*state["quaternion"])).reshape(3, 3)
    return r @ (np.asarray(inertia) * np.asarray(state["imu"]["gyro"]) + np.asarray(h_body))


def test_free_fall_from_100m(os4):
    sim = Simulator(no_drag(os4))
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0])
    for k in range(1, 501):
        s = sim.step_frame([1000] * 4, RATE)
        t = k / RATE
        assert s["timestamp"] == pytest.approx(t, abs=1e-9)
    drop = s["position"][2] + 100.0
    assert drop == pytest.approx(0.5 * G * t * t, rel=1e-4)
    assert s["velocity"][2] == pytest.approx(G * t, rel=1e-4)
    assert np.allclose(s["imu"]["accel_body"], 0.0, atol=1e-6)   # free fall: no specific force
    assert not s["on_ground"]


def test_hover_at_sqrt_mg_over_4b(os4):
    sim = Simulator(os4)
    w = np.sqrt(os4.mass_kg * G / (4 * os4.rotor.thrust_coeff_b))
    sim.set_state(pos_ned=[0, 0, -10.0], vel_ned=[0, 0, 0], rotor_speeds=[w] * 4)
    for _ in range(500):
        s = sim.step_frame(pwm_for(os4, w), RATE)
    assert np.allclose(s["position"], [0, 0, -10.0], atol=1e-6)
    assert np.allclose(s["velocity"], 0.0, atol=1e-6)
    assert np.allclose(s["imu"]["accel_body"], [0, 0, -G], atol=1e-6)
    assert np.allclose(s["imu"]["gyro"], 0.0, atol=1e-9)
    assert np.allclose(s["rpm"], w, rtol=1e-9)


def test_torque_free_rotation_conserves_angular_momentum(os4):
    af = dataclasses.replace(no_drag(os4), inertia_kg_m2=(3.4e-3, 5.0e-3, 6.6e-3))
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], omega_frd=[1.0, 0.2, 2.0])
    s = sim.step_frame([1000] * 4, RATE)
    l0 = ang_mom_world(s, af.inertia_kg_m2)
    worst = 0.0
    for _ in range(499):
        s = sim.step_frame([1000] * 4, RATE)
        worst = max(worst, np.linalg.norm(ang_mom_world(s, af.inertia_kg_m2) - l0))
    assert worst / np.linalg.norm(l0) < 1e-6
    e0 = 0.5 * np.dot(np.asarray(af.inertia_kg_m2) * [1.0, 0.2, 2.0], [1.0, 0.2, 2.0])
    om = np.asarray(s["imu"]["gyro"])
    assert 0.5 * np.dot(np.asarray(af.inertia_kg_m2) * om, om) == pytest.approx(e0, rel=1e-6)


def test_gyroscopic_torque_conserves_total_angular_momentum(os4):
    """All rotors spinning the same way, no drag torque: R (I omega + sum s J_r W a) is constant."""
    rotors = tuple(dataclasses.replace(r, spin=1) for r in os4.rotors)
    af = dataclasses.replace(no_drag(os4), rotors=rotors).with_rotor_model(
        dataclasses.replace(os4.rotor, drag_coeff_d=0.0))
    w = af.hover_speed_rad_s()
    h = np.array([0, 0, -4 * af.rotor.rotor_inertia_kg_m2 * w])   # s J_r W a, a = (0,0,-1)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], omega_frd=[0.5, -0.3, 0.1],
                  rotor_speeds=[w] * 4)
    s = sim.step_frame(pwm_for(af, w), RATE)
    l0 = ang_mom_world(s, af.inertia_kg_m2, h)
    for _ in range(250):
        s = sim.step_frame(pwm_for(af, w), RATE)
    l1 = ang_mom_world(s, af.inertia_kg_m2, h)
    assert np.linalg.norm(l1 - l0) / np.linalg.norm(l0) < 1e-5   # omega at mid-substep
    # and without the gyroscopic term the body would not precess like this:
    assert np.linalg.norm(np.asarray(s["imu"]["gyro"]) - [0.5, -0.3, 0.1]) > 0.1


def test_motor_step_reaches_63_percent_at_time_constant(os4):
    sim = Simulator(os4)
    sim.set_state(pos_ned=[0, 0, -50.0])
    wc, tau = 0.5 * os4.rotor.max_speed_rad_s, os4.rotor.motor_time_constant_s
    t, w = [0.0], [0.0]
    for k in range(1, 101):
        s = sim.step_frame([1500.0] * 4, 1000)
        t.append(k / 1000)
        w.append(s["rpm"][0])
    t_63 = np.interp(0.632 * wc, w, t)
    assert t_63 == pytest.approx(tau, rel=0.05)
    assert w[30] / wc == pytest.approx(1 - np.exp(-1), abs=1e-9)
    assert w[-1] < wc


def test_throttle_zero_stops_motor_and_saturation(os4):
    sim = Simulator(os4)
    sim.set_state(pos_ned=[0, 0, -50.0], rotor_speeds=[300.0] * 4)
    for _ in range(250):
        s = sim.step_frame([0, 1000, 2500, 2000], RATE)   # 0 us (unset) and 1000 us: stop
    assert s["rpm"][0] < 1e-6 and s["rpm"][1] < 1e-6
    assert s["rpm"][2] == pytest.approx(os4.rotor.max_speed_rad_s, rel=1e-6)
    assert s["rpm"][3] <= os4.rotor.max_speed_rad_s


def test_rest_on_gear_for_5s(os4):
    sim = Simulator(os4)
    z0 = start_height_m(os4)
    for _ in range(5 * RATE):
        s = sim.step_frame([1000] * 4, RATE)
        assert abs(s["position"][2] - z0) < 2e-3
    assert s["on_ground"]
    assert np.allclose(s["imu"]["accel_body"], [0, 0, -G], atol=1e-3)
    assert np.allclose(s["velocity"], 0.0, atol=1e-4)
    assert np.allclose(s["position"][:2], 0.0, atol=1e-6)


def test_drop_from_1m_lands_without_bounce(os4):
    sim = Simulator(os4)
    z0 = start_height_m(os4)
    sim.set_state(pos_ned=[0, 0, z0 - 1.0], vel_ned=[0, 0, 0])
    touched, max_up = False, 0.0
    for _ in range(3 * RATE):
        s = sim.step_frame([1000] * 4, RATE)
        touched = touched or s["on_ground"]
        if touched:
            max_up = max(max_up, -s["velocity"][2])
    assert touched and s["on_ground"]
    assert max_up < 0.05
    assert abs(s["position"][2] - z0) < 2e-3


@pytest.mark.parametrize("rotor, axis, sign", [(3, 0, +1), (1, 0, -1), (0, 1, +1), (2, 1, -1),
                                               (0, 2, +1), (1, 2, -1)])
def test_rotor_torque_signs_match_effectiveness_matrix(os4, rotor, axis, sign):
    """OS4 '+' numbering: 4 (left) -> +roll, 2 -> -roll, 1 (front) -> +pitch, 1/3 -> +yaw."""
    rs = RotorSet(os4.rotors)
    base = 350.0
    w = [base] * 4
    rs.reset(w)
    f0 = rs.plan(list(w), 1, 0.001)[0]
    w[rotor] += 20.0
    rs.reset(w)
    f1 = rs.plan(list(w), 1, 0.001)[0]
    dtau = np.subtract(f1[3:6], f0[3:6])
    assert np.sign(dtau[axis]) == sign
    if axis < 2:                                   # roll/pitch rotors don't cross-couple
        assert dtau[1 - axis] == pytest.approx(0.0, abs=1e-12)
    e = os4.effectiveness_matrix()
    assert np.allclose(f1[:6], e @ np.square(w), rtol=1e-12, atol=1e-15)


def test_roll_response_in_flight(os4):
    sim = Simulator(no_drag(os4))
    w = os4.hover_speed_rad_s()
    sim.set_state(pos_ned=[0, 0, -20.0], rotor_speeds=[w] * 4)
    pwm = pwm_for(os4, w)
    pwm[3] += 20.0
    for _ in range(25):
        s = sim.step_frame(pwm, RATE)
    p, q, r = s["imu"]["gyro"]
    assert p > 0.05 and abs(q) < 1e-3 * p   # q only from (Iz - Ix) p r / Iy
    assert r < 0   # rotor 4 spins -1: its extra drag torque yaws negative


def test_inertial_counter_torque_on_spin_up(os4):
    """Spinning up rotor 1 (spin +1, thrust axis -z): reaction -s J_r dW/dt a = +J_r dW/dt on z."""
    rs = RotorSet(os4.rotors)
    rs.reset([0.0] * 4)
    out = rs.plan([600.0, 0.0, 0.0, 0.0], 1, 0.001)[0]
    # drag torque -s d W^2 a is +z as well
    jr_term = os4.rotor.rotor_inertia_kg_m2 * (rs.speed[0] / 0.001)
    wm2 = (rs.speed[0] / 2) ** 2
    assert out[5] == pytest.approx(jr_term + os4.rotor.drag_coeff_d * wm2, rel=1e-9)
