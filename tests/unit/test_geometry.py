"""sitl.geometry against scipy.spatial.transform.Rotation on random inputs.

Conventions: q = (w, x, y, z); q_ned_frd rotates FRD vectors into NED (scipy's active rotation
of the same quaternion); Euler ZYX = scipy's intrinsic "ZYX" (yaw, pitch, roll).
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from sitl import geometry as g

rng = np.random.default_rng(20261218)
N = 200


def _rot(q) -> Rotation:
    """scipy's Rotation of q = (w, x, y, z) (scipy orders quaternions x, y, z, w)."""
    q = np.asarray(q, float)
    return Rotation.from_quat(q[..., [1, 2, 3, 0]])


def _wxyz(r: Rotation):
    return tuple(float(c) for c in r.as_quat()[[3, 0, 1, 2]])


def _quats(n=N):
    return [_wxyz(r) for r in Rotation.random(n, random_state=rng)]


def _vecs(n=N):
    return [tuple(float(c) for c in v) for v in rng.normal(size=(n, 3)) * 3.0]


def _same_rotation(a, b, tol=1e-12):
    """Equal as rotations: q and -q are the same attitude."""
    a, b = np.asarray(a), np.asarray(b)
    assert min(np.abs(a - b).max(), np.abs(a + b).max()) < tol, (a, b)


def test_gravity_is_standard_gravity():
    assert g.G == 9.80665


def test_product_and_conjugate_compose_like_scipy():
    for a, b in zip(_quats(), _quats()):
        _same_rotation(g.quat_mul(a, b), _wxyz(_rot(a) * _rot(b)))
        _same_rotation(g.quat_conj(a), _wxyz(_rot(a).inv()))
        _same_rotation(g.quat_mul(a, g.quat_conj(a)), g.Q_IDENTITY)


def test_rotate_both_ways_and_matrices():
    for q, v in zip(_quats(), _vecs()):
        r = _rot(q)
        np.testing.assert_allclose(g.rotate_frd_to_ned(q, v), r.apply(v), atol=1e-12)
        np.testing.assert_allclose(g.rotate_ned_to_frd(q, v), r.apply(v, inverse=True), atol=1e-12)
        np.testing.assert_allclose(g.quat_to_matrix(q), r.as_matrix(), atol=1e-12)
        np.testing.assert_allclose(np.reshape(g.quat_to_rot(*q), (3, 3)), r.as_matrix(), atol=1e-12)
        _same_rotation(g.quat_from_matrix(r.as_matrix()), q)
        assert g.quat_from_matrix(r.as_matrix())[0] >= 0.0


def test_from_matrix_near_every_branch():
    # rotations by ~pi about each axis (w ~ 0: the x, y, z branches of Shepperd's method)
    for axis in np.eye(3).tolist() + [[1, 1, 0], [0, 1, 1], [1, 0, 1]]:
        for ang in (math.pi, math.pi - 1e-6, 1e-9, 0.0):
            r = Rotation.from_rotvec(np.asarray(axis, float) / np.linalg.norm(axis) * ang)
            _same_rotation(g.quat_from_matrix(r.as_matrix()), _wxyz(r), 1e-9)


def test_euler_zyx_both_ways():
    for q in _quats():
        roll, pitch, yaw = g.quat_to_euler(q)
        np.testing.assert_allclose((yaw, pitch, roll), _rot(q).as_euler("ZYX"), atol=1e-9)
        _same_rotation(g.euler_to_quat(roll, pitch, yaw), q, 1e-12)
    angles = np.column_stack([rng.uniform(-math.pi, math.pi, N), rng.uniform(-1.5, 1.5, N),
                              rng.uniform(-math.pi, math.pi, N)])
    for roll, pitch, yaw in angles:
        ref = _wxyz(Rotation.from_euler("ZYX", [yaw, pitch, roll]))
        _same_rotation(g.euler_to_quat(roll, pitch, yaw), ref)
    qs = np.array(_quats())
    np.testing.assert_allclose(g.quat_to_euler_array(qs)[:, ::-1],
                               _rot(qs).as_euler("ZYX"),
                               atol=1e-9)


def test_euler_rates_match_the_derivative_of_the_angles():
    """Integrate q' = q (0, w)/2 over a short step and difference scipy's Euler angles."""
    dt = 1e-6
    for q, w in zip(_quats(50), _vecs(50)):
        r = _rot(q)
        yaw, pitch, roll = r.as_euler("ZYX")
        if abs(math.cos(pitch)) < 0.05:
            continue
        r2 = r * Rotation.from_rotvec(np.asarray(w) * dt)     # body rates act on the right
        d = (r2.as_euler("ZYX") - (yaw, pitch, roll) + math.pi) % (2 * math.pi) - math.pi
        np.testing.assert_allclose(g.euler_rates(roll, pitch, *w), d[::-1] / dt, rtol=1e-4,
                                   atol=1e-4)


def test_angle_between_axis_angle_and_normalize():
    for a, b in zip(_quats(), _quats()):
        ref = (_rot(a).inv() * _rot(b)).magnitude()
        assert g.quat_angle_between(a, b) == pytest.approx(ref, abs=1e-7)
        assert g.quat_angle_between(a, tuple(-c for c in a)) == pytest.approx(0.0, abs=1e-7)
    for axis, ang in zip(_vecs(), rng.uniform(-3, 3, N)):
        ref = Rotation.from_rotvec(np.asarray(axis) / np.linalg.norm(axis) * ang)
        _same_rotation(g.quat_from_axis_angle(axis, ang), _wxyz(ref))
    assert g.quat_from_axis_angle((0.0, 0.0, 0.0), 1.0) == g.Q_IDENTITY
    q = _quats(1)[0]
    s = tuple(-3.0 * c for c in q)
    n = g.quat_normalize(s)
    _same_rotation(n, q)
    assert n[0] >= 0.0
    assert g.quat_normalize((0.0, 0.0, 0.0, 0.0)) == g.Q_IDENTITY
    assert g.quat_normalize((math.nan, 0.0, 0.0, 1.0)) == g.Q_IDENTITY


def test_elementary_rotations_and_skew():
    for a, v, u in zip(rng.uniform(-4, 4, N), _vecs(), _vecs()):
        for fn, axis in ((g.rot_x, "x"), (g.rot_y, "y"), (g.rot_z, "z")):
            np.testing.assert_allclose(fn(a), Rotation.from_euler(axis, a).as_matrix(), atol=1e-12)
        np.testing.assert_allclose(g.skew(v) @ np.asarray(u), np.cross(v, u), atol=1e-12)
        np.testing.assert_allclose(g.skew(v), -g.skew(v).T)


def test_wrap_pi_on_floats_and_arrays():
    a = rng.uniform(-50, 50, N)
    w = g.wrap_pi(a)
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert g.wrap_pi(math.pi) == -math.pi and g.wrap_pi(0.5) == 0.5
    assert isinstance(g.wrap_pi(7.0), float)


def test_finiteness():
    assert g.finite(1, 2.5, -0.0) and g.finite()
    assert not g.finite(1.0, math.nan) and not g.finite(math.inf) and not g.finite(-math.inf)
    assert not g.finite("1") and not g.finite(None) and not g.finite(1 + 2j)
    assert g.finite3((1.0, 2.0, 3.0)) and g.finite3(np.array([1.0, -2.0, 0.0]))
    for bad in (math.nan, math.inf, -math.inf):
        for i in range(3):
            v = [1.0, 2.0, 3.0]
            v[i] = bad
            assert not g.finite3(v)
    assert not g.finite3((math.inf, -math.inf, 0.0))
