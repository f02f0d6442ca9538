"""Lifting surfaces in simbridge (simbridge/components/surfaces.py) against closed forms: a wing
panel's wrench read back from MuJoCo, sideslip symmetry of the tiltrotor, a flap in a rotor's
slipstream at zero airspeed (momentum theory), and an open-loop glide of the tiltrotor."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.geometry import G, euler_to_quat, quat_to_euler
from simbridge.aero.coefficients import SurfaceCoefficients
from simbridge.components.base import FrameInput
from simbridge.environment import atmosphere
from simbridge.simulator import Simulator

RHO = atmosphere.SEA_LEVEL_DENSITY

ONE_PANEL = """
name: panel
mass_kg: 2.0
inertia_kg_m2: [0.1, 0.2, 0.3]
rotor_models:
  p: {{thrust_coeff_b: 1.0e-5, drag_coeff_d: 2.0e-7, motor_time_constant_s: 0.02,
      max_speed_rad_s: 1200, radius_m: 0.1}}
rotors:
  - {{position_frd_m: [{rotor_x}, 0, 0], axis_frd: {axis}, spin: 1, channel: 4}}
aero_models:
  m: {{aspect_ratio: 6.0, cl0: 0.2, stall_deg: 14, cd0: 0.02, cm0: -0.04}}
surfaces:
  - name: wing
    position_frd_m: {pos}
    span_m: 0.6
    chord_m: 0.2
    incidence_deg: 1.5
    control: {{channel: 0, chord_fraction: 0.3, range_deg: [-30, 30]}}
"""


def panel_airframe(tmp_path, pos=(0.0, 0.0, 0.0), rotor_x=0.5, axis=(0, 0, -1)):
    p = tmp_path / "panel.yaml"
    p.write_text(ONE_PANEL.format(pos=list(pos), rotor_x=rotor_x, axis=list(axis)))
    return load_airframe(str(p))


def surface_wrench(sim, air, omega=(0.0, 0.0, 0.0), pwm=None):
    """The surfaces' wrench (FRD, at the CoM) for body-axis air velocity `air` after a frame's
    commands (`pwm`), straight from the component."""
    s = sim.parts["surfaces"]
    fr = FrameInput(pwm_us=pwm or [0.0] * 16, n=1, dt=0.001, frame_dt=0.001,
                    qpos=sim.data.qpos.tolist(), home_alt_m=sim.home.alt_amsl_m)
    s.begin_frame(fr)
    return np.array(s.substep(0, None, None, None, *omega, None, tuple(air)))


def test_panel_lift_drag_and_moment_read_back_from_mujoco(tmp_path):
    """Level flight at V = 15 m/s, body pitched by alpha = 4 deg, no gravity in the specific
    force: the IMU reads (L, D) / m and the pitch acceleration is the panel's moment / Iyy, with
    L = q S C_L(alpha + i), D = q S C_D (seed 002 eq. 2), M = q S c C_m (panel at the CoM)."""
    af = panel_airframe(tmp_path)
    sim = Simulator(af, physics_rate_hz=10000.0)
    a, v = math.radians(4.0), 15.0
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[v, 0, 0], quat=list(euler_to_quat(0, a, 0)),
                  omega_frd=[0, 0, 0], rotor_speeds=[0.0])
    s = sim.step_frame([0.0] * 16, 10000)
    w = af.component("surfaces")[0]
    cl, cd, cm = SurfaceCoefficients(w.model)(a + w.incidence_rad)
    q = 0.5 * atmosphere.density(sim.home.alt_amsl_m + 100.0) * v * v
    lift, drag = q * w.area_m2 * cl, q * w.area_m2 * cd
    # body axes: F_x = L sin a - D cos a, F_z = -L cos a - D sin a
    want = np.array([lift * math.sin(a) - drag * math.cos(a), 0.0,
                     -lift * math.cos(a) - drag * math.sin(a)]) / af.mass_kg
    np.testing.assert_allclose(s["imu"]["accel_body"], want, rtol=2e-4, atol=1e-6)
    pitch_acc = s["imu"]["gyro"][1] / 1e-4
    assert pitch_acc == pytest.approx(q * w.area_m2 * w.chord_m * cm / af.inertia_kg_m2[1],
                                      rel=2e-3)


def test_tiltrotor_sideslip_is_symmetric():
    """Sideslip +beta and -beta: the same lift, drag and pitching moment, side force, roll and
    yaw moments of opposite sign; sideslip to the right rolls left (dihedral) and yaws right
    into the wind (the fin: weathercock stability)."""
    sim = Simulator(load_airframe("tiltrotor"))
    v, a, b = 15.0, math.radians(3.0), math.radians(8.0)
    def air(beta):
        return (v * math.cos(a) * math.cos(beta), v * math.sin(beta), v * math.sin(a) * math.cos(beta))
    wp, wm = surface_wrench(sim, air(b)), surface_wrench(sim, air(-b))
    np.testing.assert_allclose(wp[[0, 2, 4]], wm[[0, 2, 4]], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(wp[[1, 3, 5]], -wm[[1, 3, 5]], rtol=1e-12, atol=1e-12)
    assert wp[1] < 0 and wp[3] < 0 and wp[5] > 0
    w0 = surface_wrench(sim, air(0.0))
    assert np.abs(w0[[1, 3, 5]]).max() < 1e-12


def test_rates_are_damped():
    """omega x r at the panels: roll rate -> opposing roll moment, pitch rate -> opposing pitch
    moment (the tail), yaw rate -> opposing yaw moment (the fin)."""
    sim = Simulator(load_airframe("tiltrotor"))
    air = (15.0, 0.0, 0.5)
    w0 = surface_wrench(sim, air)
    for k in range(3):
        om = [0.0, 0.0, 0.0]
        om[k] = 0.5
        assert surface_wrench(sim, air, om)[3 + k] - w0[3 + k] < -0.05


def test_flap_in_slipstream_pitches_at_zero_airspeed(tmp_path):
    """A tail-sitter's elevon: rotor thrust along +x (body forward = up in hover), the panel
    0.3 m behind it in its wake, no airspeed. Momentum theory: wake speed dV = sqrt(2T/(rho A)),
    the blown span 2 R/sqrt(2) of 0.6 m, the flap shifts alpha by tau delta: force and pitching
    moment exactly q_s S_b (C_L, C_D, C_m); none without thrust or without deflection's change."""
    af = panel_airframe(tmp_path, pos=(-0.1, 0.0, 0.0), rotor_x=0.2, axis=(1, 0, 0))
    sim = Simulator(af)
    wr = 900.0
    sim.set_state(pos_ned=[0, 0, -50.0], quat=list(euler_to_quat(0, math.pi / 2, 0)),
                  rotor_speeds=[wr])
    w = af.component("surfaces")[0]
    ctl = w.control
    pwm = [0.0] * 16
    pwm[0] = ctl.pwm.angle_to_pwm(math.radians(10.0))
    sim.parts["surfaces"].place(None, {"surface_angles": [math.radians(10.0)]})
    got = surface_wrench(sim, (0.0, 0.0, 0.0), pwm=pwm)
    rm = af.rotors[0].model
    t = rm.thrust_coeff_b * wr * wr
    dv = math.sqrt(2 * t / (RHO * math.pi * rm.radius_m ** 2))
    frac = 2 * rm.radius_m / math.sqrt(2) / w.span_m
    qs = 0.5 * RHO * dv * dv * w.area_m2 * frac
    cl, cd, cm = SurfaceCoefficients(w.model)(w.incidence_rad, math.radians(10.0), ctl.tau,
                                              ctl.cm_delta_per_rad)
    fx, fz = -qs * cd, -qs * cl                   # flow along the chord: alpha = 0
    my = -w.position_frd_m[0] * fz + qs * w.chord_m * cm
    np.testing.assert_allclose(got, [fx, 0.0, fz, 0.0, my, 0.0], rtol=1e-9, atol=1e-12)
    assert my < -0.05                             # trailing edge down: nose-down (about y)
    # trailing edge up: the opposite moment; no thrust: nothing
    sim.parts["surfaces"].place(None, {"surface_angles": [math.radians(-10.0)]})
    pwm[0] = ctl.pwm.angle_to_pwm(math.radians(-10.0))
    assert surface_wrench(sim, (0.0, 0.0, 0.0), pwm=pwm)[4] > 0.05
    sim.set_state(rotor_speeds=[0.0])
    assert np.abs(surface_wrench(sim, (0.0, 0.0, 0.0), pwm=pwm)).max() == 0.0


def test_flap_in_slipstream_turns_the_vehicle_in_simbridge(tmp_path):
    """The same in the full step loop: hovering on the rotor with the flap at +-10 deg, zero
    airspeed, the pitch rate after 0.1 s has the sign of the flap's moment (the panel's camber
    and incidence add a nose-down part to both)."""
    af = panel_airframe(tmp_path, pos=(-0.1, 0.0, 0.0), rotor_x=0.2, axis=(1, 0, 0))
    rates = []
    for d in (10.0, -10.0):
        sim = Simulator(af)
        sim.set_state(pos_ned=[0, 0, -50.0], quat=list(euler_to_quat(0, math.pi / 2, 0)),
                      rotor_speeds=[900.0])
        ctl = af.component("surfaces")[0].control
        pwm = [0.0] * 16
        pwm[0] = ctl.pwm.angle_to_pwm(math.radians(d))
        pwm[4] = 1000.0 + 1000.0 * 900.0 / 1200.0
        for _ in range(25):
            s = sim.step_frame(pwm, 250)
        rates.append(s["imu"]["gyro"][1])
    assert rates[0] < -0.05 and rates[1] > 0.005


def test_control_surface_servo_is_rate_limited():
    """A full aileron step: the deflection ramps at the servo's 400 deg/s, then settles with its
    20 ms lag on the commanded 20 deg (clamped to the range)."""
    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    pwm = [0.0] * 16
    pwm[0] = 2000.0
    s = sim.step_frame(pwm, 250)
    assert s["surfaces"][0] == pytest.approx(math.radians(400.0) * 0.004, rel=1e-9)
    for _ in range(50):
        s = sim.step_frame(pwm, 250)
    left, right = s["surfaces"][0], s["surfaces"][1]      # the Y lead: right reversed
    assert left == pytest.approx(math.radians(20.0), abs=1e-4)    # 0.17 s of 20 ms settling
    assert right == pytest.approx(-math.radians(20.0), abs=1e-4)


def test_tiltrotor_glides_at_its_lift_to_drag_ratio():
    """Rotors off, surfaces centred, launched level at 14 m/s: it settles into a steady glide
    (statically stable, trimmed by the tail incidence), descending at tan(gamma) = D / L of
    the aerodynamic force in the wind axes (the glide's closed form, L = W cos gamma), wings
    level, at the trim angle of attack the wing's C_L implies."""
    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -300.0], vel_ned=[14.0, 0, 0],
                  quat=list(euler_to_quat(0, math.radians(2.0), 0)), rotor_speeds=[0.0] * 4)
    pwm = [1500.0, 1500.0, 0.0, 1500.0] + [0.0] * 12
    track = []
    for k in range(250 * 60):
        s = sim.step_frame(pwm, 250)
        if k >= 250 * 45:
            track.append((s["position"], s["velocity"], s["quaternion"]))
    p0, p1 = np.array(track[0][0]), np.array(track[-1][0])
    glide_ratio = math.hypot(*(p1 - p0)[:2]) / (p1[2] - p0[2])
    gam = [math.atan2(t[1][2], math.hypot(t[1][0], t[1][1])) for t in track]
    assert max(gam) - min(gam) < math.radians(1.0)           # steady
    assert 5.0 < glide_ratio < 12.0
    # the aerodynamic force (surfaces + body drag F_0) along / across the air velocity, at the
    # samples of the last 15 s: its mean L/D is the glide ratio
    ld, lifts, alphas = [], [], []
    for pos, vel, quat in track[::125]:
        sim.set_state(pos_ned=pos, vel_ned=vel, quat=quat)
        rm = np.array(sim.data.xmat[1]).reshape(3, 3)
        air = rm.T @ np.array(vel)
        w = surface_wrench(sim, air, omega=tuple(sim.data.qvel[3:6]))
        f = rm @ (w[:3] - np.array(af.body.drag_coeff_n_s2_m2) * air * np.abs(air))
        vh = np.array(vel) / np.linalg.norm(vel)
        drag = -f @ vh
        lift = np.linalg.norm(f - (f @ vh) * vh)
        ld.append(lift / drag)
        lifts.append(lift)
        alphas.append(math.atan2(air[2], air[0]))
    assert glide_ratio == pytest.approx(np.mean(ld), rel=0.01)
    gamma = math.atan(1.0 / glide_ratio)
    assert np.mean(lifts) == pytest.approx(af.mass_kg * G * math.cos(gamma), rel=0.01)
    roll, pitch, _ = quat_to_euler(track[-1][2])
    assert abs(roll) < 1e-6
    # trim: the wing's linear C_L at the mean angle of attack carries the weight (the tail's
    # small load aside)
    wing = af.component("aero_models")["wing"]
    v2 = float(np.mean([np.dot(t[1], t[1]) for t in track]))
    q = 0.5 * atmosphere.density(sim.home.alt_amsl_m - p1[2]) * v2
    wing_area = sum(p.area_m2 for p in af.component("surfaces") if p.model is wing)
    assert np.mean(lifts) / (q * wing_area) == pytest.approx(
        wing.cl0 + wing.cl_alpha_per_rad * float(np.mean(alphas)), abs=0.06)


def test_wrench_is_finite_and_continuous_over_every_air_direction():
    """Air from any direction (a tumbling vehicle, a tail-sitter in hover wind), with rotors
    blowing and flaps deflected: the wrench is finite, zero with no air and no wake, continuous
    in the direction (no jump between neighbouring directions on a 2 deg grid), and scales with
    the square of the speed without slipstream."""
    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -50.0], rotor_speeds=[0.0] * 4)
    pwm = [1800.0, 1300.0, 0.0, 1650.0] + [0.0] * 12
    assert np.abs(surface_wrench(sim, (0.0, 0.0, 0.0), pwm=pwm)).max() == 0.0
    # Lipschitz bound of the coefficients (|dC/dalpha| < 15 /rad, test_aero_coefficients) on
    # every panel at q = rho 12^2 / 2, levers < 1 m: a 2 deg step moves the wrench less than
    # q S_total 15 (2 deg); at the worst step, a 0.02 deg step moves it 100 x less (no jump)
    step = math.radians(2.0)
    bound = 0.5 * 1.2 * 144.0 * sum(p.area_m2 for p in af.component("surfaces")) * 15.0 * step
    def wr(el, az):
        d = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        return surface_wrench(sim, 12.0 * d, pwm=pwm)
    worst, where = 0.0, None
    for el in np.radians(np.arange(-88.0, 89.0, 4.0)):
        row = np.array([wr(el, az) for az in np.radians(np.arange(-180.0, 181.0, 2.0))])
        assert np.isfinite(row).all()
        jumps = np.abs(np.diff(row, axis=0)).max(axis=1)
        k = int(np.argmax(jumps))
        if jumps[k] > worst:
            worst, where = jumps[k], (el, math.radians(-180.0 + 2.0 * k))
        assert jumps.max() < bound
    el, az = where
    fine = np.abs(wr(el, az + step / 100) - wr(el, az)).max()
    assert fine < worst / 50
    w1 = surface_wrench(sim, (10.0, 1.0, 2.0), pwm=pwm)
    w2 = surface_wrench(sim, (20.0, 2.0, 4.0), pwm=pwm)
    np.testing.assert_allclose(w2, 4.0 * w1, rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError):
        sim.set_state(surface_angles=[0.0])


@pytest.mark.parametrize("channel, axis", [(0, 3), (1, 4), (3, 5)])
def test_surface_pwm_senses_as_arduplane(channel, axis):
    """Above 1500 us: aileron rolls right, elevator pitches nose up, rudder yaws right (the YAML's
    PWM maps, ArduPilot's servo-function senses); below 1500 us the opposite; at 15 m/s."""
    sim = Simulator(load_airframe("tiltrotor"))
    sim.set_state(pos_ned=[0, 0, -50.0], rotor_speeds=[0.0] * 4)
    air = (15.0, 0.0, 0.5)
    out = {}
    for us in (1500.0, 1250.0, 1750.0):
        pwm = [1500.0, 1500.0, 0.0, 1500.0] + [0.0] * 12
        pwm[channel] = us
        for _ in range(200):                 # 0.2 s: let the servo reach the command
            w = surface_wrench(sim, air, pwm=pwm)
        out[us] = w[axis]
    assert out[1750.0] - out[1500.0] > 0.3 and out[1250.0] - out[1500.0] < -0.3


@pytest.mark.parametrize("body, match", [
    ("surfaces:\n  - {name: w, model: nope, position_frd_m: [0, 0, 0], span_m: 1, chord_m: 0.2}\n",
     r"surfaces\[0\]\.model: 'nope' is not in aero_models"),
    ("surfaces:\n  - {name: w, position_frd_m: [0, 0, 0], span_m: 1, chord_m: 0.2, colour: red}\n",
     r"surfaces\[0\]\.colour: unknown key"),
    ("surfaces:\n  - {name: w, position_frd_m: [0, 0, 0], span_m: 1, chord_m: 0.2,\n"
     "     control: {channel: 4}}\n", r"control channels \[4\] are rotor or hinge outputs"),
    ("surfaces:\n  - {name: w, position_frd_m: [0, 0, 0], span_m: 1, chord_m: 0.2,\n"
     "     normal_frd: [1, 0, 0]}\n", r"normal_frd: must be perpendicular"),
    ("aero_models:\n  m: {aspect_ratio: 6, stall_deg: 95}\n", r"stall_deg: must be below 90"),
    ("airspeed: {rate_hz: 0}\n", r"airspeed\.rate_hz: must be > 0"),
])
def test_surface_yaml_errors_name_the_key(tmp_path, body, match):
    from sitl.airframe import AirframeError
    base = ONE_PANEL.format(pos=[0, 0, 0], rotor_x=0.5, axis=[0, 0, -1])
    (tmp_path / "base.yaml").write_text(base)
    p = tmp_path / "bad.yaml"
    p.write_text("inherit: base.yaml\n" + body)
    with pytest.raises(AirframeError, match=match):
        load_airframe(str(p))
