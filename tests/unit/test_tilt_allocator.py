"""Tilt-module allocation (seed 000 eq. 16-24): autopilot/allocation/tilt_allocator.py."""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from autopilot.allocation.rotor_monitor import RotorFailureDetector
from autopilot.allocation.tilt_allocator import TiltAllocator
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, SensorFrame, Wrench
from sitl.airframe import load_airframe

from sitl.geometry import G  # noqa: E402


@pytest.fixture()
def af():
    return load_airframe("biotetra")


@pytest.fixture()
def alloc(af):
    return TiltAllocator(af)


FB = ActuatorFeedback(0.0)


def _alloc(alloc, wrench, fb=FB):
    """One allocation in flight: (ActuatorCommand, AllocatorStatus)."""
    return alloc.allocate(wrench, FlightPhase.HOVER, fb, MotorState.RUN)


def _weight_body(af, rot: Rotation):
    """Body force that holds the weight at attitude rot (q_ned_frd): R^T (-m g e3)."""
    return rot.inv().apply([0.0, 0.0, -af.mass_kg * G])


@pytest.mark.parametrize("drag", [False, True])
def test_rank_six_over_workspace(af, alloc, drag):
    """Q = blkdiag(R, I) A (eq. 22) has rank 6 at every attitude, with all modules and with any
    one failed; A does not depend on the tilt angles, so that is the whole workspace."""
    alloc.drag_in_matrix = drag
    alloc._build_matrix()
    rng = np.random.default_rng(0)
    for rot in Rotation.random(50, random_state=1):
        q = np.zeros((6, 6))
        q[:3, :3] = rot.as_matrix()
        q[3:, 3:] = np.eye(3)
        qa = q @ alloc.A
        assert np.linalg.matrix_rank(qa) == 6
        i = int(rng.integers(4))
        a3 = np.delete(qa, np.s_[3 * i:3 * i + 3], axis=1)
        assert np.linalg.matrix_rank(a3) == 6
        assert np.linalg.svd(a3, compute_uv=False)[-1] > 0.05


def test_a_times_pinv_is_identity(alloc):
    assert np.allclose(alloc.A @ alloc.pinv(), np.eye(6), atol=1e-12)
    for i in range(4):
        assert np.allclose(alloc.A @ alloc.pinv(frozenset({i})), np.eye(6), atol=1e-12)


def test_allocation_then_forward_map_reproduces_wrench(af, alloc):
    """Allocate, recover (f, alpha, beta) (eq. 16), map forward through eq. 18: within 1e-9."""
    alloc.project = False
    rng = np.random.default_rng(3)
    for rot in Rotation.random(100, random_state=4):
        w = np.concatenate([_weight_body(af, rot) + rng.normal(0, 2, 3), rng.normal(0, 0.3, 3)])
        cmd, st = _alloc(alloc, Wrench(0.0, tuple(w[:3]), tuple(w[3:])))
        assert not st.saturated
        f = alloc.last_f
        back = alloc.forward(f, alloc.alpha_tgt, alloc.beta_tgt)
        assert np.max(np.abs(back - w)) < 1e-9


@pytest.mark.parametrize("pitch_deg", [0.0, 90.0, -90.0, 180.0])
def test_hover_at_level_and_pitched(af, alloc, pitch_deg):
    rot = Rotation.from_euler("y", pitch_deg, degrees=True)
    w = np.concatenate([_weight_body(af, rot), np.zeros(3)])
    u, k_f, k_t = alloc.solve(w)
    assert (k_f, k_t) == (1.0, 1.0)
    norms = np.linalg.norm(u.reshape(4, 3), axis=1)
    assert np.allclose(norms, af.mass_kg * G / 4)           # min-norm: weight shared equally
    assert norms.max() < alloc.f_max


def test_full_turn_about_y_is_continuous(af, alloc):
    """Pitch through 360 deg in 0.5 deg steps: the commanded angles never jump (no sub-targets)."""
    alloc.project = False
    prev = None
    for k in range(0, 721):
        rot = Rotation.from_euler("y", 0.5 * k, degrees=True)
        w = np.concatenate([_weight_body(af, rot), np.zeros(3)])
        _alloc(alloc, Wrench(0.0, tuple(w[:3]), tuple(w[3:])))
        now = np.array(alloc.alpha_tgt + alloc.beta_tgt)
        if prev is not None:
            assert np.max(np.abs(now - prev)) < math.radians(2.0)
        back = alloc.forward(alloc.last_f, alloc.alpha_tgt, alloc.beta_tgt)
        assert np.max(np.abs(back - w)) < 1e-6
        prev = now
    # one full turn: modules 1/3 turned beta by 360 deg, 2/4 alpha by 360 deg
    turned = [abs(prev[4] - alloc._level_angles[0][1]), abs(prev[1] - alloc._level_angles[1][0])]
    assert all(abs(t - 2 * math.pi) < 1e-6 for t in turned)


def test_saturation_keeps_torque_and_limits(af, alloc):
    w = np.array([0.0, 0.0, -40.0, 0.2, -0.1, 0.05])        # more than 4 x 7.5 N
    cmd, st = _alloc(alloc, Wrench(0.0, tuple(w[:3]), tuple(w[3:])))
    assert st.saturated
    assert st.wrench_achieved[3] == 1.0 and st.wrench_achieved[2] < 1.0
    assert max(alloc.last_f) <= alloc.f_max * (1 + 1e-9)
    back = alloc.forward(alloc.last_f, alloc.alpha_tgt, alloc.beta_tgt)
    assert np.allclose(back[3:], w[3:], atol=1e-6)
    assert np.allclose(back[:3], st.wrench_achieved[2] * w[:3], atol=1e-6)


@pytest.mark.parametrize("failed", [0, 1, 2, 3])
def test_one_module_failed_still_hovers(af, alloc, failed):
    alloc.project = False
    told = ActuatorFeedback(0.0, failed=frozenset({failed}))
    w = np.array([0.0, 0.0, -af.mass_kg * G, 0.0, 0.0, 0.0])
    cmd, st = _alloc(alloc, Wrench(0.0, tuple(w[:3]), tuple(w[3:])), told)
    assert not st.saturated
    assert alloc.last_f[failed] == 0.0
    back = alloc.forward(alloc.last_f, alloc.alpha_tgt, alloc.beta_tgt)
    assert np.max(np.abs(back - w)) < 1e-9
    assert max(alloc.last_f) < alloc.f_max


def _frame(t, rotor, servos=()):
    z = (0.0, 0.0, 0.0)
    return SensorFrame(time_s=t, frame_count=0, gyro_true_frd_rad_s=z, accel_true_frd_m_s2=z,
                       pos_ned_m=z, vel_ned_m_s=z, q_ned_frd=(1, 0, 0, 0), gyro_frd_rad_s=z,
                       accel_frd_m_s2=z, rotor_speed_rad_s=tuple(rotor), servo_angle_rad=servos)


def test_failure_detected_from_motor_speed_and_recovered(af, alloc):
    w = Wrench(0.0, (0.0, 0.0, -af.mass_kg * G), (0.0, 0.0, 0.0))
    det = RotorFailureDetector(alloc.rotor_max_speed)
    fb = FB
    t = 0.0
    for _ in range(50):                       # 0.2 s with motor 3 (index 2) stopped
        cmd, _ = _alloc(alloc, w, fb)
        meas = list(cmd.rotor_speed_rad_s)
        meas[2] = 0.0
        t += 0.004
        fb = det.update(_frame(t, meas), cmd.rotor_speed_rad_s, frozenset(), True)
    assert fb.failed == frozenset({2})
    cmd, _ = _alloc(alloc, w, fb)
    assert alloc.last_f[2] == 0.0 and cmd.rotor_speed_rad_s[2] == alloc.w_arm
    for _ in range(200):                      # the motor follows its idle command again
        cmd, _ = _alloc(alloc, w, fb)
        t += 0.004
        fb = det.update(_frame(t, cmd.rotor_speed_rad_s), cmd.rotor_speed_rad_s, frozenset(),
                        True)
    assert fb.failed == frozenset()


def test_projection_on_lagging_servo(af, alloc):
    """With the servos measured 90 deg away from the commanded axis, the rotor does not push."""
    w = Wrench(0.0, (0.0, 0.0, -af.mass_kg * G), (0.0, 0.0, 0.0))
    _alloc(alloc, w)
    a = list(alloc.alpha_cmd)
    b = [x + math.pi / 2 for x in alloc.beta_cmd]
    cmd, st = _alloc(alloc, w, ActuatorFeedback(0.0, (600.0,) * 4, tuple(a + b)))
    assert max(alloc.last_f) < 1e-9
    assert st.saturated                        # slewing servos: the wrench is not met
    fb = ActuatorFeedback(0.0, (600.0,) * 4, tuple(alloc.alpha_tgt + alloc.beta_tgt))
    assert not _alloc(alloc, w, fb)[1].saturated


def test_idle_points_thrust_up_and_disarmed_centres(af, alloc):
    cmd, _ = alloc.idle(0.0, True)
    for i in range(4):
        d = alloc.tm.thrust_dir_frd(i, alloc.alpha_cmd[i], alloc.beta_cmd[i])
        assert np.allclose(d, (0, 0, -1), atol=1e-12)
    assert cmd.pwm_us[0] > 1000
    cmd, _ = alloc.idle(0.0, False)
    assert cmd.pwm_us[:4] == (1000.0,) * 4 and cmd.pwm_us[4:12] == (1500.0,) * 8


def test_ranged_servos_stay_in_range(af):
    """A variant with ranged servos (alpha +-100 deg, beta +-170 deg): over a full pitch turn
    every commanded angle stays inside its range; where an in-range solution of eq. 16 exists
    (one of the two branches) the wrench is met exactly, elsewhere saturation is reported.
    Geometry: modules 1 and 3 turn beta through 360 deg at alpha = 0 and cannot use the other
    branch (alpha = 180 deg) there, so each misses a 20 deg wedge: ~89 % of the turn is met."""
    import dataclasses
    hinges = tuple(dataclasses.replace(h, axes=tuple(
        dataclasses.replace(a, servo=dataclasses.replace(
            a.servo, range_rad=tuple(np.radians((-100, 100) if a.name == "alpha" else (-170, 170)))))
        for a in h.axes)) for h in af.hinges)
    ranged = dataclasses.replace(af, hinges=hinges)
    al = TiltAllocator(ranged)
    al.project = False
    lo_a, hi_a = al.ranges_a
    lo_b, hi_b = al.ranges_b
    met = 0
    for k in range(0, 721):
        rot = Rotation.from_euler("y", 0.5 * k, degrees=True)
        w = np.concatenate([_weight_body(af, rot), np.zeros(3)])
        cmd, st = _alloc(al, Wrench(0.0, tuple(w[:3]), tuple(w[3:])))
        assert all(lo_a - 1e-9 <= a <= hi_a + 1e-9 for a in al.alpha_tgt)
        assert all(lo_b - 1e-9 <= b <= hi_b + 1e-9 for b in al.beta_tgt)
        back = al.forward(al.last_f, al.alpha_tgt, al.beta_tgt)
        ok = np.max(np.abs(back - w)) < 1e-6
        met += ok
        assert st.saturated == (not ok)
    assert met > 0.85 * 721
