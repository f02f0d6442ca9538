"""Tip targets -> (R_d, r_d): seed 001 eq. 29-33 read CoM-relative (notes 1.8): all four solutions,
continuity of the chosen one along the reaching manoeuvre, the singular hanging pose, the clamp."""
from __future__ import annotations

import numpy as np

from autopilot.control.hexarm import jets as jt
from autopilot.control.hexarm.ik import TipIK, ik_solutions
from autopilot.control.hexarm.model import G_NED, ArmModelParams, tip_from_com_frd
from autopilot.control.hexarm.reference import SepticProfile
from tests.unit.hexarm_sim import D0, DF, X0, XF

P = ArmModelParams()
P_OFFSET = ArmModelParams(shoulder_frd=(0.02, 0.0, 0.05))


def test_four_solutions_reproduce_the_target():
    rng = np.random.default_rng(7)
    for p in (P, P_OFFSET):
        L1, L2 = p.virtual_lengths()
        s0 = np.asarray(p.shoulder_frd) * p.m0 / p.m
        n = 0
        while n < 40:
            alpha = np.array([0.0, 0.0, -p.m * 9.80665]) + rng.normal(size=3) * 4.0
            x_d = rng.normal(size=3)
            d = rng.normal(size=3)
            d *= rng.uniform(0.08, 0.48) / np.linalg.norm(d)
            y_d = x_d + d
            sols = ik_solutions(p, alpha, x_d, y_d)
            b3 = -alpha / np.linalg.norm(alpha)
            w = np.linalg.norm((sols[0][0].T @ d)[[0, 2]] - s0[[0, 2]])
            if not abs(L1 - L2) < w < L1 + L2:
                continue
            n += 1
            assert len(sols) == 4
            distinct = {(round(r[0] % (2 * np.pi), 6), round(r[1], 6), round(Rd[0, 0], 6))
                        for Rd, r in sols}
            assert len(distinct) == 4
            for Rd, r in sols:
                assert np.allclose(Rd.T @ Rd, np.eye(3), atol=1e-12) and np.linalg.det(Rd) > 0
                assert np.allclose(Rd[:, 2], b3, atol=1e-12)         # R_d e = alpha/|alpha|
                tip = x_d + Rd @ tip_from_com_frd(p, r)
                assert np.linalg.norm(tip - y_d) < 1e-9


def _manoeuvre_ik(T=2.0, dt=1e-3):
    px = SepticProfile(0.0, X0, XF, T)
    py = SepticProfile(0.0, X0 + D0, XF + DF, T)
    ik = TipIK(P)
    ik.start(np.eye(3), np.array([0.43, -1.21]))
    out = []
    for t in np.arange(0.0, T + 0.3, dt):
        xd, yd = px.eval(t), py.eval(t)
        m = P.m
        alpha = (m * xd[2] - m * G_NED, m * xd[3], m * xd[4])      # on the reference: no error
        b3, _ = jt.normalize(alpha)
        b3 = jt.neg(b3)
        dj = (yd[0] - xd[0], yd[1] - xd[1], yd[2] - xd[2])
        cols, rj = ik.solve(b3, dj, np.eye(3))
        out.append((t, xd[0], yd[0], alpha[0], np.array([c[0] for c in cols]).T, rj))
    return out


def test_chosen_solution_is_continuous_along_the_manoeuvre_and_exact():
    run = _manoeuvre_ik()
    dt = run[1][0] - run[0][0]
    r = np.array([o[5][0] for o in run])
    rd = np.array([o[5][1] for o in run])
    rdd = np.array([o[5][2] for o in run])
    # no step larger than the rate itself allows (a branch switch moves r_d by > 0.1 rad)
    jumps = np.abs(np.diff(r, axis=0))
    assert np.all(jumps <= 1.01 * np.abs(rd).max(axis=0) * dt + 1e-9), jumps.max()
    # r_d' and r_d'' (analytic) against differences of r_d
    t = np.array([o[0] for o in run])
    inner = (t[1:-1] > 2 * dt) & (np.abs(t[1:-1] - 2.0) > 2 * dt)   # the septic's snap jumps at its ends
    assert np.allclose(((r[2:] - r[:-2]) / (2 * dt))[inner], rd[1:-1][inner], atol=2e-5)
    assert np.allclose(((rd[2:] - rd[:-2]) / (2 * dt))[inner], rdd[1:-1][inner], atol=2e-4)
    for t, x_d, y_d, alpha, Rd, (r_d, _, _) in run[::4]:
        tip = x_d + Rd @ tip_from_com_frd(P, r_d)
        assert np.linalg.norm(tip - y_d) < 1e-9
        # the chosen one is the nearest of the four to the previous step's (continuity)
        sols = ik_solutions(P, alpha, x_d, y_d)
        best = min(sols, key=lambda s: np.linalg.norm(np.angle(np.exp(1j * (s[1] - r_d)))))
        assert np.linalg.norm(np.angle(np.exp(1j * (best[1] - r_d)))) < 1e-9
    assert r[-1, 1] < 0.0 and Rd[0, 0] ** 2 + Rd[1, 0] ** 2 > 0.9     # elbow kept, still level-ish


def test_singular_hanging_pose_keeps_the_heading():
    ik = TipIK(P)
    yaw = 0.7
    R = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
    ik.start(R, np.zeros(2))
    b3 = jt.const(np.array([0.0, 0.0, 1.0]))
    L1, L2 = P.virtual_lengths()
    d = jt.const(np.array([0.0, 0.0, 0.45]))                # straight down the thrust axis
    cols, (r, r1, r2) = ik.solve(b3, d, R)
    assert ik.singular and np.all(np.isfinite(r)) and np.all(np.isfinite(r1))
    assert np.allclose(cols[0][0], R[:, 0], atol=1e-12)     # heading kept
    Rd = np.array([c[0] for c in cols]).T
    assert np.linalg.norm(Rd @ tip_from_com_frd(P, r) - d[0]) < 1e-9


def test_unreachable_target_is_clamped_and_reported():
    ik = TipIK(P)
    ik.start(np.eye(3), np.array([0.4, -1.2]))
    b3 = jt.const(np.array([0.0, 0.0, 1.0]))
    cols, (r, _, _) = ik.solve(b3, jt.const(np.array([0.9, 0.0, 0.2])), np.eye(3))
    assert ik.clamped and "clamped" in ik.clamp_reason
    L1, L2 = P.virtual_lengths()
    reach = np.linalg.norm(tip_from_com_frd(P, r))
    assert abs(reach - (L1 + L2 - ik.margin)) < 1e-9
    direction = tip_from_com_frd(P, r) / reach
    assert np.allclose(direction, np.array([0.9, 0.0, 0.2]) / np.linalg.norm([0.9, 0.0, 0.2]),
                       atol=1e-9)
    ik.solve(b3, jt.const(np.array([0.3, 0.0, 0.2])), np.eye(3))
    assert not ik.clamped


def _tip_move_from(r_now, preferred=None, d_end=(0.1, 0.0, 0.40), T=1.0, dt=1e-3):
    """A tip move from the tip of joints r_now (level, hovering) to d_end (FRD from the CoM),
    solved step by step as the controller does; the r_d jets along it."""
    ik = TipIK(P)
    ik.start(np.eye(3), np.asarray(r_now, float), preferred)
    b3 = jt.const(np.array([0.0, 0.0, 1.0]))            # body z (down), level
    py = SepticProfile(0.0, tip_from_com_frd(P, np.asarray(r_now, float)), np.array(d_end), T)
    out = []
    for t in np.arange(0.0, T + dt, dt):
        y = py.eval(t)
        cols, rj = ik.solve(b3, (y[0], y[1], y[2]), np.eye(3))
        out.append(rj[0].copy())
    return ik, np.array(out)


def test_elbow_branch_from_a_straight_elbow_is_the_preferred_one():
    """From the hanging pose (r = 0: both elbow branches equally near) the IK takes the
    preferred branch (ARM_IK_ELBOW; default -1, Fig. 3's r2 < 0) and keeps it; it ends at the
    notes' d0 joints (0.43, -1.21) with r2 < 0 all along, and the r_d path is continuous."""
    for pref, sign in ((None, -1.0), (-1, -1.0), (1, 1.0)):
        ik, rs = _tip_move_from((0.0, 0.0), pref)
        assert ik.elbow == sign
        assert np.all(sign * rs[5:, 1] > 0.0)                # on the branch once the elbow bends
        assert np.max(np.abs(np.diff(rs, axis=0))) < 0.02    # no jump (1 ms steps)
        end = tip_from_com_frd(P, rs[-1])
        assert np.linalg.norm(end - np.array([0.1, 0.0, 0.40])) < 1e-9
    _, rs = _tip_move_from((0.0, 0.0))
    assert np.allclose(rs[-1], (0.43, -1.21), atol=0.01)


def test_elbow_branch_follows_the_bent_arm_whatever_the_preference():
    """A bent elbow fixes the branch: the sign of the current r2 (the continuous choice; the
    preference only resolves the straight elbow)."""
    for r_now, sign in (((0.3, 0.6), 1.0), ((-0.3, -0.6), -1.0), ((0.0, 0.06), 1.0)):
        for pref in (-1, 1):
            ik, rs = _tip_move_from(r_now, pref, d_end=(0.25, 0.0, 0.30))
            assert ik.elbow == sign, (r_now, pref)
            assert np.all(sign * rs[:, 1] > 0.0)
    ik, _ = _tip_move_from((0.0, 0.03), 1, d_end=(0.25, 0.0, 0.30))   # |r2| < 0.05: straight
    assert ik.elbow == 1.0
    ik, _ = _tip_move_from((0.0, 0.03), -1, d_end=(0.25, 0.0, 0.30))
    assert ik.elbow == -1.0
