"""Every airframe file against the physics contract (closed forms), parametrized over
`available_airframes()`: it loads, simbridge builds it, hover is feasible within the rotor
limits (with the servos free), the linearised wrench map has full rank on the axes the vehicle
controls, a free fall with the rotors off is g, and the hover solution balances the weight in
simbridge. Plus: unknown keys and sections are errors naming file, key and line; the old
airframe-kind branches are gone from simbridge and the loader."""
from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import least_squares

from sitl.airframe import AirframeError, available_airframes, load_airframe
from sitl.geometry import G
from simbridge.simulator import Simulator

NAMES = available_airframes()
ROOT = Path(__file__).resolve().parents[2]


def test_every_shipped_airframe_is_listed():
    assert {"os4", "os4x", "biotetra", "biotetra_ideal", "biotetra_rtk", "hexa", "octox",
            "tri", "hexarm", "hexarm_ideal"} <= set(NAMES)


def _wrench(af, w2, q):
    return af.effectiveness_matrix(list(q)) @ w2


def _servo_bounds(af):
    lo, hi = [], []
    for s in af.servos:
        r = s.axis.servo.range_rad
        lo.append(-math.pi if r is None else r[0])
        hi.append(math.pi if r is None else r[1])
    return lo, hi


def _residual(af, x):
    """Hover conditions: an omnidirectional vehicle hovers level, wrench (0, 0, -m g, 0, 0, 0)
    FRD; any other one with |F| = m g and no torque, its body tilted so F points up (a
    tricopter leans against its tail rotor's side force)."""
    n = af.n_rotors
    w = _wrench(af, x[:n], x[n:])
    if af.omnidirectional:
        return w - np.array([0.0, 0.0, -af.mass_kg * G, 0.0, 0.0, 0.0])
    return np.concatenate([[np.linalg.norm(w[:3]) - af.mass_kg * G], w[3:]])


def hover_solution(af):
    """(W^2 per rotor, servo angles, residual) of a hover within the rotor speed limits and the
    servo ranges: bounded least squares from every rotor at the hover speed, servos at zero."""
    n, m = af.n_rotors, len(af.servos)
    wmax2 = [r.model.max_speed_rad_s ** 2 for r in af.rotors]
    slo, shi = _servo_bounds(af)
    x0 = np.concatenate([[af.hover_speed_rad_s() ** 2] * n, [0.0] * m])
    sol = least_squares(lambda x: _residual(af, x), x0,
                        bounds=([0.0] * n + slo, wmax2 + shi), xtol=1e-15, ftol=1e-15,
                        gtol=1e-15, x_scale=np.concatenate([[1e5] * n, [1.0] * m]))
    return sol.x[:n], sol.x[n:], _residual(af, sol.x)


def _level_quaternion(f_frd):
    """q_ned_frd turning the body force direction f straight up (-z NED), no yaw."""
    a = np.asarray(f_frd, float) / np.linalg.norm(f_frd)
    up = np.array([0.0, 0.0, -1.0])
    axis = np.cross(a, up)
    s, c = np.linalg.norm(axis), float(a @ up)
    if s < 1e-15:
        return [1.0, 0.0, 0.0, 0.0]
    ang = math.atan2(s, c)
    return [math.cos(ang / 2)] + list(math.sin(ang / 2) * axis / s)


@pytest.mark.parametrize("name", NAMES)
def test_loads_and_simbridge_builds_it(name):
    af = load_airframe(name)
    assert af.vehicle == "copter" and af.n_rotors >= 3 and af.mass_kg > 0
    sim = Simulator(af)
    assert sim.model.body_mass[1:].sum() == pytest.approx(af.mass_kg, rel=1e-12)
    s = sim.step_frame([0.0] * 16, 250)
    assert len(s["rpm"]) == af.n_rotors
    assert len(s.get("servos", [])) == len(af.servos)
    if af.servos:
        assert [x.axis.channel for x in af.servos] == sorted(x.axis.channel for x in af.servos)


@pytest.mark.parametrize("name", NAMES)
def test_hover_is_feasible_within_rotor_limits(name):
    af = load_airframe(name)
    w2, q, res = hover_solution(af)
    assert np.abs(res).max() < 1e-9 * af.mass_kg * G
    w = np.sqrt(w2)
    assert all(0.0 <= x <= r.model.max_speed_rad_s for x, r in zip(w, af.rotors))
    assert max(w) < 0.9 * min(r.model.max_speed_rad_s for r in af.rotors)   # control margin
    if not af.hinges:        # fixed vertical rotors: the closed form, every rotor at hover speed
        assert np.allclose(w, af.hover_speed_rad_s(), rtol=1e-6)


@pytest.mark.parametrize("name", NAMES)
def test_wrench_map_has_full_rank_on_the_controlled_axes(name):
    """d(wrench)/d(W^2, servo angles) at hover: rank 4 on (Fz, tau) for a multicopter, 6 for an
    omnidirectional vehicle (the servo columns by finite differences of the live axes)."""
    af = load_airframe(name)
    w2, q, _ = hover_solution(af)
    cols = [af.effectiveness_matrix(list(q))]
    h = 1e-6
    for k in range(len(q)):
        dq = np.array(q, float)
        dq[k] += h
        cols.append(((_wrench(af, w2, dq) - _wrench(af, w2, q)) / h)[:, None])
    rows = slice(0, 6) if af.omnidirectional else slice(2, 6)
    jac = np.hstack(cols)[rows]
    jac = jac / np.abs(jac).max(axis=1, keepdims=True)          # forces vs torques
    want = 6 if af.omnidirectional else 4
    assert np.linalg.matrix_rank(jac, tol=1e-6) == want


@pytest.mark.parametrize("name", NAMES)
def test_free_fall_with_rotors_off_is_g(name):
    af = load_airframe(name)
    af = dataclasses.replace(af, body=dataclasses.replace(af.body, drag_coeff_n_s2_m2=(0, 0, 0)))
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0], quat=[1, 0, 0, 0],
                  omega_frd=[0, 0, 0], rotor_speeds=[0.0] * af.n_rotors)
    for _ in range(25):
        s = sim.step_frame([0.0] * 16, 250)
    t = s["timestamp"]
    assert s["velocity"] == pytest.approx([0.0, 0.0, G * 0.1], abs=1e-9)
    assert s["position"][2] == pytest.approx(-100.0 + 0.5 * G * 0.1 ** 2, abs=1e-9)
    assert np.abs(s["imu"]["accel_body"]).max() < 1e-9           # the IMU reads 0 in free fall
    assert t >= 0.0


def hover_pwm(af):
    """(W^2, servo angles, rotor speeds, 16 PWM channels) of the closed-form hover, on the
    YAML's channels."""
    w2, q, _ = hover_solution(af)
    w = np.sqrt(w2)
    pwm = [0.0] * 16
    for r, x in zip(af.rotors, w):
        pwm[r.channel] = 1000.0 + 1000.0 * x / r.model.max_speed_rad_s
    for s, a in zip(af.servos, q):
        pwm[s.axis.channel] = s.axis.pwm.angle_to_pwm(a)
    return w2, q, w, pwm


@pytest.mark.parametrize("name", NAMES)
def test_hover_solution_balances_the_weight_in_simbridge(name):
    """Rotors at the hover speeds, servos at the hover angles, at rest in the air: the body does
    not accelerate (closed-form hover, through the PWM channels of the YAML)."""
    af = load_airframe(name)
    w2, q, w, pwm = hover_pwm(af)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], vel_ned=[0, 0, 0],
                  quat=_level_quaternion(_wrench(af, w2, q)[:3]), omega_frd=[0, 0, 0],
                  rotor_speeds=list(w), servo_angles=list(q) if af.servos else None)
    for _ in range(50):
        s = sim.step_frame(pwm, 250)
    assert np.abs(s["velocity"]).max() < 1e-6
    assert np.abs(s["imu"]["gyro"]).max() < 1e-6
    f = _wrench(af, w2, q)[:3]
    assert np.abs(np.array(s["imu"]["accel_body"]) - f / af.mass_kg).max() < 1e-6


# -- YAML errors ------------------------------------------------------------------------------
@pytest.mark.parametrize("body, where, key", [
    ("rotor_models:\n  os4_prop:\n    thrust_coef_b: 1.0\n", 5, "rotor_models.os4_prop.thrust_coef_b"),
    ("tilt_modules:\n  layout: tetrahedron\n", 3, "tilt_modules"),
    ("frame_layout: plus\n", 3, "frame_layout"),
    ("body:\n  drag: [0, 0, 0]\n", 4, "body.drag"),
    ("rotors:\n  - {position_frd_m: [0.2, 0, 0], spin: 1, colour: red}\n", 4, "rotors[0].colour"),
])
def test_unknown_key_or_section_names_file_key_and_line(tmp_path, body, where, key):
    p = tmp_path / "bad.yaml"
    p.write_text("inherit: os4\nname: bad\n" + body)
    with pytest.raises(AirframeError) as e:
        load_airframe(str(p))
    msg = str(e.value)
    assert msg.startswith(f"{p}:{where}: {key}: unknown key"), msg


def test_unknown_hinge_axis_key_names_the_line(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("inherit: biotetra\nhinges:\n  m3:\n    axes:\n      alpha:\n"
                 "        servo: {max_rate: 10}\n")
    with pytest.raises(AirframeError, match=rf"^{re.escape(str(p))}:6: "
                                            r"hinges\.m3\.axes\.alpha\.servo\.max_rate: unknown"):
        load_airframe(str(p))


def test_bad_values_are_errors_with_lines(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("inherit: tri\nrotors:\n  - {position_frd_m: [0.2, 0, 0], spin: 1, mount: nope}\n"
                 "  - {position_frd_m: [0, 0.2, 0], spin: -1}\n  - {position_frd_m: [-0.2, 0, 0], spin: 1}\n")
    with pytest.raises(AirframeError, match=r":3: rotors\[0\]\.mount: 'nope' is not a hinge"):
        load_airframe(str(p))
    p.write_text("inherit: tri\nhinges:\n  tail:\n    axes:\n      yaw: {channel: 0}\n")
    with pytest.raises(AirframeError, match="channels must be distinct"):
        load_airframe(str(p))


# -- one house: no airframe-kind branches left ------------------------------------------------
# (`tm is None` of the old tree tested `tm = tilt_modules_of(af)`: the call is what is searched,
# `tm` names a time elsewhere)
OLD_BRANCHES = ("self.tilt", '"tilt_modules" in raw', "tilt_modules_of", ".extra", "_omni", '"omnidirectional")',
                "hasattr(self.allocator", "hasattr(self.estimator", "hasattr(self.controller")
# the modules that own the BioTetra's 2-DOF module view (issue #9: the only code that may know it)
KIND_OWNERS = {"sitl/tilt_modules.py", "autopilot/allocation/tilt_allocator.py"}


def test_no_airframe_kind_branches_outside_the_kinds_own_modules():
    """Issue #9: the branch names of the old tree (review-2026-12 §2) come back empty everywhere
    but in the module that owns the kind (`VehicleStatus.extra`, a MAVLink status field, is not
    the old `Airframe.extra`)."""
    files = [f for d in ("autopilot", "simbridge", "sitl", "gcs_scripts")
             for f in sorted((ROOT / d).rglob("*.py"))
             if str(f.relative_to(ROOT)) not in KIND_OWNERS]
    hits = [f"{f.relative_to(ROOT)}:{i}: {line.strip()}"
            for f in files for i, line in enumerate(f.read_text().splitlines(), 1)
            if any(b in line.replace("status.extra", "") for b in OLD_BRANCHES)]
    assert hits == []


@pytest.mark.parametrize("name", NAMES)
def test_motor_fault_stops_that_rotor_on_every_airframe(name):
    """`motor.off=K` (docs/faults.md): rotor K (1-based, YAML order) spins down with its motor
    lag whatever its PWM; the others keep their speed."""
    af = load_airframe(name)
    w2, q, w, pwm = hover_pwm(af)
    k = af.n_rotors                                  # the last one (the tri's tail rotor)
    sim = Simulator(af)
    sim.set_state(pos_ned=[0, 0, -100.0], rotor_speeds=list(w),
                  servo_angles=list(q) if af.servos else None)
    sim.faults.apply({"motor": {"instance": k, "mode": "off"}}, 0.0)
    for _ in range(125):
        s = sim.step_frame(pwm, 250)
    tau = af.rotors[k - 1].model.motor_time_constant_s
    assert s["rpm"][k - 1] == pytest.approx(w[k - 1] * math.exp(-0.5 / tau), rel=1e-6)
    assert s["rpm"][:k - 1] == pytest.approx(list(w[:k - 1]), rel=1e-9)
