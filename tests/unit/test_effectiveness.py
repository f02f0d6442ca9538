"""Generic effectiveness allocation (autopilot/allocation/effectiveness.py): the fixed-rotor case
equals the former FixedRotorMixer, channels are honoured, a hexa with a rotor off is allocatable,
a rotor on a 1-DOF hinge (tricopter tail) is recovered by atan2 / norm, and the pipeline's
stages meet their contracts."""
import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest

from autopilot.allocation.base import Allocator
from autopilot.allocation.blocks import (EffectivenessLayout, HingeSpec, RotorSpec,
                                         effectiveness_matrix)
from autopilot.allocation.effectiveness import EffectivenessAllocator, controlled_axes
from autopilot.app.offline import OfflineLoop
from autopilot.control.base import Controller
from autopilot.control.phase import FlightPhaseStage
from autopilot.estimation.base import Estimator
from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
from sitl.airframe import load_airframe
from sitl.components import ServoSpec
from sitl.jsonlink import throttle_to_pwm

from sitl.geometry import G  # noqa: E402
HOVER, RUN, FB = FlightPhase.HOVER, MotorState.RUN, ActuatorFeedback(0.0)


def _reference_mix(b4, w2_lo, w2_hi, thrust_n, tx, ty, tz):
    """FixedRotorMixer.mix as of 0a2ecd3 (verbatim logic): the reference the generic
    allocator must reproduce on fixed-rotor airframes."""
    inv = np.linalg.pinv(b4)
    n = range(b4.shape[1])
    ct = [float(v) for v in -inv[:, 0]]
    cx = [float(v) for v in inv[:, 1]]
    cy = [float(v) for v in inv[:, 2]]
    cz = [float(v) for v in inv[:, 3]]
    lo, hi = w2_lo, w2_hi

    def spread(x):
        return max(x) - min(x) if max(ct) - min(ct) < 1e-12 * max(ct) else \
            max(x[i] / ct[i] for i in n) * max(ct) - min(x[i] / ct[i] for i in n) * max(ct)
    w2 = [thrust_n * ct[i] + tx * cx[i] + ty * cy[i] + tz * cz[i] for i in n]
    if min(w2) >= lo and max(w2) <= hi:
        return w2, (1.0, 1.0, 1.0)
    rp = [cx[i] * tx + cy[i] * ty for i in n]
    yw = [cz[i] * tz for i in n]
    avail = hi - lo
    k_rp = 1.0
    span = max(rp) - min(rp)
    if span > avail:
        k_rp = avail / span
        rp = [v * k_rp for v in rp]
    k_y = 1.0
    x = [rp[i] + yw[i] for i in n]
    if spread(x) > avail:
        a, b = 0.0, 1.0
        for _ in range(12):
            m = 0.5 * (a + b)
            if spread([rp[i] + m * yw[i] for i in n]) > avail:
                b = m
            else:
                a = m
        k_y = a
        x = [rp[i] + k_y * yw[i] for i in n]
    t_lo, t_hi = -math.inf, math.inf
    for i in n:
        c = ct[i]
        if c > 0:
            t_lo = max(t_lo, (lo - x[i]) / c)
            t_hi = min(t_hi, (hi - x[i]) / c)
    t = thrust_n
    if t_lo > t_hi:
        t = 0.5 * (t_lo + t_hi)
    elif t < t_lo:
        t = t_lo
    elif t > t_hi:
        t = t_hi
    k_t = t / thrust_n if thrust_n > 1e-9 else 1.0
    return [min(hi, max(lo, x[i] + t * ct[i])) for i in n], (k_t, k_rp, k_y)


@pytest.mark.parametrize("name", ["os4", "os4x"])
def test_fixed_rotors_equal_the_former_mixer(name):
    """Random wrenches, most of them saturating: same W^2, same axis fractions (1e-9), and
    the outputs are the square roots as throttle PWM on the rotors' channels."""
    af = load_airframe(name)
    al = EffectivenessAllocator(af)
    assert al.box and al.axes == (2, 3, 4, 5)
    b4 = af.effectiveness_matrix()[[2, 3, 4, 5], :]
    wm = af.rotor.max_speed_rad_s
    lo, hi = (0.15 * wm) ** 2, wm ** 2
    rng = np.random.default_rng(7)
    weight = af.mass_kg * G
    for _ in range(500):
        t = rng.uniform(0.0, 2.5) * weight
        tau = rng.normal(0.0, [0.05, 0.05, 0.02]) * rng.choice([0.1, 1.0, 5.0])
        ref, k_ref = _reference_mix(b4, lo, hi, t, *tau)
        got, k = al.mix(t, *tau)
        assert np.allclose(got, ref, rtol=0, atol=1e-9 * hi)
        assert np.allclose(k, k_ref, rtol=0, atol=1e-9)
        out, st = al.allocate(Wrench(0.0, (0.0, 0.0, -t), tuple(tau)), HOVER, FB, RUN)
        w = [math.sqrt(v) for v in ref]
        assert np.allclose(out.rotor_speed_rad_s, w, rtol=0, atol=1e-9)
        assert out.pwm_us == tuple(throttle_to_pwm(v / wm) for v in out.rotor_speed_rad_s)
        assert st.wrench_achieved == (1.0, 1.0, k[0], k[1], k[1], k[2])
        assert st.thrust_n == pytest.approx(t)


def _permuted(af, perm):
    return dataclasses.replace(af, rotors=tuple(dataclasses.replace(r, channel=perm[i])
                                                for i, r in enumerate(af.rotors)))


def test_rotor_channels_are_honoured():
    af = load_airframe("os4")
    perm = (2, 0, 3, 1)
    al = EffectivenessAllocator(_permuted(af, perm))
    out, _ = al.allocate(Wrench(0.0, (0, 0, -2.3), (0.01, -0.02, 0.003)), HOVER, FB, RUN)
    w = out.rotor_speed_rad_s
    assert len(set(w)) == 4
    for i, ch in enumerate(perm):
        assert out.pwm_us[ch] == throttle_to_pwm(w[i] / af.rotor.max_speed_rad_s)


def test_permuted_channel_airframe_flies():
    """simbridge and the autopilot agree on the permuted channels: GUIDED take-off holds."""
    L = OfflineLoop(_permuted(load_airframe("os4"), (3, 2, 1, 0)), params={"AHRS_EKF_TYPE": 10})
    L.run_for(0.5)
    f = L.guided_takeoff(2.0, 6.0)
    assert math.dist(f.pos_ned_m[:2], (0.0, 0.0)) < 0.05
    assert abs(f.pos_ned_m[2] - L.commander.home_ned[2] + 2.0) < 0.05


def _hexa():
    """A flat hexa-X on the OS4's rotor model, built here until the hexa YAML lands."""
    af = load_airframe("os4")
    r0 = af.rotors[0]
    rotors = []
    for i in range(6):
        a = math.radians(30 + 60 * i)
        rotors.append(dataclasses.replace(
            r0, position_frd_m=(0.25 * math.cos(a), 0.25 * math.sin(a), 0.0), channel=i,
            spin=1 if i % 2 == 0 else -1, name=f"m{i + 1}"))
    return dataclasses.replace(af, name="hexa_test", mav_type="HEXAROTOR", mass_kg=0.35,
                               rotors=tuple(rotors))


@pytest.mark.parametrize("failed", range(6))
@pytest.mark.parametrize("yaw", [0.005, 0.0, -0.005])
def test_hexa_with_one_rotor_off_is_allocatable(failed, yaw):
    """Any one rotor of the PNPNPN hexa off: thrust, roll and pitch are met exactly within the
    rotor limits (the null space of B is used); yaw only one way round (this layout loses
    yaw authority in one direction, Du et al. 2015), reported as its achieved fraction."""
    af = _hexa()
    al = EffectivenessAllocator(af)
    fb = ActuatorFeedback(0.0, failed=frozenset({failed}))
    w = (0.0, 0.0, -af.mass_kg * G)
    tau = (0.002, -0.001, yaw)
    out, st = al.allocate(Wrench(0.0, w, tau), HOVER, fb, RUN)
    assert st.failed == frozenset({failed})
    k = st.wrench_achieved
    assert np.allclose(k[2:5], 1.0, rtol=0, atol=1e-6) and 0.0 <= k[5] <= 1.0
    w2 = np.array([v * v for v in out.rotor_speed_rad_s])
    lo, hi = (0.15 * 600.0) ** 2, 600.0 ** 2
    assert all(lo - 1e-6 <= w2[i] <= hi + 1e-6 for i in range(6) if i != failed)
    w2[failed] = 0.0                                   # at idle, not in the allocation
    got = effectiveness_matrix(al.layout) @ w2
    assert np.allclose(got[2:5], (w[2], tau[0], tau[1]), rtol=0, atol=1e-6)
    assert st.saturated == (abs(got[5] - yaw) > 1e-6)   # what yaw is left, reported
    assert out.rotor_speed_rad_s[failed] == pytest.approx(0.10 * af.rotor.max_speed_rad_s)
    assert np.linalg.matrix_rank(np.delete(al.B[2:], failed, axis=1)) == 4


def test_hexa_rotor_failure_is_detected_and_it_keeps_flying():
    """A rotor cut in simbridge without telling the autopilot: found from the rotor-speed
    feedback, announced, taken out of the allocation; the hexa holds its altitude (this PNPNPN
    layout cannot hold yaw with a rotor off: it spins up, and the horizontal position wanders
    with that; not asserted here)."""
    L = OfflineLoop(_hexa(), params={"AHRS_EKF_TYPE": 10})
    L.run_for(0.5)
    L.guided_takeoff(2.0, 5.0)
    c = L.commander
    L.sim.faults.apply({"motor": {"instance": 2, "mode": "off"}}, L.sim.time_s)
    zs = []
    L.run_for(3.0, lambda f, _: zs.append(f.pos_ned_m[2] - c.home_ned[2]))
    assert L.ap.status.failed == frozenset({1}) and L.ap.status.detected == frozenset({1})
    assert any("Motor 2 failed" in text for _, text in c.messages)
    assert "MOTOR_OUTPUTS" not in c.status().sensors.healthy
    assert max(abs(z + 2.0) for z in zs) < 0.3


def _tricopter():
    """Two fixed front rotors and a tail rotor on a yaw servo (1-DOF hinge about body x)."""
    b, d, wm = 3.79e-6, 9.1e-8, 600.0
    front = [RotorSpec(f"m{i + 1}", (0.1, y, 0.0), (0.0, 0.0, -1.0), s, i, b, d, wm)
             for i, (y, s) in enumerate(((0.17, -1), (-0.17, 1)))]
    tail = RotorSpec("m3", (-0.2, 0.0, 0.0), (0.0, 0.0, -1.0), 1, 2, b, d, wm)
    basis = np.column_stack([(0.0, 0.0, -1.0), np.cross((1.0, 0.0, 0.0), (0.0, 0.0, -1.0))])
    servo = ServoSpec(math.radians(300), 0.02, (math.radians(-30), math.radians(30)))
    hinge = HingeSpec("yaw", 2, 1, basis, (0,), (servo,), True)
    return EffectivenessLayout(tuple(front) + (tail,), (hinge,), (3,))


def test_tricopter_tail_on_a_1dof_hinge():
    lay = _tricopter()
    al = EffectivenessAllocator(None, layout=lay)
    assert al.axes == (2, 3, 4, 5) and not al.box     # Fz and the torques; Fy comes with yaw
    assert np.linalg.matrix_rank(al.B[list(al.axes)]) == 4
    al.project = False
    for wz, tz in ((-2.3, 0.0), (-2.3, 0.02), (-2.0, -0.03)):
        wrench = Wrench(0.0, (0.0, 0.0, wz), (0.01, -0.005, tz))
        out, st = al.allocate(wrench, HOVER, FB, RUN)
        assert not st.saturated
        q = out.servo_angle_rad[0]
        f = [lay.rotors[i].thrust_coeff_b * w * w for i, w in enumerate(out.rotor_speed_rad_s)]
        dirs = [np.array([0.0, 0.0, -1.0])] * 2 + [math.cos(q) * lay.hinges[0].basis_frd[:, 0]
                                                   + math.sin(q) * lay.hinges[0].basis_frd[:, 1]]
        force = sum(fi * di for fi, di in zip(f, dirs))
        torque = sum(fi * (np.cross(r.position_frd_m, di) - r.spin * r.drag_coeff_d
                           / r.thrust_coeff_b * di)
                     for fi, di, r in zip(f, dirs, lay.rotors))
        assert np.allclose(np.r_[force, torque][2:], (wz, 0.01, -0.005, tz), atol=1e-9)
        assert abs(q) < math.radians(30)
        assert out.pwm_us[3] == pytest.approx(1500.0 + 500.0 / math.pi * q)


def test_controlled_axes_of_the_biotetra_are_all_six():
    assert controlled_axes(EffectivenessAllocator(load_airframe("biotetra")).B) == tuple(range(6))


@pytest.mark.parametrize("name", ["os4", "biotetra"])
def test_pipeline_stages_meet_their_contracts(name):
    ap = OfflineLoop(load_airframe(name)).ap
    assert isinstance(ap.estimator, Estimator)
    assert isinstance(ap.controller, Controller)
    assert isinstance(ap.allocator, Allocator)
    assert isinstance(ap.phase, FlightPhaseStage)


def test_loop_does_not_probe_stages():
    src = (Path(__file__).parents[2] / "autopilot/app/loop.py").read_text()
    assert not re.findall(r"\b(hasattr|getattr)\(", src)
    body = src[src.index("    def step(self"):src.index("    def _record(")]
    assert len([ln for ln in body.splitlines() if ln.strip()]) <= 14


def _airframe_names():
    from sitl.airframe import available_airframes
    return available_airframes()


@pytest.mark.parametrize("name", _airframe_names())
def test_every_airframe_takes_off_and_holds_position(name):
    """The contract of the pipeline on every airframe file: GUIDED take-off to 2 m, then a 5 s
    hover of the vehicle's true CoM (the body origin; with an arm, the system CoM that position
    targets mean) within 5 cm of the target, truth estimator, one process."""
    L = OfflineLoop(load_airframe(name), params={"AHRS_EKF_TYPE": 10})
    L.run_for(0.5)
    L.guided_takeoff(2.0, 6.0)
    c = L.commander
    target = (c.home_ned[0], c.home_ned[1], c.home_ned[2] - 2.0)
    err = []
    L.run_for(5.0, lambda f, lp: err.append(math.dist(lp.sim.com_ned_m(), target)))
    assert max(err) < 0.05
