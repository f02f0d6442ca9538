"""The arm component (issue #10 item 1): YAML section `arm` (sitl/components/arm.py), its MuJoCo
bodies, joints, motors and encoders (simbridge/components/arm.py), against closed forms and the
model for control (autopilot/control/hexarm/model.py): link masses and box inertias, joint
axes, the subtree CoM and the tip at known and random poses = p_c(r) and eq. 28, MuJoCo's mass
matrix = eq. 3's M0(r), torque limits and the DC-motor line, encoders in the state frame."""
from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from autopilot.app.sensor_frame import StateLineError, parse_state
from autopilot.control.hexarm.model import (ArmModelParams, com_offset_frd,
                                            com_offset_jacobian_frd, mass_matrix_base, tip_frd)
from simbridge.components.arm import motor_limits
from simbridge.simulator import Simulator
from sitl.airframe import AirframeError, load_airframe
from sitl.geometry import G, quat_to_matrix
from tests.unit.hexarm_mjcf import full_mass_matrix

RNG = np.random.default_rng(10)


def _quat(rng):
    q = rng.normal(size=4)
    return (q / np.linalg.norm(q)).tolist()


def _zero_g(af):
    """A copy of the airframe in a simulator without gravity and without ground contact."""
    sim = Simulator(af)
    sim.data.qvel[:] = 0.0
    sim.model.opt.gravity[:] = 0.0
    sim.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    return sim


# -- YAML -------------------------------------------------------------------------------------
def test_hexarm_yaml_is_the_notes_recommended_set():
    af = load_airframe("hexarm")
    arm = af.component("arm")
    assert arm.n == 2 and arm.shoulder_frd_m == (0.0, 0.0, 0.0)
    assert af.mass_kg == 1.2 and arm.mass_kg == pytest.approx(0.4)
    for link in arm.links:
        assert (link.mass_kg, link.length_m, link.box_m) == (0.2, 0.3, (0.05, 0.05))
        # solid box m/12 (w^2 + l^2): notes 1.9's (1.542e-3, 1.542e-3, 8.33e-5)
        assert link.inertia_kg_m2 == pytest.approx((1.5417e-3, 1.5417e-3, 8.3333e-5), rel=1e-4)
        j = link.joint
        assert j.range_rad == pytest.approx((-3.0, 3.0), abs=1e-5)
        assert (j.torque_limit_nm, j.rate_limit_rad_s, j.damping_nm_s_rad) == (2.0, 10.0, 0.01)
    assert arm.channels == (6, 7)
    assert set(arm.channels).isdisjoint(r.channel for r in af.rotors)
    ideal = load_airframe("hexarm_ideal")
    assert ideal.parameters["AHRS_EKF_TYPE"] == 10 and af.parameters["AHRS_EKF_TYPE"] == 3
    assert all(j.rate_limit_rad_s is None and j.torque_limit_nm == 50.0
               and j.encoder_noise_rad == 0.0 for j in ideal.component("arm").joints)
    assert load_airframe("hexa").component("arm") is None


def test_model_params_from_the_airframe():
    p = ArmModelParams.from_airframe(load_airframe("hexarm"))
    assert p.m0 == pytest.approx(0.8) and p.m == pytest.approx(1.2)
    assert p.J0 == (3.456e-3, 3.456e-3, 6.728e-3)
    assert (p.m1, p.m2, p.l1, p.l2) == (0.2, 0.2, 0.3, 0.3)
    assert p.J1 == pytest.approx((1.5417e-3, 1.5417e-3, 8.3333e-5), rel=1e-4)
    with pytest.raises(ValueError, match="no arm"):
        ArmModelParams.from_airframe(load_airframe("hexa"))


def test_hover_thrust_is_the_total_weight_inside_fig3_band():
    """Closed form: hover thrust = (m0 + m1 + m2) g = 11.77 N, inside Fig. 3's 11-13 N axis;
    the rotors' hover speed gives exactly that thrust."""
    af = load_airframe("hexarm")
    u = af.mass_kg * G
    assert u == pytest.approx(11.768, abs=1e-3) and 11.0 <= u <= 13.0
    w = af.hover_speed_rad_s()
    assert sum(r.model.thrust_coeff_b * w * w for r in af.rotors) == pytest.approx(u, rel=1e-12)
    assert w < 0.9 * af.rotors[0].model.max_speed_rad_s


def _write(tmp_path, text):
    p = tmp_path / "bad.yaml"
    p.write_text("inherit: hexarm\nname: bad\n" + text)
    return p


LINK = ("arm:\n  links:\n    - name: a\n      mass_kg: 0.2\n      length_m: 0.3\n"
        "      box_m: [0.05, 0.05]\n      joint:\n{joint}")
JOINT = ("        range_deg: [-90, 90]\n        torque_limit_nm: 1.0\n        channel: 6\n")


@pytest.mark.parametrize("text, match", [
    (LINK.format(joint=JOINT + "        stiffness: 3\n"),
     r":13: arm\.links\[0\]\.joint\.stiffness: unknown key"),
    (LINK.format(joint=JOINT.replace("torque_limit_nm: 1.0", "torque_limit_nm: 0")),
     r"arm\.links\[0\]\.joint\.torque_limit_nm: must be > 0"),
    (LINK.format(joint=JOINT.replace("[-90, 90]", "[10, 90]")),
     r"arm\.links\[0\]\.joint\.range_deg: must contain 0"),
    (LINK.format(joint=JOINT.replace("[-90, 90]", "[90, -90]")),
     r"arm\.links\[0\]\.joint\.range_deg: must be \[lo, hi\]"),
    (LINK.format(joint=JOINT.replace("channel: 6", "channel: 2")),
     r"arm\.links: joint channels must be distinct and not used by rotors"),
    (LINK.format(joint=JOINT).replace("[0.05, 0.05]", "[0.05, 0]"),
     r"arm\.links\[0\]\.box_m: widths must be > 0"),
    (LINK.format(joint=JOINT).replace("mass_kg: 0.2", "mass: 0.2"),
     r"arm\.links\[0\]: missing 'mass_kg'"),
    (LINK.format(joint=JOINT + "        pwm: {center_us: 1500, us_per_rad: 3}\n"),
     r"arm\.links\[0\]\.joint\.pwm\.us_per_rad: unknown key"),
    ("arm:\n  links: []\n", r"arm\.links: an arm needs at least one link"),
    ("arm:\n  shoulder: [0, 0, 0]\n", r"arm\.shoulder: unknown key"),
])
def test_arm_yaml_errors_name_file_line_and_key(tmp_path, text, match):
    p = _write(tmp_path, text)
    with pytest.raises(AirframeError, match=match) as e:
        load_airframe(str(p))
    assert str(e.value).startswith(f"{p}:")


def test_a_one_link_arm_is_an_arm_but_not_the_hexarm_model(tmp_path):
    p = _write(tmp_path, LINK.format(joint=JOINT))
    af = load_airframe(str(p))
    assert af.component("arm").n == 1
    sim = Simulator(af)
    assert len(sim.step_frame([0.0] * 16, 250)["joints"]["angle"]) == 1
    with pytest.raises(ValueError, match="2 links"):
        ArmModelParams.from_airframe(af)


# -- MJCF -------------------------------------------------------------------------------------
def test_mjcf_bodies_joints_and_mass_bookkeeping():
    af = load_airframe("hexarm")
    sim = Simulator(af)
    m = sim.model
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n)
           for n in ("vehicle", "arm_upper", "arm_fore")]
    assert m.body_mass[ids].tolist() == pytest.approx([0.8, 0.2, 0.2], abs=1e-12)
    assert m.body_mass[1:].sum() == pytest.approx(1.2, abs=1e-12)
    # base: CoM at the body origin, the YAML's inertia (principal, axes = FRD)
    assert np.abs(m.body_ipos[ids[0]]).max() < 1e-15
    assert sorted(m.body_inertia[ids[0]]) == pytest.approx(sorted(af.inertia_kg_m2), rel=1e-12)
    for b, link in zip(ids[1:], af.component("arm").links):
        assert m.body_ipos[b].tolist() == pytest.approx([0.0, 0.0, 0.15], abs=1e-15)
        assert m.body_inertia[b].tolist() == pytest.approx(list(link.inertia_kg_m2), rel=1e-12)
    for name in ("arm_upper", "arm_fore"):
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE
        assert m.jnt_axis[j].tolist() == [0.0, -1.0, 0.0]      # body lateral axis, seed's r
        assert m.jnt_range[j].tolist() == pytest.approx([-3.0, 3.0], abs=1e-5)
        assert m.dof_damping[m.jnt_dofadr[j]] == 0.01
    assert m.nu == 2 and m.actuator_trntype.tolist() == [mujoco.mjtTrn.mjTRN_JOINT] * 2


@pytest.mark.parametrize("r, pc_expected", [
    ((0.0, 0.0), (0.0, 0.0, (0.2 * 0.15 + 0.2 * 0.45) / 1.2)),          # hanging: 0.1 m below
    ((-math.pi / 2, 0.0), (0.1, 0.0, 0.0)),                              # straight forward
    ((math.pi / 2, 0.0), (-0.1, 0.0, 0.0)),                              # r1 > 0 swings aft
    ((-math.pi / 2, math.pi / 2), ((0.2 * 0.15 + 0.2 * 0.3) / 1.2, 0.0, 0.2 * 0.15 / 1.2)),
])
def test_subtree_com_at_known_poses(r, pc_expected):
    """MuJoCo's whole-vehicle CoM from the base CoM at known poses: the closed form and the
    model's p_c(r)."""
    sim = _zero_g(load_airframe("hexarm"))
    sim.set_state(pos_ned=[0, 0, -10.0], quat=[1, 0, 0, 0], joint_angles=list(r))
    com = sim.data.subtree_com[1] - sim.data.xpos[1]
    assert com.tolist() == pytest.approx(list(pc_expected), abs=1e-12)
    p = ArmModelParams.from_airframe(sim.af)
    assert com_offset_frd(p, r).tolist() == pytest.approx(list(pc_expected), abs=1e-12)


def test_subtree_com_tip_and_mass_matrix_match_the_model_at_random_poses():
    """At random attitudes and poses: subtree CoM = x0 + R p_c(r) (1e-12), the tip site = x0 +
    R tip_frd(r) (eq. 28, 1e-12), and MuJoCo's mass matrix of simbridge's model = eq. 3's M0(r)
    in (omega0, v0, rdot) coordinates (qvel = T xi0, M0 = T' M_mj T; 1e-9)."""
    af = load_airframe("hexarm")
    p = ArmModelParams.from_airframe(af)
    sim = _zero_g(af)
    tip = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "arm_tip")
    for _ in range(20):
        r = RNG.uniform(-3.0, 3.0, size=2)
        x0 = RNG.normal(size=3) - [0, 0, 20.0]
        q = _quat(RNG)
        sim.set_state(pos_ned=x0.tolist(), quat=q, joint_angles=r.tolist())
        R = quat_to_matrix(tuple(q))
        d = sim.data
        assert np.abs(d.subtree_com[1] - (x0 + R @ com_offset_frd(p, r))).max() < 1e-12
        assert np.abs(d.site_xpos[tip] - (x0 + R @ tip_frd(p, r))).max() < 1e-12
        M = full_mass_matrix(sim.model, d)
        T = np.zeros((8, 8))
        T[0:3, 3:6] = R
        T[3:6, 0:3] = np.eye(3)
        T[6:, 6:] = np.eye(2)
        assert np.abs(T.T @ M @ T - mass_matrix_base(p, r)).max() < 1e-9


# -- motors -----------------------------------------------------------------------------------
def test_motor_limits_follow_the_dc_motor_line():
    assert motor_limits(2.0, None, 50.0) == (-2.0, 2.0)
    assert motor_limits(2.0, 10.0, 0.0) == (-2.0, 2.0)
    assert motor_limits(2.0, 10.0, 5.0) == pytest.approx((-2.0, 1.0))     # half speed: half drive
    assert motor_limits(2.0, 10.0, -5.0) == pytest.approx((-1.0, 2.0))
    assert motor_limits(2.0, 10.0, 12.0) == pytest.approx((-2.0, 0.0))    # over speed: brake only
    # the physics' inlined substep applies exactly the command clamped to that line
    sim = Simulator(load_airframe("hexarm"))
    arm = sim.parts["arm"]
    qv = [0.0] * sim.model.nv
    for _ in range(200):
        c = RNG.uniform(-3.0, 3.0, size=2)
        w = RNG.uniform(-15.0, 15.0, size=2)
        arm.command = [min(2.0, max(-2.0, x)) for x in c]
        for va, x in zip(arm.vadr, w):
            qv[va] = float(x)
        arm.substep(0, None, qv, None, 0.0, 0.0, 0.0, None, None)
        for k in range(2):
            lo, hi = motor_limits(2.0, 10.0, w[k])
            assert arm.applied[k] == pytest.approx(min(hi, max(lo, arm.command[k])), abs=1e-12)
        assert list(sim.data.ctrl[:2]) == arm.applied


def _pwm(af, torques):
    pwm = [0.0] * 16
    for j, t in zip(af.component("arm").joints, torques):
        pwm[j.channel] = j.pwm.torque_to_pwm(t)
    return pwm


def test_joint_torque_is_clamped_to_the_stall_torque():
    """A 5 N m command on a 2 N m motor applies 2 N m (the PWM itself saturates at 2000 us =
    +2 N m); in zero g from rest the joint then accelerates at tau / I of the locked chain."""
    af = load_airframe("hexarm")
    arm = af.component("arm")
    no_line = dataclasses.replace(arm, links=tuple(dataclasses.replace(
        k, joint=dataclasses.replace(k.joint, rate_limit_rad_s=None)) for k in arm.links))
    af = dataclasses.replace(af, more={**af.more, "arm": no_line})    # stall torque only
    sim = _zero_g(af)
    sim.set_state(pos_ned=[0, 0, -10.0], quat=[1, 0, 0, 0], joint_angles=[0.0, 0.0])
    pwm = _pwm(af, [5.0, -1.0])
    assert pwm[6:8] == [2000.0, 1250.0]
    s = sim.step_frame(pwm, 250)
    assert s["joints"]["torque"] == pytest.approx([2.0, -1.0], abs=1e-12)
    # a raw PWM beyond the map (2500 us) is clamped too
    pwm[6] = 2500.0
    assert sim.step_frame(pwm, 250)["joints"]["torque"][0] == pytest.approx(2.0, abs=1e-12)
    # unset channel: no torque
    assert sim.step_frame([0.0] * 16, 250)["joints"]["torque"] == [0.0, 0.0]


def test_joint_rate_stays_below_the_no_load_speed():
    """Full torque for 2 s in zero g: the motor line caps the rate at 10 rad/s (the ideal
    airframe's unlimited motor overshoots it)."""
    for name, capped in (("hexarm", True), ("hexarm_ideal", False)):
        af = load_airframe(name)
        sim = _zero_g(af)
        sim.set_state(pos_ned=[0, 0, -10.0], quat=[1, 0, 0, 0], joint_angles=[-2.9, 0.0])
        pwm = _pwm(af, [2.0, 0.0])
        top = 0.0
        for _ in range(250):
            s = sim.step_frame(pwm, 250)
            top = max(top, abs(s["joints"]["rate"][0]))
            if s["joints"]["angle"][0] > 2.5:
                break
        if capped:
            assert 9.0 < top <= 10.0 + 0.05
        else:
            assert top > 10.5


def test_joint_motor_torque_reacts_on_the_base():
    """Internal torque: in zero g with no thrust, a joint torque leaves the total angular
    momentum about the CoM and the linear momentum at zero (within RK4's error) while base and
    arm turn apart."""
    af = load_airframe("hexarm_ideal")
    sim = _zero_g(af)
    sim.set_state(pos_ned=[0, 0, -10.0], vel_ned=[0, 0, 0], quat=[1, 0, 0, 0],
                  omega_frd=[0, 0, 0], joint_angles=[0.3, -0.5], rotor_speeds=[0.0] * 6)
    pwm = _pwm(af, [0.4, -0.2])
    for _ in range(100):
        s = sim.step_frame(pwm, 250)
    assert abs(s["imu"]["gyro"][1]) > 0.01                # the base turns
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    mujoco.mj_subtreeVel(m, d)
    v_arm = np.abs(d.qvel[6:]).max()
    assert v_arm > 0.1                                     # the joints move
    # RK4 at 1 ms (momentum is not a linear invariant of MuJoCo's coordinates): 1e-7 of the
    # joint speed here, ~300x less at 0.25 ms
    assert np.abs(d.subtree_linvel[1]).max() < 1e-6 * v_arm
    assert np.abs(d.subtree_angmom[1]).max() < 1e-6 * v_arm


# -- encoders ---------------------------------------------------------------------------------
def test_encoders_in_the_state_frame():
    """Ideal: the "joints" key is the true angle and rate; parse_state puts them in the
    SensorFrame. Realistic: white noise of the YAML's standard deviation."""
    af = load_airframe("hexarm_ideal")
    sim = _zero_g(af)
    sim.set_state(pos_ned=[0, 0, -10.0], joint_angles=[0.2, -0.4])
    s = sim.step_frame(_pwm(af, [0.05, 0.0]), 250)
    qa = [sim.data.qpos[sim.model.jnt_qposadr[j]] for j in (1, 2)]
    qv = [sim.data.qvel[sim.model.jnt_dofadr[j]] for j in (1, 2)]
    assert s["joints"]["angle"] == qa and s["joints"]["rate"] == qv
    f = parse_state(s, 1)
    assert f.joint_angle_rad == tuple(qa) and f.joint_rate_rad_s == tuple(qv)
    assert f.joint_torque_nm == pytest.approx((0.05, 0.0))
    assert parse_state({k: v for k, v in s.items() if k != "joints"}, 2).joint_angle_rad == ()
    with pytest.raises(StateLineError, match="joints"):
        parse_state({**s, "joints": [1, 2]}, 3)
    with pytest.raises(StateLineError, match="joints"):
        parse_state({**s, "joints": {"angle": ["x"]}}, 3)

    af = load_airframe("hexarm")
    sim = _zero_g(af)
    sim.set_state(pos_ned=[0, 0, -10.0], joint_angles=[0.0, 0.0], rotor_speeds=[0.0] * 6)
    ea, er = [], []
    for _ in range(2000):
        s = sim.step_frame([0.0] * 16, 250)
        qa = [sim.data.qpos[sim.model.jnt_qposadr[j]] for j in (1, 2)]
        qv = [sim.data.qvel[sim.model.jnt_dofadr[j]] for j in (1, 2)]
        ea += [a - b for a, b in zip(s["joints"]["angle"], qa)]
        er += [a - b for a, b in zip(s["joints"]["rate"], qv)]
    assert np.std(ea) == pytest.approx(1e-4, rel=0.05) and abs(np.mean(ea)) < 1e-5
    assert np.std(er) == pytest.approx(5e-3, rel=0.05)


def test_arm_hangs_at_rest_on_its_gear():
    """Settled on the ground: the base on its tall gear, the arm hanging straight down at r = 0
    with its tip clear of the ground (landing gear, not a stowed pose)."""
    af = load_airframe("hexarm")
    sim = Simulator(af)
    for _ in range(50):
        s = sim.step_frame([0.0] * 16, 250)
    assert s["on_ground"]
    assert s["position"][2] == pytest.approx(-0.65, abs=1e-3)
    assert np.abs(s["joints"]["angle"]).max() < 1e-3
    tip = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_SITE, "arm_tip")
    mujoco.mj_forward(sim.model, sim.data)
    assert -0.06 < sim.data.site_xpos[tip][2] < -0.04       # 5 cm above the ground (z = 0)
