"""The 7th-order reference (notes 1.6): boundary conditions, analytic derivatives, re-targeting."""
from __future__ import annotations

import numpy as np

from autopilot.control.hexarm.reference import SepticProfile, rest_to_rest


def test_rest_to_rest_is_the_septic_and_its_peaks():
    D, T = np.array([1.8, -0.9, 0.0]), 2.0
    prof = SepticProfile(0.0, np.zeros(3), D, T)
    for t in np.linspace(0.0, T, 41):
        assert np.allclose(prof.eval(t)[0], rest_to_rest(t, T) * D, atol=1e-12)
    s = np.array([prof.eval(t) for t in np.linspace(0, T, 4001)])
    assert abs(np.abs(s[:, 1, 0]).max() - 35 / 16 * 1.8 / T) < 1e-6      # peak speed 35/16 D/T
    assert abs(np.abs(s[:, 2, 0]).max() - 7.5132 * 1.8 / T ** 2) < 2e-3  # peak accel 7.51 D/T^2
    for k in (1, 2, 3):                                                  # at rest at both ends
        assert np.allclose(prof.eval(0.0)[k], 0.0) and np.allclose(prof.eval(T)[k], 0.0, atol=1e-9)


def test_derivatives_are_analytic_and_retarget_is_c3():
    prof = SepticProfile(0.2, [0.1, -0.3], [1.0, 0.5], 1.5, v0=[0.5, 0.2], a0=[1.0, -2.0],
                         j0=[2.0, 3.0])
    s0 = prof.eval(0.2)
    assert np.allclose(s0[0:4], [[0.1, -0.3], [0.5, 0.2], [1.0, -2.0], [2.0, 3.0]], atol=1e-12)
    h = 1e-5
    for t in (0.35, 0.9, 1.6):
        fd = (prof.eval(t + h) - prof.eval(t - h)) / (2 * h)
        assert np.allclose(fd[0:4], prof.eval(t)[1:5], rtol=1e-6, atol=1e-5)
    # a new target mid-move from the current reference state keeps position..jerk continuous
    t1 = 0.9
    s = prof.eval(t1)
    nxt = SepticProfile(t1, s[0], [2.0, 2.0], 1.0, s[1], s[2], s[3])
    assert np.allclose(nxt.eval(t1)[0:4], s[0:4], atol=1e-12)
    step = SepticProfile(0.0, [0.0], [1.0], 0.0)                         # ARM_MOVE_T = 0
    assert step.eval(0.0)[0, 0] == 1.0 and not np.any(step.eval(0.0)[1:])
