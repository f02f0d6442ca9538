"""The Cayley retraction (seed 001 eq. 20-22) and the identities Prop. 2 rests on (notes 1.5, 1.7)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.control.hexarm.cayley import (cay, cay_inv, cayley_attitude_potential, dcay,
                                             dcay_inv)
from autopilot.control.hexarm.model import hat, vee
from sitl.geometry import quat_to_matrix


def _expm(w):
    th = np.linalg.norm(w)
    if th < 1e-15:
        return np.eye(3)
    K = hat(w / th)
    return np.eye(3) + math.sin(th) * K + (1 - math.cos(th)) * K @ K


def test_cay_is_a_rotation_and_inverts():
    rng = np.random.default_rng(0)
    for _ in range(50):
        rho = rng.normal(size=3) * 2.0
        R = cay(rho)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-13) and abs(np.linalg.det(R) - 1) < 1e-13
        assert np.allclose(cay_inv(R), rho, atol=1e-11)
        # eq. 21 as printed: -2 [(I+R)^-1 (I-R)]^vee
        assert np.allclose(-2.0 * vee(np.linalg.solve(np.eye(3) + R, np.eye(3) - R)), rho, atol=1e-11)
        # closed form (I - rho^/2)^-1 (I + rho^/2)
        H = hat(rho)
        assert np.allclose(np.linalg.solve(np.eye(3) - H / 2, np.eye(3) + H / 2), R, atol=1e-12)
        # rotation angle: |rho| = 2 tan(theta/2)
        th = math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2)))
        assert abs(np.linalg.norm(rho) - 2 * math.tan(th / 2)) < 1e-9
    q = rng.normal(size=4)
    R = quat_to_matrix(tuple(q / np.linalg.norm(q)))
    assert np.allclose(cay(cay_inv(R)), R, atol=1e-12)


def test_definition_III_1_and_dcay_properties():
    """R = I + rho^ dcay(rho), R' = I - rho^ dcay(rho)', dcay(rho)' = dcay(-rho), dcay_inv inverts."""
    rng = np.random.default_rng(1)
    for _ in range(50):
        rho = rng.normal(size=3) * 1.5
        R, D = cay(rho), dcay(rho)
        assert np.allclose(R, np.eye(3) + hat(rho) @ D, atol=1e-13)
        assert np.allclose(R.T, np.eye(3) - hat(rho) @ D.T, atol=1e-13)
        assert np.allclose(D.T, dcay(-rho), atol=1e-15)
        assert np.allclose(dcay_inv(rho) @ D, np.eye(3), atol=1e-13)
        assert np.allclose(hat(rho) @ D, D @ hat(rho), atol=1e-13)


def test_trivializations_and_error_kinematics():
    """Rdot R' = (dcay(rho) rhodot)^ (right), and along Qdot = Q e_w^: e_R_dot = dcay^-1(-e_R) e_w."""
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(20):
        rho, rhod = rng.normal(size=3), rng.normal(size=3)
        Rdot = (cay(rho + h * rhod) - cay(rho - h * rhod)) / (2 * h)
        assert np.allclose(vee(Rdot @ cay(rho).T), dcay(rho) @ rhod, atol=1e-8)
        assert np.allclose(vee(cay(rho).T @ Rdot), dcay(-rho) @ rhod, atol=1e-8)
        Q, e_w = cay(rho), rng.normal(size=3)
        fd = (cay_inv(Q @ _expm(h * e_w)) - cay_inv(Q @ _expm(-h * e_w))) / (2 * h)
        assert np.allclose(fd, dcay_inv(-rho) @ e_w, atol=1e-7)
        # Psi = 2 k_R ln(1 + |e_R|^2/4) has dPsi/dt = k_R e_R' e_w exactly (notes 1.7 (B))
        kR = 9.0
        dpsi = (cayley_attitude_potential(kR, cay_inv(Q @ _expm(h * e_w)))
                - cayley_attitude_potential(kR, cay_inv(Q @ _expm(-h * e_w)))) / (2 * h)
        assert abs(dpsi - kR * rho @ e_w) < 1e-6 * max(1.0, abs(dpsi))
        # ... whereas k_R/2 |e_R|^2 grows by the factor (1 + |e_R|^2/4) (the proof's gap)
        assert abs(kR * rho @ (dcay_inv(-rho) @ e_w) - (1 + rho @ rho / 4) * kR * rho @ e_w) < 1e-9
        # a rotation leaves its axis fixed: R'R_d e_R = e_R with e_R = cay^-1(R_d'R)
        assert np.allclose(Q.T @ rho, rho, atol=1e-12)
