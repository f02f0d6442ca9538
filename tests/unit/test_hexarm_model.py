"""Seed 001's model for control (eq. 3-13) against MuJoCo's own mass matrix and accelerations
(HEXARM_NOTES 4.1), and the closed forms it must satisfy."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from autopilot.control.hexarm.model import (ArmModel, ArmModelParams, E_LIFT_FRD,
                                            com_offset_frd, com_offset_jacobian_frd, hat,
                                            mass_matrix_base, reduced_dynamics, tip_frd,
                                            tip_from_com_frd)
from tests.unit.hexarm_mjcf import (apply_inputs, build_model, full_mass_matrix, quat_to_R,
                                    set_state)

RECOMMENDED = ArmModelParams()
# an asymmetric set: shoulder off the CoM (with a lateral part), unequal links and inertias
ODD = ArmModelParams(m0=0.9, J0=(4e-3, 5e-3, 7e-3), shoulder_frd=(0.02, 0.01, 0.06),
                     m1=0.15, m2=0.25, l1=0.25, l2=0.35, J1=(1.15e-3, 1.1e-3, 9e-5),
                     J2=(2.45e-3, 2.4e-3, 1.1e-4))


def _random_rotation(rng):
    q = rng.normal(size=4)
    return quat_to_R(q / np.linalg.norm(q))


def _T(R):
    """qvel = T xi0: MuJoCo's (origin velocity world, angular body, joints) from (omega0, v0 body, rdot)."""
    T = np.zeros((8, 8))
    T[0:3, 3:6] = R
    T[3:6, 0:3] = np.eye(3)
    T[6:8, 6:8] = np.eye(2)
    return T


@pytest.mark.parametrize("p", [RECOMMENDED, ODD], ids=["recommended", "offset_shoulder"])
def test_mass_matrix_equals_mujoco(p):
    m, d = build_model(p)
    rng = np.random.default_rng(3)
    worst = 0.0
    for _ in range(25):
        R = _random_rotation(rng)
        r = rng.uniform(-3.0, 3.0, 2)
        set_state(m, d, R, rng.normal(size=3), rng.normal(size=3), rng.normal(size=3), r,
                  rng.normal(size=2))
        M_mj = _T(R).T @ full_mass_matrix(m, d) @ _T(R)
        M0 = mass_matrix_base(p, r)
        worst = max(worst, float(np.abs(M0 - M_mj).max()))
        # the partition of eq. 4: v-block m I3, C = -m p_c^, M_vr = m dp_c/dr
        pc = com_offset_frd(p, r)
        assert np.allclose(M0[3:6, 3:6], p.m * np.eye(3), atol=1e-12)
        assert np.allclose(M0[3:6, 0:3], -p.m * hat(pc), atol=1e-12)
        assert np.allclose(M0[3:6, 6:8], p.m * com_offset_jacobian_frd(p, r), atol=1e-12)
        # eq. 8 (with its 1/m): the CoM MuJoCo computes; eq. 28: the tip
        assert np.allclose(d.subtree_com[1], d.qpos[0:3] + R @ pc, atol=1e-12)
        assert np.allclose(d.site_xpos[0], d.qpos[0:3] + R @ tip_frd(p, r), atol=1e-12)
    assert worst < 1e-9, worst


@pytest.mark.parametrize("p", [RECOMMENDED, ODD], ids=["recommended", "offset_shoulder"])
def test_reduced_mass_matrix_schur_ke_and_derivatives(p):
    rng = np.random.default_rng(4)
    full, fast = ArmModel(p), ArmModel(p)
    for _ in range(20):
        r = rng.uniform(-3.0, 3.0, 2)
        full.evaluate(r)
        fast.evaluate_reduced(r)
        M0 = full.M0
        idx = [0, 1, 2, 6, 7]
        schur = M0[np.ix_(idx, idx)] - M0[3:6, idx].T @ M0[3:6, idx] / p.m      # eq. 13
        assert np.allclose(full.M, schur, atol=1e-14)
        assert np.allclose(fast.M, schur, atol=1e-14)
        assert np.allclose(fast.dM, full.dM, atol=1e-14)
        assert np.allclose(fast.C, full.C, atol=1e-14) and np.allclose(fast.Mvr, full.Mvr, atol=1e-14)
        assert np.all(np.linalg.eigvalsh(fast.M) > 0.0)
        # dM/dr against central differences
        h = 1e-6
        for k in range(2):
            e = np.zeros(2)
            e[k] = h
            fd = (ArmModel(p).evaluate(r + e).M - ArmModel(p).evaluate(r - e).M) / (2 * h)
            assert np.allclose(fast.dM[k], fd, atol=1e-8)
        # kinetic energy splits exactly (eq. 5-6, 13): 1/2 xi0'M0 xi0 = 1/2 m|v|^2 + 1/2 xi'M xi
        om, v0, rd = rng.normal(size=3), rng.normal(size=3), rng.normal(size=2)
        xi0 = np.concatenate([om, v0, rd])
        v = v0 + (fast.Mvr @ rd + fast.C @ om) / p.m
        xi = np.concatenate([om, rd])
        ke0 = 0.5 * xi0 @ M0 @ xi0
        assert abs(ke0 - (0.5 * p.m * v @ v + 0.5 * xi @ fast.M @ xi)) < 1e-12 * max(1.0, ke0)
        # the virtual manipulator (notes 1.8): pt - p_c = s m0/m + L1 u1 + L2 u12
        L1, L2 = p.virtual_lengths()
        u1 = np.array([-np.sin(r[0]), 0.0, np.cos(r[0])])
        u12 = np.array([-np.sin(r.sum()), 0.0, np.cos(r.sum())])
        s0 = np.asarray(p.shoulder_frd) * p.m0 / p.m
        assert np.allclose(tip_from_com_frd(p, r), s0 + L1 * u1 + L2 * u12, atol=1e-15)


@pytest.mark.parametrize("p", [RECOMMENDED, ODD], ids=["recommended", "offset_shoulder"])
def test_prop1_accelerations_equal_mujoco(p):
    """Prop. 1 (eq. 10-12, the lift terms with minus signs) against MuJoCo's qacc; the seed's
    garbled '+' reading must fail."""
    m, d = build_model(p)
    model = ArmModel(p)
    rng = np.random.default_rng(5)
    worst = 0.0
    for _ in range(25):
        R = _random_rotation(rng)
        r = rng.uniform(-3.0, 3.0, 2)
        om, rd = rng.normal(size=3) * 2.0, rng.normal(size=2) * 3.0
        set_state(m, d, R, rng.normal(size=3), rng.normal(size=3), om, r, rd)
        u, tau, tau_r = rng.uniform(5.0, 20.0), rng.normal(size=3), rng.normal(size=2)
        apply_inputs(m, d, u, tau, tau_r)
        mujoco.mj_forward(m, d)
        model.evaluate_reduced(r)
        xdd, om_dot, rdd = reduced_dynamics(model, R, om, rd, u, tau, tau_r)
        worst = max(worst, float(np.abs(om_dot - d.qacc[3:6]).max()),
                    float(np.abs(rdd - d.qacc[6:8]).max()))
    assert worst < 1e-6, worst
    # the '+' reading of the lift terms is inconsistent with MuJoCo
    eu = E_LIFT_FRD * u
    model.evaluate_reduced(r)
    wrong_tau = tau + 2.0 * model.C.T @ eu / p.m
    wrong_tr = tau_r + 2.0 * model.Mvr.T @ eu / p.m
    _, om_w, rdd_w = reduced_dynamics(model, R, om, rd, u, wrong_tau, wrong_tr)
    assert max(np.abs(om_w - d.qacc[3:6]).max(), np.abs(rdd_w - d.qacc[6:8]).max()) > 0.1


def _rk4_free(model, p, R, om, rd, r, h, n):
    """Free flight (no gravity, no inputs) of Prop. 1 by RK4 on (R, omega, r, rdot)."""
    from autopilot.control.hexarm.cayley import cay

    def f(om_, r_, rd_):
        model.evaluate_reduced(r_)
        _, a, b = reduced_dynamics(model, np.eye(3), om_, rd_, 0.0, np.zeros(3), np.zeros(2),
                                   a_g=np.zeros(3))
        return a, b

    for _ in range(n):
        k1 = f(om, r, rd)
        k2 = f(om + h / 2 * k1[0], r + h / 2 * rd, rd + h / 2 * k1[1])
        k3 = f(om + h / 2 * k2[0], r + h / 2 * (rd + h / 2 * k1[1]), rd + h / 2 * k2[1])
        k4 = f(om + h * k3[0], r + h * (rd + h / 2 * k2[1]), rd + h * k3[1])
        # attitude: one Cayley step with the RK4-averaged rate (enough for the 1e-5 check)
        w_avg = (om + 2 * (om + h / 2 * k2[0]) + 2 * (om + h / 2 * k3[0]) + (om + h * k3[0])) / 6
        R = R @ cay(h * w_avg)
        r = r + h * (rd + h / 6 * (k1[1] + k2[1] + k3[1]))
        om = om + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        rd = rd + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return R, om, r, rd


def test_free_flight_conserves_energy_and_angular_momentum():
    """No gravity, no inputs: 1/2 xi'M xi and the world angular momentum about the CoM, R mu,
    are constants of Prop. 1 (eq. 11-12 with tau = tau_r = u = 0)."""
    p = RECOMMENDED
    model = ArmModel(p)
    R = np.eye(3)
    om, rd, r = np.array([0.5, -1.0, 0.8]), np.array([2.0, -3.0]), np.array([0.3, -1.2])

    def invariants(R_, om_, r_, rd_):
        model.evaluate_reduced(r_)
        xi = np.concatenate([om_, rd_])
        mom = model.M @ xi
        return 0.5 * xi @ mom, R_ @ mom[0:3]

    e0, L0 = invariants(R, om, r, rd)
    R1, om1, r1, rd1 = _rk4_free(model, p, R, om, rd, r, 5e-4, 2000)       # 1 s
    e1, L1 = invariants(R1, om1, r1, rd1)
    assert abs(e1 - e0) / e0 < 1e-8, (e0, e1)
    assert np.linalg.norm(L1 - L0) / np.linalg.norm(L0) < 1e-5, (L0, L1)
