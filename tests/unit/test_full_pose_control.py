"""Full-pose control laws (seed 000 eq. 26-28): autopilot/control/full_pose.py."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from autopilot.control.full_pose import (FullPoseController, attitude_error,
                                         full_pose_config_from_params)
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import Estimate, Setpoint, SetpointKind
from sitl.airframe import load_airframe

from sitl.geometry import G  # noqa: E402


@pytest.fixture()
def ctl():
    af = load_airframe("biotetra_ideal")
    p = ParamStore(load_schema(), {}, None)
    return FullPoseController(af, full_pose_config_from_params(p))


def _q(rot: Rotation):
    x, y, z, w = rot.as_quat()
    return (w, x, y, z)


def test_hover_force_is_weight_at_any_attitude(ctl):
    for rot in Rotation.random(20, random_state=2):
        est = Estimate(0.0, (0, 0, -1), (0, 0, 0), _q(rot), (0, 0, 0))
        sp = Setpoint(0.0, SetpointKind.POSITION, pos_ned_m=(0, 0, -1), q_ned_frd=_q(rot))
        w = ctl.update(est, sp)
        f_ned = rot.apply(w.force_frd_n)
        assert np.allclose(f_ned, (0, 0, -ctl.mass * G), atol=1e-9)
        assert np.allclose(w.torque_frd_nm, 0.0, atol=1e-12)


def test_attitude_error_short_way_and_sign():
    q = _q(Rotation.from_euler("y", 10, degrees=True))
    d_eta, ang = attitude_error(q, (1, 0, 0, 0))
    assert math.isclose(ang, math.radians(10), rel_tol=1e-9)
    assert d_eta[1] > 0 and abs(d_eta[0]) < 1e-12
    # -q is the same rotation: same error
    d2, a2 = attitude_error(tuple(-v for v in q), (1, 0, 0, 0))
    assert np.allclose(d2, d_eta) and math.isclose(a2, ang)
    # 350 deg away is 10 deg the other way
    _, a3 = attitude_error(_q(Rotation.from_euler("y", 350, degrees=True)), (1, 0, 0, 0))
    assert math.isclose(a3, math.radians(10), rel_tol=1e-9)


def _simulate(ctl, sp_fn, t_end, dt=0.004, p0=(0, 0, 0), rot0=None):
    """Rigid body of eq. 12-13 with the controller's wrench applied exactly (ideal allocation)."""
    p, v = np.array(p0, float), np.zeros(3)
    rot = rot0 or Rotation.identity()
    w = np.zeros(3)
    j = np.array(ctl.inertia)
    log = []
    t = 0.0
    while t < t_end:
        est = Estimate(t, tuple(p), tuple(v), _q(rot), tuple(w))
        sp = sp_fn(t)
        wr = ctl.update(est, sp)
        log.append((t, p.copy(), rot, sp))
        for _ in range(4):                       # 1 kHz integration, wrench held
            h = dt / 4
            a = rot.apply(wr.force_frd_n) / ctl.mass + (0, 0, G)
            wdot = (np.array(wr.torque_frd_nm) - np.cross(w, j * w)) / j
            v += a * h
            p += v * h
            w += wdot * h
            rot = rot * Rotation.from_rotvec(w * h)
        t += dt
    return log


def test_position_step_converges_critically_damped(ctl):
    sp = Setpoint(0.0, SetpointKind.POSITION, pos_ned_m=(1.0, -0.5, -2.0))
    log = _simulate(ctl, lambda t: sp, 6.0, p0=(0, 0, -1))
    err = [np.linalg.norm(x[1] - np.array(sp.pos_ned_m)) for x in log]
    assert err[-1] < 2e-3
    # triple pole at -2 (Kp 12, Kd 6, Ki 8, integrator within 1 m). A raw 1.5 m step overshoots
    # by ~15 % (measured 0.154 m: the zeros of the PID); GUIDED paths reach it shaped.
    xs = [x[1][0] for x in log]
    assert max(xs) < 1.2


def test_attitude_full_turn_about_y_while_holding_position(ctl):
    """A 360 deg pitch target path at 36 deg/s with its rate feed-forward: tracked, position held."""
    T = 10.0

    def sp(t):
        s = min(t / T, 1.0)             # smoothstep 0 -> 2 pi, rate from its derivative
        ang = 2 * math.pi * (3 * s * s - 2 * s ** 3)
        rate = 2 * math.pi * (6 * s - 6 * s * s) / T if t < T else 0.0
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0, 0, -1),
                        q_ned_frd=_q(Rotation.from_euler("y", ang)),
                        omega_ff_frd_rad_s=(0.0, rate, 0.0))
    log = _simulate(ctl, sp, 12.0, p0=(0, 0, -1))
    pos_err = max(np.linalg.norm(x[1] - (0, 0, -1)) for x in log)
    att_err = max(attitude_error(_q(x[2]), x[3].q_ned_frd)[1] for x in log)
    assert pos_err < 1e-3
    assert att_err < math.radians(0.5)
    assert attitude_error(_q(log[-1][2]), (1, 0, 0, 0))[1] < math.radians(0.1)


def test_direct_body_force_bypasses_the_position_loop(ctl):
    """PX4's thrust_body (Setpoint.force_frd_n): the body force as given, attitude still held."""
    est = Estimate(0.0, (5, 5, -1), (1, 0, 0), (1, 0, 0, 0), (0, 0, 0))
    sp = Setpoint(0.0, SetpointKind.POSITION, pos_ned_m=(0, 0, -1), force_frd_n=(1.0, -2.0, -9.0),
                  q_ned_frd=(1, 0, 0, 0))
    w = ctl.update(est, sp)
    assert w.force_frd_n == (1.0, -2.0, -9.0)
    assert np.allclose(w.torque_frd_nm, 0.0, atol=1e-12)
