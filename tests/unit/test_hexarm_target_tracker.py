"""TargetTracker: steps get the septic, moving targets (feed-forward, velocity-driven axes) are
tracked without a re-plan per sample (the LAND crawl of ARM_INTERFACE.md, arm-plant 23:45)."""
import numpy as np
import pytest

from autopilot.control.hexarm.reference import SepticProfile
from autopilot.control.hexarm.target_tracker import TargetTracker

DT = 0.004
T = 1.0


def test_a_step_without_feed_forward_is_the_rest_to_rest_septic():
    trk = TargetTracker(3)
    trk.reset(0.0, (0.0, 0.0, -2.0))
    trk.update(0.0, (0.0, 0.0, -2.0), (0, 0, 0), (0, 0, 0), (True,) * 3, T)
    assert trk.jumps == 0
    assert trk.update(0.5, (0.3, 0.0, -2.0), (0, 0, 0), (0, 0, 0), (True,) * 3, T)
    ref = SepticProfile(0.5, (0.0, 0.0, -2.0), (0.3, 0.0, -2.0), T)
    for t in (0.5, 0.7, 1.1, 1.5, 2.0):
        np.testing.assert_allclose(trk.eval(t), ref.eval(t), atol=1e-12)


def test_velocity_axis_follows_the_commanded_velocity_with_one_blend():
    trk = TargetTracker(3)
    trk.reset(0.0, (0.0, 0.0, -3.0))
    t, vz = 0.0, 0.5
    zs = []
    for k in range(1000):                  # LAND: pos z ignored (here: a wrong, moving value)
        t = k * DT
        trk.update(t, (0.0, 0.0, -3.0 + 0.01 * k), (0, 0, vz), (0, 0, 0), (True, True, False), T)
        zs.append(trk.eval(t)[:, 2].copy())
    assert trk.jumps == 1                  # the velocity step at the start only
    zs = np.array(zs)
    late = zs[int(1.2 / DT):]
    assert np.all(np.abs(late[:, 1] - vz) < 1e-12)          # velocity = the command after T
    assert np.all(late[:, 2:] == 0.0)
    # the blend keeps the reference C^3: no velocity or acceleration jumps sample to sample
    # (each sample's change is its derivative times DT: trapezoid rule to O(DT^3))
    for k in (0, 1, 2):
        trap = 0.5 * (zs[1:, k + 1] + zs[:-1, k + 1]) * DT
        assert np.max(np.abs(np.diff(zs[:, k]) - trap)) < 5e-5     # vs steps of ~1e-2
    # the position is the command integrated (minus the blend's lag), not the ignored pos z
    assert zs[-1, 0] == pytest.approx(-3.0 + vz * (t - T / 2.0), abs=1e-3)


def test_a_shaped_moving_target_is_tracked_directly_and_a_new_goal_is_a_jump():
    trk = TargetTracker(3)
    trk.reset(0.0, (0.0, 0.0, -2.0))
    p, v, a = np.array([0.0, 0.0, -2.0]), np.zeros(3), np.array([1.0, 0.0, 0.0])
    for k in range(500):                    # a shaper accelerating at 1 m/s^2
        t = k * DT
        trk.update(t, p, v, a, (True,) * 3, T)
        np.testing.assert_allclose(trk.eval(t)[0], p, atol=1e-12)
        np.testing.assert_allclose(trk.eval(t)[1], v, atol=1e-12)
        p, v = p + v * DT + 0.5 * a * DT * DT, v + a * DT
    assert trk.jumps == 0
    assert trk.update(t + DT, p + (0.5, 0.0, 0.0), v, a, (True,) * 3, T)    # 0.5 m off: a jump
    np.testing.assert_allclose(trk.eval(t + DT)[0], p, atol=1e-12)          # continuous
