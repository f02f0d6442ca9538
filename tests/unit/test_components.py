"""Airframe components (sitl/components) and their physics (simbridge/components) against
closed forms: the hinge geometry, servo order and PWM map, per-rotor models, and the
tricopter's tail-servo hinge in simbridge."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sitl.airframe import AirframeError, load_airframe
from sitl.components import hinge_angles, rot_about
from sitl.geometry import G
from simbridge.simulator import Simulator


@pytest.fixture(scope="module")
def tri():
    return load_airframe("tri")


def test_rot_about_is_rodrigues():
    rng = np.random.default_rng(1)
    for _ in range(10):
        a = rng.normal(size=3)
        a /= np.linalg.norm(a)
        q = rng.uniform(-3, 3)
        r = rot_about(a, q)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-14) and np.isclose(np.linalg.det(r), 1)
        assert np.allclose(r @ a, a, atol=1e-14)                      # the axis stays
        v = np.cross(a, rng.normal(size=3))                            # a vector across it
        assert math.isclose(np.dot(v, r @ v) / (v @ v), math.cos(q), abs_tol=1e-12)
        assert np.allclose(np.cross(v, r @ v) / (v @ v), math.sin(q) * a, atol=1e-12)


def test_tri_tail_servo_tilts_the_rear_thrust_to_yaw_right(tri):
    """Tail hinge axis (-1, 0, 0): a positive angle turns the rear thrust toward -y, which at
    x = -0.25 m gives a positive (nose-right) FRD yaw torque: tau_z = b W^2 l sin(q)."""
    (servo,) = tri.servos
    assert servo.axis.channel == 6 and tri.rotors[2].channel == 3 and tri.rotors[2].mount == "tail"
    q = math.radians(10.0)
    pos, ax = tri.rotor_poses([q])
    assert np.allclose(ax[2], (0.0, -math.sin(q), -math.cos(q)), atol=1e-15)
    assert np.allclose(ax[:2], [(0, 0, -1), (0, 0, -1)])
    b, d = tri.rotor.thrust_coeff_b, tri.rotor.drag_coeff_d
    col = tri.effectiveness_matrix([q])[:, 2]
    assert col[5] == pytest.approx(b * 0.25 * math.sin(q) + d * math.cos(q), rel=1e-12)
    assert col[1] == pytest.approx(-b * math.sin(q), rel=1e-12)


def test_tri_servo_pwm_map_is_arducopters_30_degrees(tri):
    pw = tri.servos[0].axis.pwm
    assert pw.angle_to_pwm(math.radians(30)) == pytest.approx(2000.0, abs=1e-9)
    assert pw.angle_to_pwm(math.radians(-30)) == pytest.approx(1000.0, abs=1e-9)
    assert pw.pwm_to_angle(1750.0) == pytest.approx(math.radians(15), abs=1e-12)
    assert pw.pwm_to_angle(0.0) == 0.0 and pw.pwm_to_angle(2500.0) == pytest.approx(math.radians(30))


def test_servo_order_is_ascending_channel_and_hinge_angles_inverts_it():
    bt = load_airframe("biotetra")
    assert [s.axis.channel for s in bt.servos] == list(range(4, 12))
    assert [(bt.hinges[s.hinge].name, s.axis.name) for s in bt.servos][:2] == \
        [("m1", "alpha"), ("m2", "alpha")]
    q = hinge_angles(bt.hinges, [0.1 * k for k in range(8)])
    assert q[0] == [0.4, 0.0] and q[3] == pytest.approx([0.7, 0.3])       # (beta, alpha)


def test_tri_hinge_wrench_in_simbridge_is_the_closed_form(tri):
    """No drag, no rotor inertia: with the tail at q and the rotors at W, the first frame's body
    acceleration is F/m and the angular acceleration J^-1 tau with the live-axis wrench of
    Airframe.effectiveness_matrix(q) (the servo's moving stage has its CoM on the pivot and the
    hub makes up the YAML's mass properties)."""
    af = dataclasses.replace(tri, body=dataclasses.replace(tri.body, drag_coeff_n_s2_m2=(0, 0, 0)))
    af = af.with_rotor_model(dataclasses.replace(af.rotor, rotor_inertia_kg_m2=0.0))
    q = math.radians(12.0)
    w = np.array([600.0, 640.0, 660.0])
    pwm = [0.0] * 16
    for r, x in zip(af.rotors, w):
        pwm[r.channel] = 1000.0 + 1000.0 * x / r.model.max_speed_rad_s
    pwm[6] = af.servos[0].axis.pwm.angle_to_pwm(q)
    sim = Simulator(af, physics_rate_hz=1000)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], quat=[1, 0, 0, 0],
                  omega_frd=[0, 0, 0], rotor_speeds=list(w), servo_angles=[q])
    s = sim.step_frame(pwm, 1000)
    wrench = af.effectiveness_matrix([q]) @ (w * w)
    # (the body turns by ~4e-6 rad within the frame: the RK4-averaged acceleration lags by that)
    assert np.allclose(s["imu"]["accel_body"], wrench[:3] / af.mass_kg, rtol=0, atol=1e-4)
    alpha = np.array(s["imu"]["gyro"]) / 0.001
    # about the hinge axis (body x) the servo is a stiff spring, not a weld: within the first
    # millisecond the moving stage does not yet turn with the body, J_xx - I_stage accelerates
    j = np.asarray(af.inertia_kg_m2) - [af.servos[0].axis.stage_inertia_kg_m2, 0.0, 0.0]
    assert np.allclose(alpha, wrench[3:] / j, rtol=2e-3, atol=1e-6)
    assert s["servos"][0] == pytest.approx(q, abs=1e-5)             # held (the same spring)


def test_rotors_may_use_different_models(tmp_path):
    """Lift and pusher propellers: per-rotor b, d, limits; af.rotor refuses to pick one."""
    p = tmp_path / "mixed.yaml"
    p.write_text("""inherit: os4x
name: mixed
rotor_models:
  pusher: {thrust_coeff_b: 1.0e-6, drag_coeff_d: 2.0e-8, motor_time_constant_s: 0.02,
           max_speed_rad_s: 900.0}
rotors:
  - {position_frd_m: [0.141421, 0.141421, 0.0], spin: 1, model: os4_prop}
  - {position_frd_m: [-0.141421, -0.141421, 0.0], spin: 1, model: os4_prop}
  - {position_frd_m: [0.141421, -0.141421, 0.0], spin: -1, model: os4_prop}
  - {position_frd_m: [-0.141421, 0.141421, 0.0], spin: -1, model: os4_prop}
  - {position_frd_m: [-0.3, 0.0, 0.0], axis_frd: [1, 0, 0], spin: 1, model: pusher}
""")
    af = load_airframe(str(p))
    assert af.rotors[4].model.name == "pusher" and af.rotors[0].model.name == "os4_prop"
    with pytest.raises(AirframeError):
        af.rotor
    e = af.effectiveness_matrix()
    assert e[0, 4] == pytest.approx(1.0e-6) and e[3, 4] == pytest.approx(-2.0e-8)
    assert af.max_thrust_n() == pytest.approx(4 * 3.79e-6 * 600 ** 2 + 1.0e-6 * 900 ** 2)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], rotor_speeds=[0, 0, 0, 0, 500.0])
    s = sim.step_frame([1000.0] * 4 + [1000.0 + 1000.0 * 500 / 900], 250)
    assert s["rpm"][4] == pytest.approx(500.0, rel=1e-9)
    assert s["imu"]["accel_body"][0] == pytest.approx(1.0e-6 * 500 ** 2 / af.mass_kg, rel=1e-3)
    assert s["velocity"][2] > 0                                  # falls: the pusher only pushes


def test_a_model_name_must_exist_and_two_models_need_names(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text("inherit: os4\nrotor_models:\n  other: {thrust_coeff_b: 1.0e-6, drag_coeff_d: "
                 "1.0e-8, motor_time_constant_s: 0.02, max_speed_rad_s: 900.0}\n")
    with pytest.raises(AirframeError, match=r"rotors\[0\]: missing 'model'"):
        load_airframe(str(p))
