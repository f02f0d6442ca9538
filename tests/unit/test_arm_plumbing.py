"""Issue #10's plumbing between the arm's physics and the controller: the CoM reference stage
(autopilot/estimation/com_reference.py, seed 001 eq. 5-8) against MuJoCo's true system CoM and
its velocity, and the joint torques through the allocator and the output mapper to the arm's
PWM channels and back out of simbridge as applied torques."""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from autopilot.allocation.effectiveness import EffectivenessAllocator
from autopilot.app.sensor_frame import parse_state
from autopilot.estimation.com_reference import ArmCom, BaseIsCom, make_com_reference
from autopilot.estimation.truth import TruthEstimator
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
from simbridge.simulator import Simulator
from sitl.airframe import load_airframe

RNG = np.random.default_rng(1010)


def _random_flight_state(sim, rng):
    q = rng.normal(size=4)
    sim.set_state(pos_ned=(rng.normal(size=3) - [0, 0, 30.0]).tolist(),
                  vel_ned=rng.normal(size=3).tolist(), quat=(q / np.linalg.norm(q)).tolist(),
                  omega_frd=rng.normal(size=3).tolist(),
                  joint_angles=rng.uniform(-2.5, 2.5, size=2).tolist())
    arm = sim.parts["arm"]
    for va in arm.vadr:
        sim.data.qvel[va] = rng.normal() * 2.0
    mujoco.mj_forward(sim.model, sim.data)


@pytest.mark.parametrize("name", ["hexarm_ideal", "hexarm"])
def test_com_stage_gives_the_true_system_com_and_its_velocity(name):
    """Truth estimator + CoM stage on a frame of simbridge = MuJoCo's subtree CoM and subtree
    linear velocity of the whole vehicle (random attitude, rates, joint angles and rates). On
    the realistic airframe the encoders are noisy: the error is of the noise's size."""
    af = load_airframe(name)
    sim = Simulator(af)
    stage = make_com_reference(af)
    assert isinstance(stage, ArmCom)
    truth = TruthEstimator()
    worst_p = worst_v = 0.0
    for k in range(20):
        _random_flight_state(sim, RNG)
        s = sim.step_frame([0.0] * 16, 250)
        frame = parse_state(s, k + 1)
        base = truth.update(frame)
        est = stage.update(base, frame)
        m, d = sim.model, sim.data
        mujoco.mj_forward(m, d)
        mujoco.mj_subtreeVel(m, d)
        worst_p = max(worst_p, np.abs(np.array(est.pos_ned_m) - d.subtree_com[1]).max())
        worst_v = max(worst_v, np.abs(np.array(est.vel_ned_m_s) - d.subtree_linvel[1]).max())
        assert est.q_ned_frd == base.q_ned_frd and est.omega_frd_rad_s == base.omega_frd_rad_s
        assert est.joint_angle_rad == frame.joint_angle_rad
        assert est.joint_rate_rad_s == frame.joint_rate_rad_s
    if name == "hexarm_ideal":
        assert worst_p < 1e-12 and worst_v < 1e-12
    else:        # 1e-4 rad angle noise x ~0.1 m lever; 5e-3 rad/s rate noise x ~0.1 m
        assert worst_p < 1e-4 and worst_v < 2e-3


def test_com_stage_closed_form_is_the_models_p_c_and_jacobian():
    """The stage's float closed form = model.py's com_offset_frd and com_offset_jacobian_frd
    (with a shoulder offset too), at random poses and rates."""
    import dataclasses
    from autopilot.control.hexarm.model import (ArmModelParams, com_offset_frd,
                                                com_offset_jacobian_frd)
    base = ArmModelParams.from_airframe(load_airframe("hexarm"))
    for p in (base, dataclasses.replace(base, shoulder_frd=(0.02, -0.01, 0.08), m2=0.35)):
        stage = ArmCom(p, 2)
        for _ in range(50):
            r, rd = RNG.uniform(-3, 3, size=2), RNG.normal(size=2) * 3
            pc, dpc = stage.offset_and_rate_frd(tuple(r), tuple(rd))
            assert np.abs(np.array(pc) - com_offset_frd(p, r)).max() < 1e-15
            assert np.abs(np.array(dpc) - com_offset_jacobian_frd(p, r) @ rd).max() < 1e-14


def test_rigid_airframes_keep_the_base_estimate():
    af = load_airframe("hexa")
    stage = make_com_reference(af)
    assert isinstance(stage, BaseIsCom)
    sim = Simulator(af)
    f = parse_state(sim.step_frame([0.0] * 16, 250), 1)
    est = TruthEstimator().update(f)
    assert stage.update(est, f) is est
    assert sim.com_ned_m() == pytest.approx(list(f.pos_ned_m), abs=1e-15)


def test_com_stage_without_encoder_readings_takes_the_hanging_pose():
    af = load_airframe("hexarm_ideal")
    sim = Simulator(af)
    s = sim.step_frame([0.0] * 16, 250)
    s.pop("joints")
    f = parse_state(s, 1)
    est = make_com_reference(af).update(TruthEstimator().update(f), f)
    assert est.pos_ned_m[2] - f.pos_ned_m[2] == pytest.approx(0.1, abs=1e-9)   # p_c(0) = 0.1 m
    assert est.joint_angle_rad == (0.0, 0.0)


def _fb(t):
    return ActuatorFeedback(t)


def test_joint_torques_pass_through_the_allocator_to_their_channels():
    """Wrench.joint_torque_nm -> ActuatorCommand.joint_torque_nm (clamped to the stall torque)
    -> PWM on channels 6, 7 (1500 + 250 us/N m); the rotors' outputs are the hexa's for the
    same body wrench; idle and disarmed send 0 N m (1500 us)."""
    af = load_airframe("hexarm")
    alloc = EffectivenessAllocator(af)
    hexa = EffectivenessAllocator(load_airframe("hexa"))
    w = Wrench(1.0, (0.0, 0.0, -11.77), (0.05, -0.1, 0.01), joint_torque_nm=(0.5, -3.0))
    out, st = alloc.allocate(w, FlightPhase.HOVER, _fb(1.0), MotorState.RUN)
    ref, _ = hexa.allocate(Wrench(1.0, w.force_frd_n, w.torque_frd_nm), FlightPhase.HOVER,
                           _fb(1.0), MotorState.RUN)
    assert out.joint_torque_nm == (0.5, -2.0)
    assert len(out.pwm_us) == 8
    assert out.pwm_us[6] == pytest.approx(1625.0) and out.pwm_us[7] == pytest.approx(1000.0)
    assert out.pwm_us[:6] == pytest.approx(ref.pwm_us[:6], abs=1e-9)
    assert out.rotor_speed_rad_s == pytest.approx(ref.rotor_speed_rad_s, abs=1e-9)
    # a controller without joint torques: the joints get none
    out, _ = alloc.allocate(Wrench(1.0, w.force_frd_n, w.torque_frd_nm), FlightPhase.HOVER,
                            _fb(1.0), MotorState.RUN)
    assert out.joint_torque_nm == (0.0, 0.0) and out.pwm_us[6:8] == (1500.0, 1500.0)
    for motors in (MotorState.SPIN_ARM, MotorState.OFF):
        out, _ = alloc.allocate(w, FlightPhase.HOVER, _fb(1.0), motors)
        assert out.joint_torque_nm == (0.0, 0.0) and out.pwm_us[6:8] == (1500.0, 1500.0)
    out, _ = alloc.idle(0.0, False)
    assert out.pwm_us[6:8] == (1500.0, 1500.0)


def test_joint_torques_reach_the_physics_through_the_pwm():
    """End to end: the allocator's PWM decoded by simbridge applies the commanded torques (the
    ideal airframe: 10 us/N m over +-50 N m; float packet, no quantisation that matters)."""
    af = load_airframe("hexarm_ideal")
    alloc = EffectivenessAllocator(af)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -20.0], joint_angles=[0.0, 0.0])
    tau = (0.123456, -0.654321)
    out, _ = alloc.allocate(Wrench(0.0, (0.0, 0.0, -11.77), (0.0, 0.0, 0.0), tau),
                            FlightPhase.HOVER, _fb(0.0), MotorState.RUN)
    from sitl.jsonlink import pack_servo, unpack_servo
    pwm = unpack_servo(pack_servo(250, 1, out.pwm_us)).pwm_us     # through the float packet
    s = sim.step_frame(pwm, 250)
    assert s["joints"]["torque"] == pytest.approx(list(tau), abs=1e-5)


def test_offline_hover_with_a_limp_arm_holds_the_true_com():
    """The plumbing in one closed loop before the hexarm controller: hexarm_ideal flown by the
    hexa's os4 controller (no joint torques: the arm hangs limp, at rest by symmetry). Home and
    the hover are the system CoM (the CoM stage), held within 2 cm of the 2 m target; the arm
    stays hanging; the autopilot's CoM is MuJoCo's."""
    import dataclasses
    from autopilot.app.offline import OfflineLoop
    af = dataclasses.replace(load_airframe("hexarm_ideal"), controller="os4")
    L = OfflineLoop(af, params={"AHRS_EKF_TYPE": 10})
    L.run_for(0.5)
    c = L.commander
    assert c.home_ned[2] == pytest.approx(-0.55, abs=1e-3)        # CoM 0.55 m above ground
    L.guided_takeoff(2.0, 6.0)
    target = (c.home_ned[0], c.home_ned[1], c.home_ned[2] - 2.0)
    err, gap, r = [], [], []

    def each(f, lp):
        com = lp.sim.com_ned_m()
        err.append(math.dist(com, target))
        gap.append(math.dist(com, c.ctx.est.pos_ned_m))
        r.append(max(abs(x) for x in f.joint_angle_rad))
    L.run_for(3.0, each)
    assert max(err) < 0.02 and max(gap) < 1e-9 and max(r) < 1e-6
