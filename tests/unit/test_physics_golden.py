"""simbridge's physics against a recording made before the one-step-loop refactor.

tests/unit/data/physics_golden.npz holds 2.5 s of state (every 5th frame at 250 frames/s) of
os4, os4x, biotetra and biotetra_ideal under the fixed open-loop PWM sequence of
tests/unit/golden_physics.py, with motor 2 switched off at 2 s (the fault path). The fixed-rotor
airframes must reproduce it to 1e-12; the tilt-rotor ones to 1e-9 (the same equations, the live
thrust axes now computed from the generic hinge geometry: rounding-level differences only).
"""
import numpy as np
import pytest

from tests.unit.golden_physics import AIRFRAMES, GOLDEN, KEYS, record

TOL = {"os4": 1e-12, "os4x": 1e-12, "biotetra": 1e-9, "biotetra_ideal": 1e-9}


@pytest.mark.parametrize("name", AIRFRAMES)
def test_physics_matches_recording(name):
    ref = np.load(GOLDEN)
    got = record(name)
    for k in KEYS:
        np.testing.assert_allclose(got[k], ref[f"{name}/{k}"], rtol=TOL[name], atol=TOL[name],
                                   err_msg=f"{name}: {k}")
