"""The Cayley retraction on SO(3) and the identities Prop. 2 needs (seed 001 eq. 20-22, notes 1.5).

    cay(rho)     = I + 4/(4+|rho|^2) (rho^ + rho^2/2)                    (20)
    cay^-1(R)    = -2 [(I+R)^-1 (I-R)]^vee                               (21)
    dcay(rho)    = 2/(4+|rho|^2) (2 I + rho^)                            (22, right trivialization)
    dcay^-1(rho) = I - rho^/2 + rho rho'/4                               (not printed; gcop so3.cc)
Def. III.1, clean: R = cay(rho) = I + rho^ dcay(rho), and dcay(rho)' = dcay(-rho).
Error kinematics: Q = cay(e_R), Qdot = Q e_w^  =>  e_R_dot = dcay^-1(-e_R) e_w.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.control.hexarm.model import hat

_I3 = np.eye(3)


def cay(rho) -> np.ndarray:
    """Eq. 20."""
    rho = np.asarray(rho, float)
    H = hat(rho)
    return _I3 + 4.0 / (4.0 + rho @ rho) * (H + 0.5 * H @ H)


def cay_inv(R) -> np.ndarray:
    """Eq. 21 in the closed form 2 vee(R - R') / (1 + tr R) (the same map; singular at a half turn)."""
    R = np.asarray(R, float)
    den = 1.0 + R[0, 0] + R[1, 1] + R[2, 2]
    return 2.0 / den * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])


def dcay(rho) -> np.ndarray:
    """Eq. 22: Rdot R' = (dcay(rho) rhodot)^ for R = cay(rho)."""
    rho = np.asarray(rho, float)
    return 2.0 / (4.0 + rho @ rho) * (2.0 * _I3 + hat(rho))


def dcay_inv(rho) -> np.ndarray:
    """Inverse of dcay(rho)."""
    rho = np.asarray(rho, float)
    return _I3 - 0.5 * hat(rho) + 0.25 * np.outer(rho, rho)


def cayley_attitude_potential(k_R: float, e_R) -> float:
    """Psi(e_R) = 2 k_R ln(1 + |e_R|^2/4): the attitude term of V for which dPsi/dt = k_R e_R' e_w
    exactly with the Cayley retraction (notes 1.7 (B); eq. 39's k_R/2 |e_R|^2 holds for exp only)."""
    e_R = np.asarray(e_R, float)
    return 2.0 * k_R * math.log1p(0.25 * float(e_R @ e_R))
