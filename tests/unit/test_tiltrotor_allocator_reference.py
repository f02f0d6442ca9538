"""The tilt-rotor allocation (autopilot/allocation/tiltrotor_allocator.py) against reference
numbers and a straightforward slow solve:

- a deterministic 250 Hz input sequence (hover with a climb, forward transition, 14 m/s cruise
  with torque demands beyond the limits, the airspeed lost with the rotors still forward, back
  transition, a spin-arm frame) through allocate(): every 12th frame's rotor speeds, surface
  angles, tilt command, thrust sum and saturation against the numbers the straightforward
  implementation of commit 3cec58d gave (numpy lstsq of the 4 x 7 torque matrix per pass, the
  propeller model inverted by bracketed Newton per rotor) -- recorded in
  tests/unit/data/tiltrotor_allocator_reference.json by running this file as a script:
      PYTHONPATH=<checkout of 3cec58d> python tests/unit/test_tiltrotor_allocator_reference.py
- the torque split against numpy's pseudo-inverse (lstsq, rcond as the allocator's) of
  torque_matrix at random tilts, airspeeds, drag ratios and collectives, the rank-deficient
  tilt 90 deg at rest included;
- the rotor speeds against a bisection of the forward model thrust_at to 1e-13.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parent / "data" / "tiltrotor_allocator_reference.json"
RATE_HZ = 250
EVERY = 12
DEG = math.pi / 180.0


def _demand(t: float):
    """(force_frd, torque_frd, air_vel_frd, motors) at time t of the sequence (7.2 s)."""
    wob = (0.3 * math.sin(7.0 * t), -0.4 * math.sin(5.0 * t + 1.0), 0.1 * math.sin(3.0 * t + 2.0))
    if t < 1.0:                               # hover, climbing at up to 2 m/s after 0.4 s
        vz = -2.0 * min(1.0, max(0.0, (t - 0.4) / 0.3))
        f = (0.3 * math.sin(4.0 * t), 0.0, -24.5 - 1.5 * math.sin(6.0 * t))
        return f, wob, (0.2 * math.sin(t), 0.1, vz), 2
    if t < 3.5:                               # forward transition: the force turns forward
        k = min(1.0, (t - 1.0) / 2.0)
        th = k * 90.0 * DEG
        T = 24.5 * (1.0 - k) + 4.0 * k
        V = 14.0 * min(1.0, (t - 1.0) / 2.3)
        return (T * math.sin(th), 0.0, -T * math.cos(th)), wob, \
            (V * math.cos(3 * DEG), 0.05 * V * math.sin(2.0 * t), V * math.sin(3 * DEG)), 2
    if t < 5.0:                               # cruise; torque demands beyond the surfaces' reach
        big = 15.0 if 4.2 < t < 4.4 else 1.0
        tq = (big * 0.5 * math.sin(9.0 * t), big * -0.8 * math.sin(4.0 * t),
              big * 0.2 * math.cos(6.0 * t))
        return (3.0 + math.sin(2.0 * t), 0.0, -0.2 * math.sin(3.0 * t)), tq, \
            (13.5 + 0.3 * math.sin(t), 0.2 * math.sin(5.0 * t), 0.45), 2
    if t < 5.3:                               # airspeed lost at once, the rotors held forward
        return (2.0, 0.0, 0.1), wob, (0.0, 0.0, 0.0), 2    # (tilt 90 deg at rest: rank 3)
    if t < 7.0:                               # back to hover, the airspeed coming back
        V = 3.0 * (t - 5.3)
        return (0.0, 0.0, -24.5), wob, (V, 0.0, 0.1 * V), 2
    return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1 if t < 7.1 else 2


def run_sequence():
    """Rows (t, rotor speeds, surface angles, tilt command, thrust sum, saturated, achieved)
    of every EVERY-th frame; the tilt fed back is the last frame's command."""
    from autopilot.allocation.tiltrotor_allocator import TiltrotorAllocator
    from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
    from sitl.airframe import load_airframe
    af = load_airframe("tiltrotor")
    al = TiltrotorAllocator(af)
    n_servo = len(af.servos)
    servo = (0.0,) * n_servo
    rows = []
    for k in range(int(7.2 * RATE_HZ)):
        t = k / RATE_HZ
        f, tq, va, m = _demand(t)
        fb = ActuatorFeedback(t, (), servo)
        out, st = al.allocate(Wrench(t, f, tq, air_vel_frd_m_s=va), FlightPhase.HOVER, fb,
                              MotorState(m))
        servo = out.servo_angle_rad
        if k % EVERY == 0:
            rows.append({"t": t, "w": list(out.rotor_speed_rad_s),
                         "u": [float(x) for x in al.last_surface_rad],
                         "s": out.servo_angle_rad[0], "thrust": st.thrust_n,
                         "sat": bool(st.saturated), "achieved": list(st.wrench_achieved)})
    return rows


def test_allocate_matches_the_recorded_reference(monkeypatch):
    ref = json.loads(DATA.read_text())["rows"]
    calls = []
    lstsq = np.linalg.lstsq

    def spy(*a, **k):
        calls.append(1)
        return lstsq(*a, **k)
    monkeypatch.setattr(np.linalg, "lstsq", spy)
    got = run_sequence()
    # both ways of the torque split ran: the SVD where the tilt is at 90 deg at rest (rank 3),
    # the Cholesky of A A^T elsewhere
    assert 0 < len(calls) < 0.05 * 7.2 * RATE_HZ
    assert len(got) == len(ref)
    for r, g in zip(ref, got):
        where = f"t = {r['t']:.3f} s"
        assert g["t"] == r["t"]
        np.testing.assert_allclose(g["w"], r["w"], rtol=1e-9, atol=1e-9, err_msg=where)
        np.testing.assert_allclose(g["u"], r["u"], rtol=0, atol=1e-9, err_msg=where)
        assert g["s"] == pytest.approx(r["s"], abs=1e-12), where
        assert g["thrust"] == pytest.approx(r["thrust"], rel=1e-9, abs=1e-9), where
        assert g["sat"] == r["sat"], where
        np.testing.assert_allclose(g["achieved"], r["achieved"], rtol=1e-9, atol=1e-9,
                                   err_msg=where)
    # the sequence covers what it says: saturation in cruise and the ill-conditioned split
    assert any(r["sat"] for r in ref if 4.2 < r["t"] < 4.5)
    assert any(abs(r["s"] - 90 * DEG) < 1e-9 for r in ref if 5.0 < r["t"] < 5.3)


@pytest.fixture(scope="module")
def al():
    from autopilot.allocation.tiltrotor_allocator import TiltrotorAllocator
    from sitl.airframe import load_airframe
    return TiltrotorAllocator(load_airframe("tiltrotor"))


def test_split_torque_is_the_pseudo_inverse_solution(al):
    from autopilot.allocation.tiltrotor_allocator import RCOND
    rng = np.random.default_rng(11)
    cases = [(90 * DEG, np.zeros(3)), (90 * DEG, np.array([0.5, 0.0, 0.0])), (0.0, np.zeros(3))]
    for _ in range(300):
        V = float(rng.choice([0.0, 0.5, 3.0, 8.0, 14.0, 20.0]))
        a, b = rng.uniform(-20, 90) * DEG, rng.uniform(-10, 10) * DEG
        v = V * np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
        cases.append((float(rng.uniform(0.0, 90.0)) * DEG, v))
    for s, v in cases:
        ratio = rng.uniform(0.3, 4.0, al.n) if rng.random() < 0.5 else None
        tau = rng.normal(0.0, 0.5, 3)
        T = float(rng.uniform(0.0, 40.0))
        df, u = al.split_torque(tau, s, v, T, ratio)
        A = al.torque_matrix(s, v, ratio)
        t0 = A[:3, :al.n] @ np.full(al.n, T / al.n)
        x = np.linalg.lstsq(A, np.append(tau - t0, 0.0), rcond=RCOND)[0]
        scale = max(1.0, float(np.max(np.abs(x))))
        np.testing.assert_allclose(np.concatenate([df, u]), x, rtol=0, atol=1e-10 * scale,
                                   err_msg=f"s = {s / DEG:.2f} deg, v = {v}")


@pytest.mark.parametrize("v_ax", [0.0, 0.3, 4.0, 9.0, 14.0, 20.0])
def test_speeds_against_bisection(al, v_ax):
    lo_f, hi_f = al.thrust_at(al.w_min, v_ax), al.thrust_at(al.w_max, v_ax)
    for f in np.linspace(0.0, 1.2 * float(hi_f[0]), 23):
        for guess in (None, np.full(al.n, 0.5 * (al.w_min[0] + al.w_max[0]))):
            w = al.speeds_for(np.full(al.n, f), v_ax, guess)
            for i in range(al.n):
                if f >= hi_f[i]:
                    assert w[i] == pytest.approx(al.w_max[i], rel=1e-9)
                    continue
                if f <= lo_f[i]:
                    assert w[i] == pytest.approx(al.w_min[i], rel=1e-9) if v_ax > 0.0 else \
                        w[i] == pytest.approx(max(al.w_min[i], math.sqrt(f / al.b[i])))
                    continue
                a, b = float(al.w_min[i]), float(al.w_max[i])
                while b - a > 1e-13 * b:
                    c = 0.5 * (a + b)
                    if al.thrust_at(np.full(al.n, c), v_ax)[i] < f:
                        a = c
                    else:
                        b = c
                assert w[i] == pytest.approx(0.5 * (a + b), rel=1e-9)


if __name__ == "__main__":
    rows = run_sequence()
    DATA.write_text(json.dumps({"source": "TiltrotorAllocator at commit 3cec58d, "
                                "tests/unit/test_tiltrotor_allocator_reference.py run_sequence",
                                "every": EVERY, "rate_hz": RATE_HZ, "rows": rows}, indent=None)
                    + "\n")
    print(f"wrote {len(rows)} rows to {DATA}", file=sys.stderr)
