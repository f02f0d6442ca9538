"""BioTetra physics in simbridge (seed 000 eq. 1-6, 16-18; issue #4 item 1): servo joints,
rotors on the moving modules, mass properties, momentum, motor failure, the link."""
from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace
import os
import re
import signal
import subprocess
import sys

import mujoco
import numpy as np
import orjson
import pytest

from sitl.airframe import load_airframe
from sitl.jsonlink import decode_state, pack_servo
from sitl.tilt_modules import GAMMA_RAD, angle_to_pwm, recover_tilt, tilt_direction, tilt_modules_of
from sitl.geometry import G, quat_to_rot
from simbridge.components.hinges import SERVO_VELOCITY_LOOP_S
from simbridge.model_builder import hub_inertial, mjcf_parts
from simbridge.simulator import Simulator
from tests.unit.simbridge_link_fixtures import client, exchange  # noqa: F401

RATE = 250


@pytest.fixture(scope="module")
def bt():
    return load_airframe("biotetra")


@pytest.fixture(scope="module")
def bti():
    return load_airframe("biotetra_ideal")


def quiet(af, rotor_inertia=None, thrust=None, drag=None):
    """No body drag; optionally other rotor constants."""
    rm = af.rotor
    rm = dataclasses.replace(
        rm, rotor_inertia_kg_m2=rm.rotor_inertia_kg_m2 if rotor_inertia is None else rotor_inertia,
        thrust_coeff_b=rm.thrust_coeff_b if thrust is None else thrust,
        drag_coeff_d=rm.drag_coeff_d if drag is None else drag)
    return dataclasses.replace(af.with_rotor_model(rm),
                               body=dataclasses.replace(af.body, drag_coeff_n_s2_m2=(0, 0, 0)))


def variant(tmp_path, alpha_servo=None, beta_servo=None):
    """biotetra with other alpha/beta servo specs on every module (a YAML that inherits
    biotetra)."""
    axes = {k: {"servo": v} for k, v in (("alpha", alpha_servo), ("beta", beta_servo)) if v}
    p = tmp_path / "bt_variant.yaml"
    p.write_text("inherit: biotetra\nname: bt_variant\nhinges: " + orjson.dumps(
        {f"m{i}": {"axes": axes} for i in range(1, 5)}).decode() + "\n")
    return load_airframe(str(p))


def pwm_for(af, w, alpha, beta):
    """16 channels: motor i at speed w[i], servos at alpha[i], beta[i] (sitl/tilt_modules.py)."""
    tm = tilt_modules_of(af)
    pwm = [0.0] * 16
    for i in range(tm.n):
        pwm[tm.motor_channels[i]] = 1000.0 + 1000.0 * w[i] / af.rotor.max_speed_rad_s
        pwm[tm.alpha_channels[i]] = angle_to_pwm(alpha[i])
        pwm[tm.beta_channels[i]] = angle_to_pwm(beta[i])
    return pwm


def hover_solution(af):
    """(W, alpha, beta): every module gives m g / 4 straight up (eq. 16 inverted)."""
    tm = tilt_modules_of(af)
    up = np.array([0.0, 0.0, -af.mass_kg * G / tm.n])          # FRD, level
    sol = [recover_tilt(tm.base_frd[i].T @ up) for i in range(tm.n)]
    w = [math.sqrt(f / af.rotor.thrust_coeff_b) for f, _, _ in sol]
    return w, [a for _, a, _ in sol], [b for _, _, b in sol]


def assembly(sim):
    """(mass, CoM in FRD from the body origin, inertia about the CoM in FRD) of all bodies."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    mass = float(m.body_mass[1:].sum())
    com = (m.body_mass[1:, None] * d.xipos[1:]).sum(axis=0) / mass
    j = np.zeros((3, 3))
    for b in range(1, m.nbody):
        r_b = d.ximat[b].reshape(3, 3)
        r = d.xipos[b] - com
        j += r_b @ np.diag(m.body_inertia[b]) @ r_b.T + m.body_mass[b] * (r @ r * np.eye(3)
                                                                          - np.outer(r, r))
    r0 = d.xmat[1].reshape(3, 3)
    return mass, r0.T @ (com - d.xpos[1]), r0.T @ j @ r0


def total_momentum(sim, s, af):
    """Angular momentum of the MuJoCo bodies (about their CoM) plus the rotors', world frame."""
    tm = tilt_modules_of(af)
    mujoco.mj_subtreeVel(sim.model, sim.data)
    r = np.array(quat_to_rot(*s["quaternion"])).reshape(3, 3)
    h = sum(tm.spin[i] * af.rotor.rotor_inertia_kg_m2 * s["rpm"][i]
            * tm.thrust_dir_frd(i, s["servos"][i], s["servos"][tm.n + i]) for i in range(tm.n))
    return sim.data.subtree_angmom[1] + r @ h


def _stages(tm):
    """Stage inertias of a module (the YAML's, above the model's minimum)."""
    return SimpleNamespace(alpha_inertia_kg_m2=tm.alpha_stage_inertia_kg_m2,
                           beta_inertia_kg_m2=tm.beta_stage_inertia_kg_m2)


def _servo_dof(sim, k):
    """qvel address of servo k (servo order: alpha_1..4, beta_1..4 = joints m1_alpha..m4_beta)."""
    name = f"m{k % 4 + 1}_{'alpha' if k < 4 else 'beta'}"
    return sim.model.jnt_dofadr[mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, name)]


def servo_reference(x0, target, rate, tc, t_end, dt=1e-5):
    """theta' = sat_rate((target - theta) / tc), finely integrated: the servo model."""
    x, out = x0, []
    for k in range(int(round(t_end / dt))):
        x += dt * max(-rate, min(rate, (target - x) / tc))
        out.append(x)
    return np.array(out), dt


# -- mass properties --------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["biotetra", "biotetra_ideal"])
def test_assembly_mass_and_inertia_equal_yaml(name):
    af = load_airframe(name)
    sim = Simulator(af)
    for angles in ([0.0] * 8, list(np.random.default_rng(4).uniform(-3, 3, 8))):
        sim.set_state(servo_angles=angles)
        mass, com, j = assembly(sim)
        assert mass == pytest.approx(af.mass_kg, rel=1e-12)
        assert np.allclose(com, 0.0, atol=1e-12)
        assert np.allclose(j, np.diag(af.inertia_kg_m2), rtol=0, atol=1e-12)


def test_hub_is_yaml_minus_moving_stages(bt, bti):
    tm = tilt_modules_of(bt)
    sim = Simulator(bt)
    m = sim.model
    assert m.njnt == 1 + 2 * tm.n and m.nu == 2 * tm.n          # free joint + 2 hinges/module
    moving = tm.alpha_stage_mass_kg + tm.beta_stage_mass_kg
    m_hub, com, j_hub = hub_inertial(bt, [mv for p in mjcf_parts(bt, 1e-3).values()
                                          for mv in p.moving])
    assert m.body_mass[1] == pytest.approx(bt.mass_kg - tm.n * moving, rel=1e-12)
    assert m_hub == pytest.approx(0.71) and np.allclose(com, 0.0, atol=1e-15)
    st = _stages(tm)
    # regular tetrahedron: sum_i (|p|^2 I - p p^T) = (8/3) l^2 I (seed Sec. II: isotropic)
    expect = bt.inertia_kg_m2[0] - moving * 8 / 3 * tm.arm_length_m ** 2 \
        - tm.n * (st.alpha_inertia_kg_m2 + st.beta_inertia_kg_m2)
    assert np.allclose(j_hub, expect * np.eye(3), atol=1e-15)
    assert Simulator(bti).model.njnt == 1                       # ideal: one rigid body


# -- the wrench on live axes ------------------------------------------------------------------
def test_mujoco_joints_turn_the_rotor_to_the_formula_axis(bt):
    """The model's kinematics and sitl/tilt_modules.py agree: with the joints at (alpha, beta)
    each rotor site's z axis (its thrust axis, in the alpha body) is thrust_dir_frd(i, a, b),
    and the hinge axes are beta_axis_frd(i), alpha_axis_frd(i, beta)."""
    tm = tilt_modules_of(bt)
    sim = Simulator(bt)
    m, d = sim.model, sim.data
    rng = np.random.default_rng(5)
    for _ in range(5):
        ang = rng.uniform(-3.1, 3.1, 8)
        sim.set_state(quat=[1, 0, 0, 0], servo_angles=ang)
        for i in range(4):
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"rotor{i}")
            z = d.site_xmat[sid].reshape(3, 3)[:, 2]
            assert np.allclose(z, tm.thrust_dir_frd(i, ang[i], ang[4 + i]), atol=1e-12)
            assert np.allclose(d.site_xpos[sid] - d.xpos[1], tm.positions_frd_m[i], atol=1e-12)
            ja = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"m{i + 1}_alpha")
            jb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"m{i + 1}_beta")
            assert np.allclose(d.xaxis[jb], tm.beta_axis_frd(i), atol=1e-12)
            assert np.allclose(d.xaxis[ja], tm.alpha_axis_frd(i, ang[4 + i]), atol=1e-12)


def _random_tilt_frame(af, seed: int):
    """One 1 kHz frame from a level rest with rotors and servos at a random (f, alpha, beta)
    set; returns (sim, state, alpha, beta, w, A u) with A = wrench_matrix(k2) (eq. 18) and
    u_i = f_i g(a_i, b_i) (eq. 16), the drag torque included."""
    tm = tilt_modules_of(af)
    rng = np.random.default_rng(seed)
    f = rng.uniform(0.5, 6.0, 4)
    alpha, beta = rng.uniform(-1.4, 1.4, 4), rng.uniform(-3.1, 3.1, 4)
    w = np.sqrt(f / af.rotor.thrust_coeff_b)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[0, 0, 0], quat=[1, 0, 0, 0],
                  omega_frd=[0, 0, 0], rotor_speeds=w, servo_angles=list(alpha) + list(beta))
    s = sim.step_frame(pwm_for(af, w, alpha, beta), 1000)
    u = np.concatenate([f[i] * tilt_direction(alpha[i], beta[i]) for i in range(4)])
    k2 = af.rotor.drag_coeff_d / af.rotor.thrust_coeff_b
    return sim, s, alpha, beta, w, tm.wrench_matrix(drag_ratio_k2=k2) @ u


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_closed_form_wrench_ideal_actuators(bti, seed):
    """Rotors at the speeds of a random (f, alpha, beta) set: body acceleration and angular
    acceleration are A u / M (eq. 18, 21-23) with A = wrench_matrix(k2), u_i = f_i g(a_i, b_i)
    (eq. 16), the drag torque included."""
    af = quiet(bti, rotor_inertia=0.0)
    sim, s, alpha, beta, w, wrench = _random_tilt_frame(af, seed)
    # the frame is one substep from a level rest: the force (world = body axes at the start)
    # and the torque (body axes) are held over it, so the accelerations are exact
    assert np.allclose(sim.data.qacc[:3] - [0, 0, G], wrench[:3] / af.mass_kg, rtol=1e-9,
                       atol=1e-9)
    assert np.allclose(sim.data.qacc[3:6], wrench[3:] / np.asarray(af.inertia_kg_m2),
                       rtol=1e-9, atol=1e-9)
    assert np.allclose(s["servos"], list(alpha) + list(beta), atol=1e-12)
    assert np.allclose(s["rpm"], w, rtol=1e-12)


def test_closed_form_force_with_servo_joints(bt):
    """With the joints, the CoM stays at the body origin: the body acceleration is exactly
    F / m; the angular acceleration is the rigid value up to the stages' own inertia (the
    servo carries them along through its velocity loop, ~0.8 % of J)."""
    af = quiet(bt, rotor_inertia=0.0)
    sim, s, alpha, beta, w, wrench = _random_tilt_frame(af, 7)
    assert np.allclose(sim.data.qacc[:3] - [0, 0, G], wrench[:3] / af.mass_kg, rtol=1e-9,
                       atol=1e-9)
    assert np.allclose(sim.data.qacc[3:6], wrench[3:] / np.asarray(af.inertia_kg_m2),
                       rtol=0.02, atol=1e-9)
    assert np.allclose(s["servos"], list(alpha) + list(beta), atol=1e-4)   # servos hold


@pytest.mark.parametrize("name", ["biotetra_ideal", "biotetra"])
def test_hover_at_level_with_all_thrust_vertical(name):
    """alpha, beta from recover_tilt(B_i^T m g / 4 up): alpha = 0 and beta_i = -+gamma (each
    axis turned back to the vertical by the gamma of eq. 2); the net wrench is zero (the drag
    torques of the alternating spins cancel), so the vehicle holds position and attitude."""
    af = load_airframe(name)
    w, alpha, beta = hover_solution(af)
    assert np.allclose(alpha, 0.0, atol=1e-12)
    assert np.allclose(beta, [-GAMMA_RAD, GAMMA_RAD, -GAMMA_RAD, GAMMA_RAD], atol=1e-12)
    sim = Simulator(af)
    sim.set_state(pos_ned=[1.0, 2.0, -10.0], vel_ned=[0, 0, 0], rotor_speeds=w,
                  servo_angles=alpha + beta)
    pwm = pwm_for(af, w, alpha, beta)
    for _ in range(2 * RATE):
        s = sim.step_frame(pwm, RATE)
    assert np.allclose(s["position"], [1.0, 2.0, -10.0], atol=1e-9)
    assert np.allclose(s["quaternion"], [1, 0, 0, 0], atol=1e-12)
    assert np.allclose(s["imu"]["accel_body"], [0, 0, -G], atol=1e-9)
    assert np.allclose(s["servos"], alpha + beta, atol=1e-12)


# -- servos -----------------------------------------------------------------------------------
@pytest.mark.parametrize("joint", [0, 4])           # alpha_1, beta_1
def test_servo_step_respects_rate_limit_and_time_constant(bt, joint):
    af = quiet(bt)
    tm = tilt_modules_of(af)
    spec = tm.alpha_servo if joint < 4 else tm.beta_servo
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0])      # free fall, rotors off
    target = math.radians(100.0)
    angles = [0.0] * 8
    angles[joint] = target
    pwm = pwm_for(af, [0.0] * 4, angles[:4], angles[4:])
    vadr = _servo_dof(sim, joint)
    got, rates = [], []
    for _ in range(RATE):
        s = sim.step_frame(pwm, RATE)
        got.append(s["servos"][joint])
        rates.append(sim.data.qvel[vadr])
    ref, dt = servo_reference(0.0, target, spec.max_rate_rad_s, spec.time_constant_s, 1.0)
    ref = ref[np.arange(1, RATE + 1) * int(round(1 / RATE / dt)) - 1]
    assert max(rates) <= spec.max_rate_rad_s * (1 + 1e-9)
    assert max(rates) > 0.99 * spec.max_rate_rad_s              # it does slew at the limit
    # the joint follows the model within the inner velocity loop's lag (R * tv)
    assert np.abs(np.array(got) - ref).max() < 1.2 * spec.max_rate_rad_s * SERVO_VELOCITY_LOOP_S
    assert got[-1] == pytest.approx(target, abs=1e-6)
    assert max(got) <= target + 1e-9                            # no overshoot
    others = [v for k, v in enumerate(s["servos"]) if k != joint]
    assert np.allclose(others, 0.0, atol=1e-6)


def test_servo_range_is_respected(tmp_path):
    af = variant(tmp_path, alpha_servo={"max_rate_deg_s": 400, "time_constant_s": 0.02,
                                        "range_deg": [-30, 30]})
    sim = Simulator(quiet(af))
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0])
    lo, hi = math.radians(-30), math.radians(30)
    peak = -1.0
    for cmd, end in ((math.radians(90), hi), (math.radians(-170), lo)):
        pwm = pwm_for(af, [0.0] * 4, [cmd, 0, 0, 0], [0.0] * 4)
        for _ in range(RATE):
            s = sim.step_frame(pwm, RATE)
            peak = max(peak, abs(s["servos"][0]))
        assert s["servos"][0] == pytest.approx(end, abs=1e-6)
    assert peak <= hi + 1e-9
    jid = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT, "m1_alpha")
    assert sim.model.jnt_limited[jid] and np.allclose(sim.model.jnt_range[jid], [lo, hi])


@pytest.mark.parametrize("name", ["biotetra", "biotetra_ideal"])
def test_continuous_servo_goes_the_short_way_and_reports_unwrapped(name):
    af = quiet(load_airframe(name))
    sim = Simulator(af)
    start = [0.0] * 4 + [math.radians(170), 0.0, 0.0, 0.0]
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], servo_angles=start)
    pwm = pwm_for(af, [0.0] * 4, [0.0] * 4, [math.radians(-170), 0.0, 0.0, 0.0])  # = 190 deg
    seen = []
    for _ in range(RATE):
        seen.append(sim.step_frame(pwm, RATE)["servos"][4])
    assert seen[-1] == pytest.approx(math.radians(190), abs=1e-6)
    assert all(b >= a - 1e-12 for a, b in zip(seen, seen[1:]))      # +20 deg, not -340 deg


def test_servo_swing_reacts_on_the_body_and_conserves_momentum(bt):
    """Rotors off, free-floating: swinging beta_1 turns the hub the other way about the hinge
    axis (L_total = 0: J omega_hub = -I_stage (omega_hub + qdot axis)); total angular
    momentum of hub + stages stays zero."""
    af = quiet(bt)
    tm = tilt_modules_of(af)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], omega_frd=[0, 0, 0])
    pwm = pwm_for(af, [0.0] * 4, [0.0] * 4, [math.pi / 2, 0.0, 0.0, 0.0])
    axis = tm.beta_axis_frd(0)
    st = _stages(tm)
    i_stage = st.alpha_inertia_kg_m2 + st.beta_inertia_kg_m2
    best = (0.0, None)
    for _ in range(RATE // 2):
        s = sim.step_frame(pwm, RATE)
        qd = sim.data.qvel[_servo_dof(sim, 4)]
        if qd > best[0]:
            best = (qd, np.array(s["imu"]["gyro"]))
        assert np.abs(total_momentum(sim, s, af)).max() < 1e-12
    qd, w = best
    about = w @ axis
    assert about < 0 and np.linalg.norm(w - about * axis) < 1e-9 * abs(about)
    assert about == pytest.approx(-i_stage * qd / (bt.inertia_kg_m2[0]), rel=0.02)
    assert abs(about) > 0.01                                    # visible: ~0.014 rad/s


@pytest.mark.parametrize("name", ["biotetra", "biotetra_ideal"])
def test_rotor_gyroscopic_torque_conserves_total_momentum(name):
    """Spinning rotors (thrust and drag made negligible) on swinging and turning modules: the
    body is thrown about by -omega x H - dH/dt (> 1 rad/s), while bodies + rotors keep their
    angular momentum (the impulses telescope: no drift)."""
    af = quiet(load_airframe(name), thrust=1e-14, drag=1e-16)
    sim = Simulator(af)
    w = 600.0
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], omega_frd=[0, 0, 0],
                  rotor_speeds=[w] * 4)
    l0, worst, spin = None, 0.0, 0.0
    for k in range(2 * RATE):
        t = k / RATE
        alpha = [3.0 * t, 0.8 * math.sin(5 * t), 0.0, 0.0]      # alpha_1 turns continuously
        beta = [1.2 * math.sin(3 * t), 0.0, 0.0, 0.0]
        s = sim.step_frame(pwm_for(af, [w] * 4, alpha, beta), RATE)
        lt = total_momentum(sim, s, af)
        l0 = lt if l0 is None else l0
        worst = max(worst, np.abs(lt - l0).max())
        spin = max(spin, np.abs(s["imu"]["gyro"]).max())
    assert spin > 1.0
    assert worst < 5e-6                     # of ~0.06 N m s exchanged (1.2e-6 measured)


# -- motor failure ----------------------------------------------------------------------------
def test_failed_motor_gives_zero_thrust(bti):
    af = quiet(bti)
    tm = tilt_modules_of(af)
    w, alpha, beta = hover_solution(af)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[0, 0, 0], rotor_speeds=w,
                  servo_angles=alpha + beta)
    pwm = pwm_for(af, w, alpha, beta)
    sim.step_frame(pwm, RATE)
    sim.faults.apply({"motor": {"instance": 2, "mode": "off"}}, sim.time_s)
    for _ in range(RATE // 10):
        s = sim.step_frame(pwm, RATE)
    assert s["rpm"][1] < 1e-9 and np.allclose([s["rpm"][k] for k in (0, 2, 3)], w[0], rtol=1e-9)
    f = af.rotor.thrust_coeff_b * np.array(s["rpm"]) ** 2
    force = sum(f[i] * tm.thrust_dir_frd(i, alpha[i], beta[i]) for i in range(4))
    # the world-frame specific force of the last substep is R_start F / m: its norm is exact
    # (the body turns under the unbalanced torque, so the body-axis value is only close)
    assert np.linalg.norm(sim.data.qacc[:3] - [0, 0, G]) == pytest.approx(
        np.linalg.norm(force) / af.mass_kg, rel=1e-9)
    assert np.allclose(s["imu"]["accel_body"], force / af.mass_kg, atol=0.05)
    assert sim.faults.to_dict()["motor"]["off"] == [2] and "motor" in sim.faults.active()
    sim.faults.apply({"motor": {"instance": 2, "mode": "ok"}}, sim.time_s)
    for _ in range(RATE // 10):
        s = sim.step_frame(pwm, RATE)
    assert s["rpm"][1] == pytest.approx(w[1], rel=1e-9)


def test_failed_motor_spins_down_with_the_motor_lag(bt):
    af = quiet(bt)
    w, alpha, beta = hover_solution(af)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -50.0], vel_ned=[0, 0, 0], rotor_speeds=w,
                  servo_angles=alpha + beta)
    sim.faults.apply({"motor": {"instance": 0, "mode": "off"}}, 0.0)     # 0 = all
    pwm = pwm_for(af, w, alpha, beta)
    s = sim.step_frame(pwm, RATE)
    tau = af.rotor.motor_time_constant_s
    assert np.allclose(s["rpm"], np.array(w) * math.exp(-1 / RATE / tau), rtol=1e-9)
    for _ in range(RATE):
        s = sim.step_frame(pwm, RATE)
    assert max(s["rpm"]) < 1e-6 * w[0]
    assert s["velocity"][2] > 9.0                                    # falling


def test_motor_fault_on_a_fixed_rotor_airframe():
    os4 = load_airframe("os4")
    runs = []
    for fault in (False, True):
        sim = Simulator(os4)
        if fault:
            sim.faults.apply({"motor": {"instance": 1, "mode": "off"}}, 0.0)
        for _ in range(50):
            s = sim.step_frame([1400.0] * 4, RATE)
        runs.append(s)
        assert "servos" not in s
    assert runs[1]["rpm"][0] == 0.0 and runs[1]["rpm"][1:] == runs[0]["rpm"][1:]


# -- the link ---------------------------------------------------------------------------------
def test_simbridge_cli_biotetra_over_the_link(client):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "simbridge", "--airframe", "biotetra", "--port",
                          "0", "--fault", "motor.off=3@0.5"], stderr=subprocess.PIPE,
                         stdout=subprocess.DEVNULL, text=True, env=env)
    try:
        line = p.stderr.readline()
        m = re.fullmatch(r"simbridge: biotetra listening on udp 127\.0\.0\.1:(\d+)\n", line)
        assert m, line
        addr = ("127.0.0.1", int(m.group(1)))
        af = load_airframe("biotetra")
        w, alpha, beta = hover_solution(af)
        beta[0] += 0.3
        pwm = pwm_for(af, [300.0] * 4, alpha, beta)[:12]     # 12 channels; stays on its gear
        for fc in range(1, 251):
            s = decode_state(exchange(client, addr, pack_servo(RATE, fc, pwm)))
        assert s["frame_count"] == 250 and len(s["rpm"]) == 4 and len(s["servos"]) == 8
        assert s["on_ground"] and np.allclose(s["servos"], alpha + beta, atol=1e-5)
        assert s["rpm"][2] < 1.0 and s["rpm"][0] == pytest.approx(300.0, rel=1e-6)
        ack = decode_state(exchange(client, addr, orjson.dumps({"fault": {}})))
        assert ack["fault_ack"]["motor"]["off"] == [3] and ack["fault_ack"]["active"] == ["motor"]
        p.send_signal(signal.SIGTERM)
        assert p.wait(5) == 0
    finally:
        p.kill()
        p.wait()
        p.stderr.close()
