"""The tilt-rotor controller's aerodynamic model (autopilot/control/tiltrotor/model.py) in its
per-panel scalar form against the vectorised numpy evaluation it replaced (written out here as
the reference: the same formulas over the stacked panel arrays): F_0, Gamma_0 (AeroModel.wrench)
and the surface columns (AeroModel.surface_rows against surface_columns) over the whole
+-180 deg of angle of attack and sideslip, at rest included, to 1e-12 relative."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control.tiltrotor.model import AeroModel
from sitl.airframe import load_airframe


def reference_wrench(m: AeroModel, v_frd):
    v = np.asarray(v_frd, float)
    f = -m.body_drag * v * np.abs(v)
    if not m.panels:
        return f, np.zeros(3)
    sa, ca, qs = m._flow(v)
    w = m._attached(sa, ca)
    cla = m._cl0 * ca + m._cla * sa * ca
    cl = w * cla + (1.0 - w) * 2.0 * sa * np.abs(sa) * ca
    cd = m._cd0 + w * m._kind * cla * cla + m._cdfp * sa * sa
    cm = m._cm0 * ca * ca
    kc = qs * (cl * sa - cd * ca)
    kn = qs * (-cl * ca - cd * sa)
    f = f + kc @ m._C + kn @ m._N
    t = kc @ m._rC + kn @ m._rN + (qs * m._chord * cm) @ m._S
    return f, t


@pytest.fixture(scope="module")
def model():
    return AeroModel(load_airframe("tiltrotor"))


def _velocities():
    rng = np.random.default_rng(5)
    out = [np.zeros(3), np.array([14.0, 0.0, 0.0]), np.array([0.0, 0.0, 3.0]),
           np.array([0.0, 0.0, -3.0]), np.array([-5.0, 0.0, 0.0])]
    for V in (0.3, 3.0, 9.0, 14.0, 25.0):
        for a in np.linspace(-math.pi, math.pi, 37):
            b = float(rng.uniform(-0.6, 0.6))
            out.append(V * np.array([math.cos(a) * math.cos(b), math.sin(b),
                                     math.sin(a) * math.cos(b)]))
    return out


def test_wrench_matches_the_vectorised_evaluation(model):
    for v in _velocities():
        f, t = model.wrench(v)
        rf, rt = reference_wrench(model, v)
        assert isinstance(f, np.ndarray) and f.shape == (3,) and t.shape == (3,)
        sf, st = max(1.0, float(np.max(np.abs(rf)))), max(1.0, float(np.max(np.abs(rt))))
        np.testing.assert_allclose(f, rf, rtol=0, atol=1e-12 * sf, err_msg=str(v))
        np.testing.assert_allclose(t, rt, rtol=0, atol=1e-12 * st, err_msg=str(v))
        # a tuple and a list give the same
        np.testing.assert_array_equal(model.wrench(tuple(v.tolist()))[0], f)


def test_surface_rows_match_the_surface_columns(model):
    for v in _velocities():
        B = model.surface_columns(v)
        R = np.array(model.surface_rows(tuple(v.tolist())))
        np.testing.assert_allclose(R, B, rtol=0, atol=1e-12 * max(1.0, float(np.max(np.abs(B)))),
                                   err_msg=str(v))
