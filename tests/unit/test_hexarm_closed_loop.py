"""Offline closed loop of the hexarm (in-process MuJoCo plant, truth state, ideal actuators,
controller at 1 kHz = one control step per physics step): seed 001's Fig. 2-3 reaching manoeuvre
with Prop. 2 and with the baseline, the Lyapunov function after target steps (notes 4.2), and the
controller's model off by +-20 % in arm mass. Figures are printed (pytest -s)."""
from __future__ import annotations

import numpy as np
import pytest

from autopilot.control.hexarm.controller import HexarmConfig
from autopilot.types import ArmTarget, ArmTargetKind, Setpoint, SetpointKind
from tests.unit.hexarm_sim import (D0, ArmModelParams, hanging_forward_joints, manoeuvre_setpoint,
                                   manoeuvre_tip_ref, simulate)

P = ArmModelParams()
R0 = hanging_forward_joints(P, D0)
RATE_HZ = 1000.0


@pytest.fixture(scope="module")
def prop2_run():
    return simulate(P, HexarmConfig(coupling=True, move_t_s=2.0), manoeuvre_setpoint(), 3.0, R0,
                    rate_hz=RATE_HZ, tip_ref=manoeuvre_tip_ref())


def _monotone_violation(V, eps_abs=1e-4, eps_rel=1e-3):
    """max over i < j of V(t_j) - V(t_i) (1 + eps_rel) - eps_abs (notes 4.2 (a)); <= 0 passes."""
    run_min = np.minimum.accumulate(V * (1.0 + eps_rel) + eps_abs)
    return float(np.max(V[1:] - run_min[:-1]))


def test_prop2_reaches_beyond_the_disk_within_millimetres(prop2_run):
    run = prop2_run
    print("\nProp. 2, 3-D manoeuvre:", run.summary())
    assert run.com_err.max() <= 2e-3
    assert run.tip_err.max() <= 3e-3
    assert run.tip_from_base_end >= 0.45
    # Fig. 3's ranges: u 11-13 N, |tau| <= 2 N m, tau_r1 in [-2, 2], tau_r2 in [-1, 0],
    # r1 in [-2, 2], r2 in [-4, 0]
    assert 11.0 <= run.u.min() and run.u.max() <= 13.0
    assert np.abs(run.tau).max() <= 2.0
    assert np.abs(run.tau_r[:, 0]).max() <= 2.0
    assert -1.0 <= run.tau_r[:, 1].min() and run.tau_r[:, 1].max() <= 0.0
    assert np.abs(run.r[:, 0]).max() <= 2.0 and -4.0 <= run.r[:, 1].min() and run.r[:, 1].max() <= 0.0
    assert _monotone_violation(run.V) <= 0.0
    assert run.tip_err[-1] < 1e-4                          # settled on the target


def test_baseline_is_at_least_20x_worse_on_the_tip(prop2_run):
    base = simulate(P, HexarmConfig(coupling=False, move_t_s=2.0), manoeuvre_setpoint(), 3.0, R0,
                    rate_hz=RATE_HZ, tip_ref=manoeuvre_tip_ref())
    print("\nbaseline, 3-D manoeuvre:", base.summary())
    assert base.tip_err.max() >= 30e-3
    assert base.tip_err.max() >= 20.0 * prop2_run.tip_err.max()
    assert np.all(np.isfinite(base.tau)) and base.tip_err[-1] < 0.2   # degraded, not unstable


def _step(dx: float, dr: float):
    sp = Setpoint(time_s=0.0, kind=SetpointKind.POSITION, pos_ned_m=(dx, 0.0, 0.0), yaw_rad=0.0,
                  arm=ArmTarget(ArmTargetKind.JOINTS, joint_rad=tuple(R0 + dr), seq=1))
    return lambda t: sp


@pytest.mark.parametrize("dx, dr", [(0.0, 0.2), (0.05, 0.0)], ids=["joints_0.2rad", "com_5cm"])
def test_lyapunov_decays_after_a_step(dx, dr):
    """A raw target step from hover (ARM_MOVE_T = 0): V jumps, then never rises (within the
    discretisation floor), matches the integral of the predicted V-dot (eq. 43), is <= 1 % of its
    start 2 s later, and the errors themselves converge (V-dot is only semi-definite)."""
    run = simulate(P, HexarmConfig(move_t_s=0.0), _step(dx, dr), 2.5, R0, rate_hz=RATE_HZ)
    V, t = run.V, run.t
    i2 = int(round(2.0 * RATE_HZ))
    integ = float(np.trapezoid(run.Vdot, t))
    print(f"\nstep dx={dx} dr={dr}: V0 {V[0]:.4g}, V(2 s)/V0 {V[i2] / V[0]:.3g}, "
          f"largest rise {np.max(np.diff(V)):.3g}, V(T)-V0 {V[-1] - V[0]:.5g} vs integral of "
          f"predicted V-dot {integ:.5g}; {run.summary()}")
    assert V[0] > 0.05
    assert _monotone_violation(V) <= 0.0
    assert V[i2] <= 0.01 * V[0]
    assert abs((V[-1] - V[0]) - integ) <= 0.02 * abs(V[-1] - V[0])
    # the errors converge: at 2.5 s below 10 % of the step and still shrinking
    e_r = np.abs(run.r - run.r_d).max(axis=1)
    k = int(round(1.5 * RATE_HZ))
    for e, size in ((run.com_err, dx), (e_r, dr)):
        if size > 0.0:
            assert e[-1] < 0.1 * size and e[-1] < 0.7 * e[k]


@pytest.fixture(scope="module")
def matched_initial_error():
    return simulate(P, HexarmConfig(move_t_s=0.0), _step(0.37, 0.2), 3.0, R0, rate_hz=RATE_HZ)


@pytest.mark.parametrize("scale", [0.8, 1.2])
def test_arm_mass_off_by_20_percent_stays_stable(scale, matched_initial_error):
    """The controller's model with the arm 20 % light / heavy (plant unchanged), from an initial
    error of 0.37 m and 0.2 rad per joint: bounded, settling to a steady offset (no integral
    action), errors printed beside the matched run."""
    ref = matched_initial_error
    run = simulate(P, HexarmConfig(move_t_s=0.0, mass_scale=scale), _step(0.37, 0.2), 3.0, R0,
                   rate_hz=RATE_HZ)
    e = run.extra["ctl"].last_error
    print(f"\nARM_MASS_SCALE {scale}: V max/V0 {run.V.max() / run.V[0]:.3f}, end CoM error "
          f"{run.com_err[-1] * 1e3:.1f} mm (matched {ref.com_err[-1] * 1e3:.1f}), end tip error "
          f"{run.tip_err[-1] * 1e3:.1f} mm (matched {ref.tip_err[-1] * 1e3:.1f}), e_x {e['e_x']}, "
          f"e_r {e['e_r']}; RMS CoM {np.sqrt(np.mean(run.com_err ** 2)) * 1e3:.1f} mm "
          f"(matched {np.sqrt(np.mean(ref.com_err ** 2)) * 1e3:.1f})")
    assert np.all(np.isfinite(run.V)) and np.all(np.isfinite(run.tau))
    assert run.com_err[-1] < 0.15 and run.tip_err[-1] < 0.15
    k = int(round(2.5 * RATE_HZ))
    assert np.abs(run.com_err[-1] - run.com_err[k]) < 2e-3        # settled (steady offset)
    assert np.abs(run.tau).max() < 5.0 and np.abs(run.tau_r).max() < 2.0
    if scale > 1.0:
        assert run.V.max() <= run.V[0] * (1.0 + 1e-3) + 1e-4          # V never above its start


@pytest.mark.xfail(strict=True, reason="measured: with the arm 20 % light in the model V rises "
                   "to 1.21 V(0) in the first 33 ms (the model's hover thrust is 0.78 N short), "
                   "then falls to 0.5 V(0); V is no Lyapunov function of the mismatched loop")
def test_arm_mass_20_percent_light_v_never_above_start():
    run = simulate(P, HexarmConfig(move_t_s=0.0, mass_scale=0.8), _step(0.37, 0.2), 0.3, R0,
                   rate_hz=RATE_HZ)
    assert run.V.max() <= run.V[0] * (1.0 + 1e-3) + 1e-4


def test_matched_initial_error_converges(matched_initial_error):
    run = matched_initial_error
    print(f"\nmatched, initial error 0.37 m + 0.2 rad: V0 {run.V[0]:.1f} -> {run.V[-1]:.2g}, "
          f"CoM error at 3 s {run.com_err[-1] * 1e3:.1f} mm, tip {run.tip_err[-1] * 1e3:.1f} mm")
    assert _monotone_violation(run.V) <= 0.0
    assert run.V[-1] < 1e-5 * run.V[0]
    assert run.com_err[-1] < 0.02
