"""HexarmController's contract: registration, parameters, hover wrench against the closed form,
target handling (tip clamp, body-frame tip targets), idle and attitude kinds."""
from __future__ import annotations

import math

import numpy as np

from autopilot.app.loop import CONTROLLERS
from autopilot.control.base import Controller
from autopilot.control.hexarm.controller import (HexarmConfig, HexarmController,
                                                 hexarm_config_from_params)
from autopilot.control.hexarm.model import ArmModel, ArmModelParams, E_LIFT_FRD, tip_from_com_frd
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import ArmTarget, ArmTargetKind, Estimate, Setpoint, SetpointKind
from tests.unit.hexarm_sim import D0, hanging_forward_joints

P = ArmModelParams()
R0 = hanging_forward_joints(P, D0)
G = 9.80665


def _est(t=0.0, pos=(0.0, 0.0, 0.0), r=R0, q=(1.0, 0.0, 0.0, 0.0)):
    return Estimate(time_s=t, pos_ned_m=pos, vel_ned_m_s=(0.0, 0.0, 0.0), q_ned_frd=q,
                    omega_frd_rad_s=(0.0, 0.0, 0.0), joint_angle_rad=tuple(r),
                    joint_rate_rad_s=(0.0, 0.0))


def _hold(arm=None, pos=(0.0, 0.0, 0.0)):
    return Setpoint(time_s=0.0, kind=SetpointKind.POSITION, pos_ned_m=pos, arm=arm)


def test_registered_with_schema_parameters():
    cls, cfg_fn = CONTROLLERS["hexarm"]
    assert cls is HexarmController
    params = ParamStore(load_schema(), {}, None)
    cfg = cfg_fn(params)
    assert cfg.coupling and cfg.mass_scale == 1.0 and cfg.move_t_s == 1.0
    assert cfg.gains.k_x == 12.6 and cfg.gains.k_u == 400.0
    ctl = HexarmController(None, cfg, model_params=P)
    assert isinstance(ctl, Controller)
    assert ctl.param_prefixes == ("ARM_", "HXA_")
    params.set("ARM_MASS_SCALE", 1.2, persist=False)
    params.set("ARM_COUPLING", 0, persist=False)
    ctl.configure(params)
    assert not ctl.cfg.coupling
    assert math.isclose(ctl.model_params.m1, 0.24) and ctl.true_params.m1 == 0.2
    assert hexarm_config_from_params(params).mass_scale == 1.2


def test_hover_wrench_is_the_closed_form():
    """On target at rest: u = m g, tau = p_c x (e u) (the lift's moment about the CoM cancelled,
    eq. 12a), tau_r = dp_c/dr' (e u) (= the arm's static gravity load on a fixed base)."""
    for coupling in (True, False):
        ctl = HexarmController(None, HexarmConfig(coupling=coupling), model_params=P)
        w = None
        for k in range(3):
            w = ctl.update(_est(t=k * 1e-3), _hold())
        m = ArmModel(P).evaluate(R0)
        eu = E_LIFT_FRD * P.m * G
        assert abs(-w.force_frd_n[2] - P.m * G) < 1e-9 and w.force_frd_n[0:2] == (0.0, 0.0)
        assert np.allclose(w.torque_frd_nm, np.cross(m.pc, eu), atol=1e-9) or not coupling
        assert np.allclose(w.joint_torque_nm, m.dpc.T @ eu, atol=1e-9)
        assert ctl.last_lyapunov_v < 1e-20 or not coupling
        assert np.allclose(ctl.last_tip_ned_m, tip_from_com_frd(P, R0), atol=1e-12)


def test_idle_outputs_nothing_and_forgets():
    ctl = HexarmController(None, HexarmConfig(), model_params=P)
    ctl.update(_est(), _hold(pos=(1.0, 0.0, 0.0)))
    w = ctl.update(_est(t=0.01), Setpoint(time_s=0.01, kind=SetpointKind.IDLE))
    assert w.force_frd_n == (0.0, 0.0, 0.0) and w.torque_frd_nm == (0.0, 0.0, 0.0)
    assert w.joint_torque_nm == (0.0, 0.0)
    w = ctl.update(_est(t=0.02), _hold())            # restarts from the state: no jump
    assert abs(-w.force_frd_n[2] - P.m * G) < 1e-9


def test_unreachable_tip_target_is_clamped_and_reported():
    ctl = HexarmController(None, HexarmConfig(move_t_s=0.0), model_params=P)
    far = ArmTarget(ArmTargetKind.TIP, tip_ned_m=(2.0, 0.0, 0.3), seq=1)
    ctl.update(_est(), _hold(far))
    assert ctl.tip_clamped and "clamped" in ctl.last_clamp_reason
    L1, L2 = P.virtual_lengths()
    reach = np.linalg.norm(np.array(ctl.last_tip_target_ned_m) - ctl.last_com_target_ned_m)
    assert reach <= L1 + L2 - 0.01 + 1e-9
    near = ArmTarget(ArmTargetKind.TIP, tip_ned_m=(0.3, 0.0, 0.2), seq=2)
    ctl.update(_est(t=0.001), _hold(near))
    assert not ctl.tip_clamped


def test_body_frame_tip_target_and_joint_target_steps():
    ctl = HexarmController(None, HexarmConfig(move_t_s=0.0), model_params=P)
    yaw = 0.5
    q = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    tgt = ArmTarget(ArmTargetKind.TIP, tip_frd_m=(0.3, 0.0, 0.2), seq=1)
    ctl.update(_est(q=q), _hold(tgt))
    exp = np.array([0.3 * math.cos(yaw), 0.3 * math.sin(yaw), 0.2])
    assert np.allclose(ctl.last_tip_target_ned_m, exp, atol=1e-9)
    # heading follows the tip (eq. 31-32): the desired yaw points at it
    assert abs(ctl.last_attitude_target[2] - yaw) < 1e-9
    j = ArmTarget(ArmTargetKind.JOINTS, joint_rad=(0.1, -0.5), seq=2)
    ctl.update(_est(t=0.001, q=q), _hold(j))
    assert np.allclose(ctl.last_joint_target_rad, (0.1, -0.5))
    # with ARM_MOVE_T the target is reached along the septic, not at once
    ctl2 = HexarmController(None, HexarmConfig(move_t_s=1.0), model_params=P)
    ctl2.update(_est(), _hold())
    ctl2.update(_est(t=0.001), _hold(ArmTarget(ArmTargetKind.JOINTS, joint_rad=(0.1, -0.5), seq=1)))
    mid = ctl2.last_joint_target_rad
    assert np.allclose(mid, R0, atol=1e-6)
    ctl2.update(_est(t=0.501), _hold(ArmTarget(ArmTargetKind.JOINTS, joint_rad=(0.1, -0.5), seq=1)))
    assert np.allclose(ctl2.last_joint_target_rad, (R0 + np.array([0.1, -0.5])) / 2, atol=1e-9)


def test_attitude_kinds_give_a_finite_wrench():
    ctl = HexarmController(None, HexarmConfig(), model_params=P)
    for kind in (SetpointKind.ATTITUDE, SetpointKind.ATTITUDE_ALT):
        sp = Setpoint(time_s=0.0, kind=kind, roll_rad=0.1, thrust_norm=0.3)
        w = ctl.update(_est(), sp)
        assert all(math.isfinite(v) for v in w.force_frd_n + w.torque_frd_nm + w.joint_torque_nm)
        assert w.torque_frd_nm[0] > 0.0                   # rolls towards the target (+x)


def test_parameter_change_in_flight_keeps_the_ik_branch():
    params = ParamStore(load_schema(), {}, None)
    params.set("ARM_MOVE_T", 0.0, persist=False)
    ctl = HexarmController(None, hexarm_config_from_params(params), model_params=P)
    tgt = ArmTarget(ArmTargetKind.TIP, tip_ned_m=(0.25, 0.0, 0.3), seq=1)
    ctl.update(_est(), _hold(tgt))
    before = np.array(ctl.last_joint_target_rad)
    assert before[1] < 0.0                                  # the elbow nearest the current joints
    params.set("ARM_MASS_SCALE", 1.05, persist=False)
    ctl.configure(params)
    ctl.update(_est(t=0.001), _hold(tgt))
    after = np.array(ctl.last_joint_target_rad)
    assert after[1] < 0.0 and np.abs(after - before).max() < 0.05


def test_non_finite_estimate_never_reaches_the_outputs():
    tip = ArmTarget(ArmTargetKind.TIP, tip_ned_m=(0.25, 0.0, 0.3), seq=1)
    for arm in (None, tip):
        ctl = HexarmController(None, HexarmConfig(), model_params=P)
        ctl.update(_est(), _hold(arm))
        for k, bad in enumerate((_est(t=0.001, pos=(float("nan"), 0.0, 0.0)),
                                 _est(t=0.002, r=(float("inf"), 0.0)))):
            w = ctl.update(bad, _hold(arm))
            assert all(math.isfinite(v) for v in w.force_frd_n + w.torque_frd_nm
                       + w.joint_torque_nm)
        w = ctl.update(_est(t=0.003), _hold(arm))            # recovers from the next good state
        assert all(math.isfinite(v) for v in w.force_frd_n + w.torque_frd_nm + w.joint_torque_nm)
        assert abs(-w.force_frd_n[2] - P.m * G) < 1e-6


def test_commanded_free_fall_is_handled():
    """alpha = 0 (eq. 15 singular: a CoM target exactly m g / k_x below): no exception, finite."""
    for coupling in (True, False):
        ctl = HexarmController(None, HexarmConfig(move_t_s=0.0, coupling=coupling), model_params=P)
        dz = P.m * G / ctl.cfg.gains.k_x
        sp = _hold(ArmTarget(ArmTargetKind.TIP, tip_ned_m=(0.2, 0.0, dz + 0.3), seq=1),
                   pos=(0.0, 0.0, dz))
        w = ctl.update(_est(), sp)
        assert all(math.isfinite(v) for v in w.force_frd_n + w.torque_frd_nm + w.joint_torque_nm)
