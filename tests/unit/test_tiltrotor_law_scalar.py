"""The tilt-rotor law's solve (autopilot/control/tiltrotor/law.py) in plain floats against the
numpy formulation it replaced (written out here as reference_solve: R_d = R_z R_y R_x as matrix
products, F_0 through AeroModel.wrench as arrays), over hover, climbs and descents,
transition, cruise, braking and banked demands with wind from any side, with and without the
aerodynamic feed-forward, to 1e-12."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.control.tiltrotor.law import (ThrustVector, ThrustVectorLimits, air_path, solve,
                                             wing_pitch)
from autopilot.control.tiltrotor.model import AeroModel
from sitl.airframe import load_airframe
from sitl.geometry import rot_x, rot_y, rot_z


@pytest.fixture(scope="module")
def model():
    return AeroModel(load_airframe("tiltrotor"))


def reference_solve(model: AeroModel, f_req_ned, v_air_ned, yaw: float, lim: ThrustVectorLimits,
          passes: int = 3) -> ThrustVector:
    """Steps 1-4 of the module docstring for one required force (NED, N)."""
    f_req = np.asarray(f_req_ned, float)
    v_air = np.asarray(v_air_ned, float)
    theta_w, alpha_d, k = wing_pitch(model, f_req, v_air, lim)
    # braking pitch: up to Q_ANGLE_MAX in hover, the wing's AoA limit once it flies
    _, _, gamma = air_path(v_air)
    theta_hi = min(lim.angle_max, k * (gamma + lim.aoa_max) + (1.0 - k) * lim.angle_max)
    Rz = rot_z(yaw)
    f_h = Rz.T @ f_req
    f0_ned = np.zeros(3)
    R_d = Rz
    theta = phi = 0.0
    dl = model.lift_curve(float(np.linalg.norm(v_air)))[1] if k >= 1.0 else 0.0
    for i in range(max(1, passes)):
        ft_h = f_h - Rz.T @ f0_ned                     # what the rotors must give (yaw frame)
        theta_mc = math.atan2(-ft_h[0], max(-ft_h[2], 0.0))
        theta = min(theta_hi, max(-lim.angle_max, max(theta_w, theta_mc)))
        u = rot_y(theta).T @ f_h
        phi = math.atan2(u[1], max(-u[2], 1e-6))
        phi = min(lim.angle_max, max(-lim.angle_max, phi))
        R_d = Rz @ rot_y(theta) @ rot_x(phi)
        if lim.aero_ff:
            f0_b, _ = model.wrench(R_d.T @ v_air)
            f0_ned = R_d @ f0_b
            if dl > 1e-9 and theta == theta_w and i < passes - 1:
                # the wing flies this pitch: correct the linear fit with the model's own force
                # at R_d (its nonlinear terms, the tail, a bank) so that what is left to the
                # rotors has no body-z component (rz > 0, down, is beyond s_0 = 90 deg; rz < 0
                # is lift the wing can take): the rotors push along x, the wing the rest
                rz = float((f_req - f0_ned) @ R_d[:, 2])
                a_new = alpha_d - rz / dl
                a_new = min(lim.aoa_max, max(lim.aoa_min, a_new))
                theta_w += a_new - alpha_d
                alpha_d = a_new
    fb = R_d.T @ (f_req - f0_ned)
    s0 = math.atan2(fb[0], -fb[2])
    s0 = min(lim.tilt_max, max(0.0, s0))
    # T_c >= thrust_min: a zero thrust has no direction, and the allocation slews the tilt to
    # the wrench's direction; braking beyond the drag (fb_x < 0, s_0 clipped to 0) must turn
    # the rotors up (ArduPlane's back transition) even while the wing still carries the weight
    thrust = max(lim.thrust_min, fb[0] * math.sin(s0) - fb[2] * math.cos(s0))
    force = thrust * np.array([math.sin(s0), 0.0, -math.cos(s0)])
    return ThrustVector(R_d, phi, theta, yaw, s0, thrust, force, R_d.T @ f0_ned, alpha_d, k)


def _cases():
    rng = np.random.default_rng(17)
    m_g = 2.5 * 9.80665
    yield np.array([0.0, 0.0, -m_g]), np.zeros(3), 0.0
    yield np.zeros(3), np.zeros(3), 0.3
    for _ in range(400):
        V = float(rng.choice([0.0, 1.0, 4.0, 8.0, 11.0, 14.0, 18.0, 25.0]))
        course = float(rng.uniform(-math.pi, math.pi))
        gam = float(rng.uniform(-0.4, 0.4))
        v = V * np.array([math.cos(gam) * math.cos(course), math.cos(gam) * math.sin(course),
                          -math.sin(gam)])
        f = np.array([0.0, 0.0, -m_g]) + rng.normal(0.0, 6.0, 3)
        yaw = course + float(rng.normal(0.0, 0.3)) if rng.random() < 0.7 else \
            float(rng.uniform(-math.pi, math.pi))
        yield f, v, yaw


@pytest.mark.parametrize("aero_ff", [True, False])
def test_solve_matches_the_matrix_formulation(model, aero_ff):
    lim = ThrustVectorLimits(v_min=10.0, thrust_min=1.2, aero_ff=aero_ff)
    for f, v, yaw in _cases():
        a, b = solve(model, f, v, yaw, lim), reference_solve(model, f, v, yaw, lim)
        where = f"f = {f}, v = {v}, yaw = {yaw}"
        np.testing.assert_allclose(a.R_d, b.R_d, rtol=0, atol=1e-12, err_msg=where)
        for name in ("roll", "pitch", "yaw", "tilt", "aoa_target", "wing_weight"):
            assert getattr(a, name) == pytest.approx(getattr(b, name), abs=1e-12), where
        assert a.thrust == pytest.approx(b.thrust, rel=1e-12, abs=1e-12), where
        np.testing.assert_allclose(a.force_frd, b.force_frd, rtol=0, atol=1e-11, err_msg=where)
        np.testing.assert_allclose(a.f0_frd, b.f0_frd, rtol=0, atol=1e-11, err_msg=where)
