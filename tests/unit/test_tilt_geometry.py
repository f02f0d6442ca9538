"""BioTetra geometry (seed 000 eq. 1, 2, 9, 16) as sitl/tilt_modules.py builds it."""
import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.tilt_modules import (COS_GAMMA, angle_to_pwm, pwm_to_angle, recover_tilt,
                               seed_base_rotation_zup, tilt_direction, tilt_modules_of)


@pytest.fixture(scope="module")
def tm():
    return tilt_modules_of(load_airframe("biotetra"))


def _rodrigues(axis, angle):
    k = np.asarray(axis) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def test_tetrahedron_positions(tm):
    p = tm.positions_frd_m
    assert np.allclose(np.linalg.norm(p, axis=1), 0.25)
    assert np.allclose(p.sum(axis=0), 0.0)
    for i in range(4):
        for j in range(i + 1, 4):       # regular tetrahedron: cos = -1/3 between vertices
            assert math.isclose(p[i] @ p[j] / 0.25 ** 2, -1.0 / 3.0, abs_tol=1e-12)
    assert p[0][2] > 0 and p[2][2] > 0 and p[1][2] < 0 and p[3][2] < 0   # 1, 3 below (FRD z down)


def test_thrust_axis_perpendicular_to_arm_at_zero_tilt(tm):
    """At alpha = beta = 0 each rotor disk contains its arm: the thrust axis is perpendicular
    to the arm (d_i . p_i = 0) and tilted by gamma from the vertical (cos gamma = sqrt(6)/3)."""
    for i in range(4):
        d = tm.thrust_dir_frd(i, 0.0, 0.0)
        assert abs(d @ tm.positions_frd_m[i]) < 1e-12
        assert math.isclose(-d[2], COS_GAMMA, rel_tol=1e-12)


def test_matches_printed_eq2_o_matrix():
    """Eq. (2)'s columns (seed frame) are R_Z((i-1)pi/2) R_Y(beta +- gamma) R_X(alpha) e_z."""
    a, b = 0.3, -0.7
    sg, cg = math.sqrt(3) / 3, math.sqrt(6) / 3
    g = math.atan2(sg, cg)
    s, c = math.sin, math.cos
    printed = [(s(b + g) * c(a), -s(a), c(b + g) * c(a)), (s(a), c(a) * s(b - g), c(a) * c(b - g)),
               (-s(b + g) * c(a), s(a), c(b + g) * c(a)), (-s(a), -s(b - g) * c(a), c(b - g) * c(a))]
    for i in range(4):
        # our alpha is eq. (2)'s -alpha (eq. 16 sign), see sitl/tilt_modules.py
        o = seed_base_rotation_zup(i) @ tilt_direction(-a, b)
        assert np.allclose(o, printed[i], atol=1e-12)


def test_hinge_axes_by_finite_differences(tm):
    """Turning the thrust direction physically about the hinge axes reproduces d(alpha, beta)."""
    rng = np.random.default_rng(1)
    for i in range(4):
        for _ in range(5):
            a, b, da = rng.uniform(-3, 3), rng.uniform(-3, 3), rng.uniform(-1, 1)
            d0 = tm.thrust_dir_frd(i, a, b)
            rot_b = _rodrigues(tm.beta_axis_frd(i), da)
            assert np.allclose(rot_b @ d0, tm.thrust_dir_frd(i, a, b + da), atol=1e-12)
            rot_a = _rodrigues(tm.alpha_axis_frd(i, b), da)
            assert np.allclose(rot_a @ d0, tm.thrust_dir_frd(i, a + da, b), atol=1e-12)


def test_recover_tilt_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(200):
        f, a, b = rng.uniform(0.1, 8), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)
        f2, a2, b2 = recover_tilt(f * tilt_direction(a, b))
        assert math.isclose(f2, f, rel_tol=1e-12)
        assert math.isclose(a2, a, abs_tol=1e-9) and math.isclose(b2, b, abs_tol=1e-9)


def test_servo_pwm_round_trip():
    for a in np.linspace(-3.1, 3.1, 13):
        assert math.isclose(pwm_to_angle(angle_to_pwm(a)), a, abs_tol=1e-12)
    assert math.isclose(pwm_to_angle(angle_to_pwm(2 * math.pi + 0.5)), 0.5, abs_tol=1e-12)


def test_ideal_variant_inherits(tm):
    ideal = load_airframe("biotetra_ideal")
    assert tilt_modules_of(ideal).ideal_actuators and not tm.ideal_actuators
    assert ideal.mass_kg == load_airframe("biotetra").mass_kg


@pytest.mark.parametrize("name", ["biotetra", "biotetra_ideal", "biotetra_rtk"])
def test_yaml_hinges_are_the_seeds_eq1_eq2_geometry(name):
    """The numbers written in biotetra.yaml (four 2-DOF hinges, one rotor each) are eq. (1)'s
    positions and eq. (2)'s base rotations converted to FRD: pivot = C l P_i, beta (outer) axis
    B_i e_y, alpha (inner) axis -B_i e_x, rotor axis B_i e_z, B_i = C R_i; and the live rotor
    axis of the generic hinge formula equals eq. (16)'s B_i g(alpha, beta)."""
    from sitl.tilt_modules import C_FLU_TO_FRD, seed_positions_zup
    af = load_airframe(name)
    p = (C_FLU_TO_FRD @ seed_positions_zup(0.25)).T
    rng = np.random.default_rng(2)
    for i, (r, h) in enumerate(zip(af.rotors, af.hinges)):
        b = C_FLU_TO_FRD @ seed_base_rotation_zup(i)
        assert r.mount == h.name and h.dof == 2
        assert np.allclose(h.pivot_frd_m, p[i], atol=1e-15)
        assert np.allclose(r.position_frd_m, p[i], atol=1e-15)
        assert np.allclose(h.axes[0].axis_frd, b[:, 1], atol=1e-15)        # beta, outer
        assert np.allclose(h.axes[1].axis_frd, -b[:, 0], atol=1e-15)       # alpha, inner
        assert np.allclose(r.axis_frd, b[:, 2], atol=1e-15)
        assert np.allclose(h.frame_frd, b, atol=1e-15)
        for _ in range(5):
            al, be = rng.uniform(-3.1, 3.1, 2)
            assert np.allclose(h.rotation([be, al]) @ r.axis_frd, b @ tilt_direction(al, be),
                               atol=1e-12)
