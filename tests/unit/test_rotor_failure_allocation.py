"""Allocation after a rotor failure on the Y6 hexa (hexa.yaml): roll and pitch come before the
collective, then yaw (the bounded least squares of EffectivenessAllocator._yaw_free), checked
against the closed form of the rear spoke's lone rotor at its limit.

Y6, motor 4 (rear bottom) off: pitch = x_f F_front + x_r T3 (tau_y = x T for a thrust T along
-z at x), thrust = F_front + T3. For a nose-down demand tau_y that needs T3 at its maximum,
F_front = (tau_y - x_r T3max) / x_f and the largest thrust that meets tau_y is
T3max + F_front: the collective gives way, the attitude does not (before this, the solution kept
the collective and returned a pitch torque of the wrong sign, and the hexa flipped in SITL)."""
import numpy as np
import pytest

from autopilot.allocation.blocks import effectiveness_matrix
from autopilot.allocation.effectiveness import EffectivenessAllocator
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
from sitl.airframe import load_airframe
from sitl.geometry import G

HOVER, RUN = FlightPhase.HOVER, MotorState.RUN


def _allocate(al, thrust_n, tau, failed):
    fb = ActuatorFeedback(0.0, failed=frozenset(failed))
    out, st = al.allocate(Wrench(0.0, (0.0, 0.0, -thrust_n), tau), HOVER, fb, RUN)
    w2 = np.array([v * v for v in out.rotor_speed_rad_s])
    for i in failed:
        w2[i] = 0.0                                  # at idle, not in the allocation
    return effectiveness_matrix(al.layout) @ w2, w2, st


@pytest.mark.parametrize("thrust_n,tau_y", [(13.0, -0.3), (18.5, -0.5), (15.0, -0.7)])
def test_y6_rear_rotor_off_pitch_before_collective(thrust_n, tau_y):
    af = load_airframe("hexa")
    al = EffectivenessAllocator(af)
    lay = al.layout
    b = lay.rotors[2].thrust_coeff_b
    x_f, x_r = lay.rotors[0].position_frd_m[0], lay.rotors[2].position_frd_m[0]
    t3max = b * al.w2_hi_i[2]
    f_front = (tau_y - x_r * t3max) / x_f
    assert x_f * 4 * b * al.w2_lo_i[0] < f_front * x_f < thrust_n * x_f   # a real trade-off
    got, w2, st = _allocate(al, thrust_n, (0.0, tau_y, 0.0), {3})
    assert got[4] == pytest.approx(tau_y, abs=1e-4)          # pitch met, sign and size
    assert got[3] == pytest.approx(0.0, abs=1e-4)            # roll met
    assert -got[2] == pytest.approx(t3max + f_front, rel=2e-3)   # the most thrust that fits
    assert -got[2] < thrust_n and st.saturated
    lo, hi = min(al.w2_lo_i), max(al.w2_hi_i)
    assert all(lo * (1 - 1e-6) <= w2[i] <= hi * (1 + 1e-6) for i in range(6) if i != 3)


@pytest.mark.parametrize("failed", range(6))
def test_y6_any_rotor_off_hovers_exactly(failed):
    """The hover of the Y6 with any one rotor off is feasible (the coaxial partner carries its
    spoke's share, the other spokes balance the yaw): all four axes met, nothing saturated."""
    af = load_airframe("hexa")
    al = EffectivenessAllocator(af)
    tau = (0.01, -0.01, 0.0)
    got, w2, st = _allocate(al, af.mass_kg * G, tau, {failed})
    assert np.allclose(got[2:], (-af.mass_kg * G, *tau), rtol=0, atol=1e-6)
    assert not st.saturated
