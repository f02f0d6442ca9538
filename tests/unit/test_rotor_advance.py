"""Advance-ratio rotor model (issue #11 item 5, notes VTOL_NOTES.md 3.5): thrust b W^2 C_T(J)/C_T(0)
and torque d W^2 C_Q(J)/C_Q(0) with J = V_axial/(n D), power = torque x speed; without
coefficients (every airframe but the tiltrotor) the static model at any inflow. And the figure the
issue asks for: cruise against hover electrical power of the tiltrotor, force-trimmed level flight."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.optimize import fsolve

from simbridge.actuators.rotors import RotorSet, advance_factor, advance_ratio
from simbridge.simulator import Simulator
from sitl.airframe import load_airframe
from sitl.geometry import euler_to_quat


def _pwm(af, w, tilt):
    pwm = [0.0] * 16
    for r in af.rotors:
        pwm[r.channel] = 1000.0 + 1000.0 * w / r.model.max_speed_rad_s
    for h in af.servos:
        pwm[h.axis.channel] = h.axis.pwm.angle_to_pwm(tilt)
    for c in (0, 1, 3):                                   # ailerons, elevator, rudder centred
        pwm[c] = 1500.0
    return pwm


def _no_aero(af):
    """The tiltrotor without wing, tails and body drag: the rotors' wrench alone."""
    more = {k: v for k, v in af.more.items() if k not in ("surfaces", "aero_models")}
    return dataclasses.replace(af, more=more,
                               body=dataclasses.replace(af.body, drag_coeff_n_s2_m2=(0, 0, 0)))


def test_tiltrotor_coefficients_fall_to_zero_thrust_and_stay_below_unit_efficiency():
    m = load_airframe("tiltrotor").rotors[0].model
    assert m.has_advance and not load_airframe("os4").rotor.has_advance
    js = np.linspace(0.0, 0.9, 91)
    ft = np.array([advance_factor(m.thrust_advance, j) for j in js])
    fq = np.array([advance_factor(m.torque_advance, j) for j in js])
    assert ft[0] == 1.0 and fq[0] == 1.0
    assert np.all(np.diff(ft[ft > 0]) < 0)                       # thrust falls monotonically
    j0 = js[np.argmax(ft <= 0.0)]
    assert 0.72 <= j0 <= 0.76                                    # zero thrust at J ~ 0.74 (10x5)
    assert np.all(ft >= 0) and np.all(fq >= 0)                   # floored: no windmilling
    # propulsive efficiency T V / (Q W) = J (b/d) D/(2 pi) C_T/C_Q < 1 wherever there is thrust
    eta = js * m.thrust_coeff_b / m.drag_coeff_d * 2 * m.radius_m / (2 * math.pi) * ft / np.where(
        fq > 0, fq, 1.0)
    assert eta.max() < 0.8 and eta.max() == pytest.approx(0.72, abs=0.02)
    assert js[np.argmax(eta)] == pytest.approx(0.6, abs=0.05)
    assert advance_ratio(-3.0, 700.0, 0.127) == 0.0              # descent side: static
    assert advance_ratio(15.0, 700.0, 0.127) == pytest.approx(math.pi * 15 / (700 * 0.127))


def _first_rotor_wrench(sim):
    """Patch the simulator to record the rotors' wrench of the next frame's first substep."""
    rp = sim.parts["rotors"]
    got = []
    i = [k for k, fn in enumerate(sim._subs) if getattr(fn, "__self__", None) is rp][0]

    def rec(*a):
        out = rp.substep(*a)
        got.append(out)
        return out
    sim._subs[i] = rec
    return got


@pytest.mark.parametrize("v", [0.0, 15.0])
def test_tilted_rotors_in_cruise_inflow_lose_thrust_and_torque_as_their_coefficients(v):
    """Rotors tilted forward (s_0 = 90 deg, axes along body x), 15 m/s axial inflow, two speeds:
    each rotor's thrust is b W^2 C_T(J)/C_T(0), its drag torque -s d W^2 C_Q(J)/C_Q(0) a (the only
    roll torque: the levers r x (T e_x) have none), the power sum d W^3 C_Q(J)/C_Q(0)."""
    af = _no_aero(load_airframe("tiltrotor"))
    sim = Simulator(af)
    m = af.rotors[0].model
    w = [720.0, 700.0, 640.0, 660.0]                  # CCW rotors 1, 2 faster than CW 3, 4
    sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[v, 0, 0], rotor_speeds=w,
                  servo_angles=[math.pi / 2] * 4)
    pwm = _pwm(af, 0.0, math.pi / 2)
    for r, x in zip(af.rotors, w):
        pwm[r.channel] = 1000.0 + 1000.0 * x / m.max_speed_rad_s
    got = _first_rotor_wrench(sim)
    sim.step_frame(pwm, 1000)
    fx, fy, fz, tx, ty, tz = got[0]
    j = [advance_ratio(v, x, m.radius_m) for x in w]
    ft = [advance_factor(m.thrust_advance, a) for a in j]
    fq = [advance_factor(m.torque_advance, a) for a in j]
    thrust = sum(m.thrust_coeff_b * x * x * f for x, f in zip(w, ft))
    assert fx == pytest.approx(thrust, rel=1e-6)
    assert abs(fy) < 1e-9 * thrust and abs(fz) < 1e-3 * thrust
    roll = -sum(r.spin * m.drag_coeff_d * x * x * f for r, x, f in zip(af.rotors, w, fq))
    assert tx == pytest.approx(roll, rel=1e-4)
    if v > 0:
        assert 0.30 < min(ft) < max(ft) < 0.45          # J 0.52-0.58: a third of the static thrust
        assert thrust < 0.45 * sum(m.thrust_coeff_b * x * x for x in w)
    p = sim.parts["rotors"].power_w()
    wn = sim.parts["rotors"].speeds()
    v_end = float(sim.data.qvel[0])                   # the frame's thrust sped the body up
    assert p == pytest.approx(sum(m.drag_coeff_d * x ** 3 * advance_factor(
        m.torque_advance, advance_ratio(v_end, x, m.radius_m)) for x in wn), rel=2e-5)


def test_fixed_rotor_plan_scales_thrust_and_drag_torque_apart():
    """RotorSet.plan_advance (fixed rotors): forces b W^2 ft a, torques b W^2 ft r x a -
    s d W^2 fq a; with unit factors it is `plan`."""
    os4 = load_airframe("os4")
    m = dataclasses.replace(os4.rotor, thrust_advance=(-0.5, -1.0, 0.0),
                            torque_advance=(0.5, -2.0, 0.0), radius_m=0.1)
    af = os4.with_rotor_model(m)
    w = [300.0, 320.0, 340.0, 360.0]
    a, b = RotorSet(af.rotors), RotorSet(af.rotors)
    a.reset(w)
    b.reset(w)
    np.testing.assert_allclose(a.plan_advance(w, 4, 1e-3, np.ones(4), np.ones(4)),
                               b.plan(w, 4, 1e-3), rtol=1e-12, atol=1e-15)
    ft, fq = np.array([0.9, 0.7, 0.5, 0.3]), np.array([1.0, 0.8, 0.6, 0.4])
    a.reset(w)
    row = np.array(a.plan_advance(w, 4, 1e-3, ft, fq)[0])
    f, t = np.zeros(3), np.zeros(3)
    for r, x, kt, kq in zip(af.rotors, w, ft, fq):
        ax, p = np.array(r.axis_frd), np.array(r.position_frd_m)
        f += m.thrust_coeff_b * x * x * kt * ax
        t += m.thrust_coeff_b * x * x * kt * np.cross(p, ax) - r.spin * m.drag_coeff_d * x * x * kq * ax
    np.testing.assert_allclose(row[0:3], f, rtol=1e-12)
    np.testing.assert_allclose(row[3:6], t, rtol=1e-10, atol=1e-12)


def test_cruise_power_against_hover_power_force_trimmed():
    """Level flight at 14 m/s with the rotors tilted forward: pitch and rotor speed solved so that
    the frame's mean acceleration is zero (lift = weight, thrust = drag), against hover at the same
    weight. The issue's target is cruise <= 0.35 x hover; the figure is in the assertion message."""
    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    v = 14.0

    def accel(x, power=False):
        theta, w = x
        sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[v, 0, 0], omega_frd=[0, 0, 0],
                      quat=list(euler_to_quat(0.0, theta, 0.0)), rotor_speeds=[w] * 4,
                      servo_angles=[math.pi / 2] * 4)
        v0 = sim.data.qvel[0:3].copy()
        s = sim.step_frame(_pwm(af, w, math.pi / 2), 250)
        a = (np.array(s["velocity"]) - v0) * 250.0
        if power:
            return s
        return [a[0], a[2]]
    x = fsolve(accel, [math.radians(4.0), 600.0], xtol=1e-8)
    assert np.abs(accel(x)).max() < 0.01
    theta, w = x
    s = accel(x, power=True)
    p_cruise = s["battery"]["voltage"] * (s["battery"]["current"] - af.battery.avionics_current_a)
    j = advance_ratio(v * math.cos(theta), w, af.rotors[0].model.radius_m)
    hov = Simulator(af)
    wh = af.hover_speed_rad_s()
    hov.set_state(pos_ned=[0, 0, -50.0], rotor_speeds=[wh] * 4)
    sh = hov.step_frame(_pwm(af, wh, 0.0), 250)
    p_hover = sh["battery"]["voltage"] * (sh["battery"]["current"] - af.battery.avionics_current_a)
    ratio = p_cruise / p_hover
    msg = (f"cruise {p_cruise:.1f} W at pitch {math.degrees(theta):.2f} deg, {w:.0f} rad/s, "
           f"J {j:.3f}; hover {p_hover:.1f} W; ratio {ratio:.3f}")
    print(msg)
    assert 0.5 < j < 0.74, msg                        # working near the efficiency peak
    assert p_hover == pytest.approx(4 * af.rotors[0].model.drag_coeff_d * wh ** 3
                                    / af.battery.motor_efficiency, rel=1e-3)
    assert ratio <= 0.35, msg
