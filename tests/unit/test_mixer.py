"""Mixer: the inverse of OS4 eq. 6 built from geometry, and its saturation priorities."""
import math

import numpy as np
import pytest

from autopilot.allocation.fixed_rotor_mixer import FixedRotorMixer
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
from sitl.airframe import load_airframe
from sitl.geometry import G

HOVER, FB = FlightPhase.HOVER, ActuatorFeedback(0.0)


@pytest.mark.parametrize("name", ["os4", "os4x"])
def test_mixer_times_its_inverse_is_identity(name):
    m = FixedRotorMixer(load_airframe(name))
    b = m.matrix
    inv = np.linalg.pinv(b)
    assert np.allclose(b @ inv, np.eye(4), atol=1e-9)
    assert np.allclose(inv @ b, np.eye(4), atol=1e-9)   # square and invertible for a quad


def test_plus_layout_matches_seed_eq6_in_frd():
    """OS4 eq. 6 (z-up) converted to FRD: U2 = b(W4^2-W2^2), U3 = -b(W3^2-W1^2), U4 = -d(...)."""
    af = load_airframe("os4")
    b, d, l = af.rotor.thrust_coeff_b, af.rotor.drag_coeff_d, af.arm_length_m
    w2 = np.array([1.0e5, 1.2e5, 1.4e5, 1.7e5])
    wrench = af.effectiveness_matrix() @ w2
    assert wrench[2] == pytest.approx(-b * w2.sum())
    assert wrench[3] == pytest.approx(l * b * (w2[3] - w2[1]))
    assert wrench[4] == pytest.approx(l * b * (w2[0] - w2[2]))
    assert wrench[5] == pytest.approx(d * (w2[0] + w2[2] - w2[1] - w2[3]))


@pytest.mark.parametrize("name", ["os4", "os4x"])
def test_feasible_wrench_is_reproduced(name):
    m = FixedRotorMixer(load_airframe(name))
    w2, k = m.mix(2.5, 0.04, -0.03, 0.005)
    assert np.allclose(m.forward(w2), [2.5, 0.04, -0.03, 0.005], atol=1e-9)
    assert k == (1.0, 1.0, 1.0)


def test_hover_thrust_equals_weight_at_expected_rotor_speed():
    af = load_airframe("os4")
    m = FixedRotorMixer(af)
    weight = af.mass_kg * G
    out, st = m.allocate(Wrench(0.0, (0, 0, -weight), (0, 0, 0)), HOVER, FB, MotorState.RUN)
    w_hover = math.sqrt(weight / (4 * af.rotor.thrust_coeff_b))
    assert all(w == pytest.approx(w_hover, rel=1e-9) for w in out.rotor_speed_rad_s)
    assert w_hover == pytest.approx(af.hover_speed_rad_s())
    assert not st.saturated


def test_saturation_keeps_roll_pitch_and_gives_up_yaw_first():
    af = load_airframe("os4")
    m = FixedRotorMixer(af)
    weight = af.mass_kg * G
    # big yaw demand on top of a moderate roll demand: roll must be met, yaw cut
    w2, (kt, krp, ky) = m.mix(weight, 0.10, 0.0, 0.20)
    got = m.forward(w2)
    assert krp == 1.0 and got[1] == pytest.approx(0.10, rel=1e-6)
    assert ky < 1.0 and got[3] < 0.20
    out, st = m.allocate(Wrench(0.0, (0, 0, -weight), (0.10, 0.0, 0.20)), HOVER, FB,
                         MotorState.RUN)
    assert st.saturated
    hi = af.rotor.max_speed_rad_s
    assert all(0.15 * hi - 1e-9 <= w <= hi + 1e-9 for w in out.rotor_speed_rad_s)


def test_roll_beyond_authority_is_scaled_not_clipped_per_motor():
    af = load_airframe("os4")
    m = FixedRotorMixer(af)
    w2, (kt, krp, ky) = m.mix(2.0, 5.0, 0.0, 0.0)   # impossible roll torque
    got = m.forward(w2)
    assert krp < 1.0
    assert got[2] == pytest.approx(0.0, abs=1e-9)      # no pitch leaks in
    assert got[1] > 0                                  # still rolls the right way


def test_disarmed_is_motors_stopped():
    m = FixedRotorMixer(load_airframe("os4"))
    out, _ = m.allocate(Wrench(0.0, (0, 0, -3.0), (0, 0, 0)), HOVER, FB, MotorState.OFF)
    assert out.pwm_us == (1000.0,) * 4 and out.rotor_speed_rad_s == (0.0,) * 4
