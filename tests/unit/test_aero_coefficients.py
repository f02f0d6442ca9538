"""Surface coefficients over +-180 deg (simbridge/aero/coefficients.py, notes §3.2 model A) -
issue #11's list: continuous over (-180, 180], C_D(+-90) in [1.1, 2.0], |C_L| < 0.05 at +-90
and 180 deg, the lift slope at 0 as configured, no constant plateaus; and the flap terms."""
from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.components.surfaces import AeroModel, default_flat_plate_cd, default_lift_slope, flap_theory
from simbridge.aero.coefficients import SurfaceCoefficients

DEG = math.pi / 180.0


def model(ar=7.85, **kw) -> AeroModel:
    base = dict(name="t", aspect_ratio=ar, cl0=0.3, cl_alpha_per_rad=default_lift_slope(ar),
                stall_rad=14 * DEG, blend_m=30.0, cd0=0.02, oswald=0.85, cm0=-0.05,
                cm_alpha_per_rad=0.0, cd_flat_plate=default_flat_plate_cd(ar))
    base.update(kw)
    return AeroModel(**base)


def tiltrotor_models():
    return list(load_airframe("tiltrotor").component("aero_models").values())


MODELS = [model(), model(ar=3.0, cl0=0.0, stall_rad=15 * DEG), model(ar=5.45, blend_m=15.0),
          model(ar=12.0, cl0=0.5, stall_rad=10 * DEG)] + tiltrotor_models()


def curves(cf, deltas=(0.0,), tau=0.6, cmd=-0.65, n=36001):
    a = np.linspace(-math.pi, math.pi, n)[1:]          # (-180, 180]
    return a, {d: np.array([cf(x, d, tau, cmd) for x in a]) for d in deltas}


@pytest.mark.parametrize("m", MODELS, ids=lambda m: f"{m.name}-AR{m.aspect_ratio}")
def test_every_coefficient_is_continuous_over_the_whole_circle(m):
    """Neighbour differences on a 0.01 deg grid stay below a slope bound (no jump anywhere),
    and the wrap from 180 to -180 deg (the first grid point after -180) closes the circle."""
    cf = SurfaceCoefficients(m)
    a, cs = curves(cf, deltas=(0.0, 0.2, -0.3))
    da = a[1] - a[0]
    for d, c in cs.items():
        steps = np.abs(np.diff(c, axis=0)).max(axis=0)
        assert (steps < 15.0 * da).all(), (d, steps / da)       # |dC/dalpha| < 15 /rad
        wrap = np.abs(c[-1] - c[0])                             # C(180) vs C(-180 + da)
        assert (wrap < 15.0 * da).all(), (d, wrap)
        assert np.isfinite(c).all()


@pytest.mark.parametrize("m", MODELS, ids=lambda m: f"{m.name}-AR{m.aspect_ratio}")
def test_flat_plate_values_at_90_and_180(m):
    cf = SurfaceCoefficients(m)
    for a in (math.pi / 2, -math.pi / 2):
        cl, cd, _ = cf(a)
        assert 1.1 <= cd <= 2.0
        assert abs(cl) < 0.05
    cl, cd, cm = cf(math.pi)
    assert abs(cl) < 0.05 and abs(cf(-math.pi + 1e-9)[0]) < 0.05
    assert cd == pytest.approx(m.cd0)                           # edge-on, reversed
    assert abs(cm) < 1e-9


@pytest.mark.parametrize("m", MODELS, ids=lambda m: f"{m.name}-AR{m.aspect_ratio}")
def test_lift_slope_and_value_at_zero_as_configured(m):
    cf = SurfaceCoefficients(m)
    h = 1e-6
    slope = (cf(h)[0] - cf(-h)[0]) / (2 * h)
    assert slope == pytest.approx(m.cl_alpha_per_rad, rel=1e-6)
    cl, cd, cm = cf(0.0)
    assert cl == pytest.approx(m.cl0, abs=1e-12)
    assert cd == pytest.approx(m.cd0 + m.cl0 ** 2 / (math.pi * m.oswald * m.aspect_ratio))
    assert cm == pytest.approx(m.cm0)


@pytest.mark.parametrize("m", MODELS, ids=lambda m: f"{m.name}-AR{m.aspect_ratio}")
def test_no_constant_plateaus_and_a_stall(m):
    """No run of more than 1 deg where C_L or C_D stays constant (the ArduPilot SIM_Plane
    clamp made C_L constant from 73 to 180 deg, notes §1.7), and lift falls after a maximum
    between the stall angle's neighbourhood and 30 deg (a stall, not a linear C_L)."""
    cf = SurfaceCoefficients(m)
    a, cs = curves(cf, n=18001)
    c = cs[0.0]
    flat = np.abs(np.diff(c[:, :2], axis=0)) < 1e-12
    run = 0
    for row in flat.any(axis=1):
        run = run + 1 if row else 0
        assert run < 50                                          # 50 x 0.02 deg = 1 deg
    # a stall: the first local maximum of C_L above 0 lies within 6 deg of the stall angle,
    # below the linear extrapolation, and lift falls after it
    i0 = np.searchsorted(a, 0.0)
    d = np.diff(c[i0:, 0])
    k = i0 + int(np.argmax(d < 0))                                # first decrease
    assert abs(a[k] - m.stall_rad) < 6 * DEG, math.degrees(a[k])
    assert c[k, 0] < m.cl0 + m.cl_alpha_per_rad * m.stall_rad
    assert c[k + 50, 0] < c[k, 0]


def test_flat_plate_signs_behind_the_wing():
    """Flow from behind: lift reverses sign past 90 deg (C_L < 0 between 90 and 180 deg for a
    positive angle), drag falls back to C_D0 at 180 deg, the centre of pressure moves aft."""
    cf = SurfaceCoefficients(model())
    assert cf(135 * DEG)[0] < -0.5 and cf(-135 * DEG)[0] > 0.5
    assert cf(45 * DEG)[0] > 0.5 and cf(-45 * DEG)[0] < -0.5
    assert cf(90 * DEG)[2] < 0 and cf(-90 * DEG)[2] > 0            # nose-down at normal flow


def test_flap_shifts_the_angle_and_pitches_nose_down():
    """Thin-airfoil flap: dC_L/d delta = C_La tau, dC_m/d delta = -sin(th)(1 - cos th)/2
    (25 % chord: tau 0.609, -0.650 /rad)."""
    tau, cmd = flap_theory(0.25)
    assert tau == pytest.approx(0.6090, abs=1e-4)
    assert cmd == pytest.approx(-0.6495, abs=1e-4)
    m = model()
    cf = SurfaceCoefficients(m)
    h = 1e-6
    dcl = (cf(0.0, h, tau, cmd)[0] - cf(0.0, -h, tau, cmd)[0]) / (2 * h)
    dcm = (cf(0.0, h, tau, cmd)[2] - cf(0.0, -h, tau, cmd)[2]) / (2 * h)
    assert dcl == pytest.approx(m.cl_alpha_per_rad * tau, rel=1e-6)
    assert dcm == pytest.approx(cmd, rel=1e-6)


def test_default_flat_plate_drag_matches_the_notes():
    """notes §2.3: CD_fp(AR 5.45) = 1.40, CD_fp(8.5) = 1.54; lift slope 4.60 at AR 5.45."""
    assert default_flat_plate_cd(5.45) == pytest.approx(1.40, abs=0.005)
    assert default_flat_plate_cd(8.5) == pytest.approx(1.54, abs=0.01)
    assert default_lift_slope(5.45) == pytest.approx(4.60, abs=0.01)


def test_tiltrotor_control_surfaces_keep_flat_plate_drag_over_their_range():
    """The tiltrotor's ailerons, elevator and rudder, at their own chord fraction (thin-airfoil
    tau, C_md) over their whole deflection range: C_D(+-90 deg) stays in [1.1, 2.0] and every
    coefficient stays continuous across +-180 deg; a deflection changes C_L at 0 by C_La tau
    delta while attached, and the flat plate's lift at 90 deg is the shifted plate's
    2 sin^2 cos of 90 deg + tau delta (the plain flap's camber; |C_L| 0 at delta 0)."""
    surfaces = [s for s in load_airframe("tiltrotor").component("surfaces") if s.control]
    assert {s.control.channel for s in surfaces} == {0, 1, 3}
    for s in surfaces:
        cf = SurfaceCoefficients(s.model)
        c = s.control
        lo, hi = c.servo.range_rad
        for d in np.linspace(lo, hi, 11):
            for a in (math.pi / 2, -math.pi / 2):
                cl, cd, _ = cf(a, d, c.tau, c.cm_delta_per_rad)
                assert 1.1 <= cd <= 2.0, (s.name, d, a, cd)
                ae = a + c.tau * d
                assert cl == pytest.approx(2 * math.copysign(1, ae) * math.sin(ae) ** 2
                                           * math.cos(ae), abs=1e-9)
            wrap = np.subtract(cf(math.pi, d, c.tau, c.cm_delta_per_rad),
                               cf(-math.pi + 1e-7, d, c.tau, c.cm_delta_per_rad))
            assert np.abs(wrap).max() < 1e-5
            if abs(c.tau * d) < 0.5 * s.model.stall_rad:          # attached: the flap's lift
                assert cf(0.0, d, c.tau, c.cm_delta_per_rad)[0] == pytest.approx(
                    s.model.cl0 + s.model.cl_alpha_per_rad * c.tau * d, rel=0.02, abs=1e-3)
