"""The arm's output maps (autopilot/commander/arm.py): PWM (SERVOn_MIN/TRIM/MAX/REVERSED) and
DO_SET_ACTUATOR's [-1, 1] over each joint's range, and the held target's seq rules."""
from __future__ import annotations

import math

import pytest

from autopilot.commander.arm import ArmConfig, ArmJoint, ArmTargets
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import ArmTargetKind
from autopilot.vehicle_api import MavResult


def test_defaults_linear_over_the_range():
    cfg = ArmConfig.from_params(ParamStore(load_schema()), 2)
    j1, j2 = cfg.joints
    assert (j1.servo, j2.servo) == (9, 10)
    assert j1.pwm_to_rad(1000) == -3.0 and j1.pwm_to_rad(1500) == 0.0 and j1.pwm_to_rad(2000) == 3.0
    for pwm in (1000, 1137, 1500, 1711, 2000):
        assert j1.rad_to_pwm(j1.pwm_to_rad(pwm)) == pytest.approx(pwm)
    assert j2.norm_to_rad(-1) == -3.0 and j2.norm_to_rad(0.5) == 1.5
    assert j2.rad_to_norm(1.5) == pytest.approx(0.5)
    assert cfg.joint_of_servo(10) == 1 and cfg.joint_of_servo(8) is None


def test_trim_piecewise_and_reversed():
    j = ArmJoint(-2.0, 0.0, 9, 1100, 1900, 1400)
    assert j.pwm_to_rad(1100) == -2.0 and j.pwm_to_rad(1400) == -1.0 and j.pwm_to_rad(1900) == 0.0
    assert j.pwm_to_rad(1250) == pytest.approx(-1.5) and j.pwm_to_rad(1650) == pytest.approx(-0.5)
    r = ArmJoint(-2.0, 0.0, 9, 1100, 1900, 1400, reversed=True)
    assert r.pwm_to_rad(1100) == 0.0 and r.pwm_to_rad(1900) == -2.0
    for pwm in (1100, 1250, 1400, 1650, 1900):
        assert r.rad_to_pwm(r.pwm_to_rad(pwm)) == pytest.approx(pwm)
    assert j.rad_to_pwm(5.0) == 1900 and math.isnan(j.rad_to_pwm(math.nan))


@pytest.mark.parametrize("pwm", [1099, 1901, math.nan, math.inf])
def test_pwm_outside_refused(pwm):
    with pytest.raises(ValueError):
        ArmJoint(-2.0, 0.0, 9, 1100, 1900, 1400).pwm_to_rad(pwm)


@pytest.mark.parametrize("v", [-1.0001, 1.5, math.nan])
def test_normalized_outside_refused(v):
    with pytest.raises(ValueError):
        ArmJoint(-3.0, 3.0, 9).norm_to_rad(v)


def test_targets_seq_and_denials():
    cfg = ArmConfig.from_params(ParamStore(load_schema()), 2)
    t = ArmTargets(2)
    assert t.target.kind == ArmTargetKind.NONE and t.target.seq == 0
    assert t.set_joints(cfg, (None, None), (0.0, 0.0)).result == MavResult.DENIED
    assert t.set_joints(cfg, (3.2, None), (0.0, 0.0)).result == MavResult.DENIED
    assert t.target.seq == 0
    assert t.set_joints(cfg, (1.0, None), (0.2, -0.4)).result == MavResult.ACCEPTED
    assert t.target.joint_rad == (1.0, -0.4) and t.target.seq == 1
    t.set_joints(cfg, (1.0, -0.4), ())
    assert t.target.seq == 1                                   # the same target: same seq
    t.set_tip((1.0, 2.0, -3.0), None)
    assert t.target.kind == ArmTargetKind.TIP and t.target.seq == 2
    assert t.set_tip((math.nan, 0.0, 0.0), None).result == MavResult.DENIED
    assert t.set_tip(None, (1e5, 0.0, 0.0)).result == MavResult.DENIED
    assert t.release_world_tip((0.1, 0.2))
    assert t.target.kind == ArmTargetKind.JOINTS and t.target.joint_rad == (0.1, 0.2)
    assert t.target.seq == 3 and not t.release_world_tip((0.0, 0.0))


def test_joint_range_inside_the_airframe_mechanical_range():
    from autopilot.commander.arm import joint_limits
    from sitl.airframe import load_airframe
    af = load_airframe("hexarm_ideal")
    lim = joint_limits(af)
    assert len(lim) == 2 and lim[0][1] == pytest.approx(3.0, abs=1e-4)
    assert joint_limits(load_airframe("hexa")) == ()
    p = ParamStore(load_schema())
    p.set("ARM_J1_MAX", 3.1)
    p.set("ARM_J2_MIN", -1.0)
    cfg = ArmConfig.from_params(p, 2, lim)
    assert cfg.joints[0].hi == pytest.approx(lim[0][1]) and cfg.joints[1].lo == -1.0
    assert cfg.joints[0].check(3.05) != "" and cfg.joints[1].check(-1.5) != ""
