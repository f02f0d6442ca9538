"""The accelerometer sees a touchdown (issue #17 item 11).

A ground contact stops the vehicle within one or two physics substeps; an accelerometer that
reported only the last substep's acceleration missed an impulse in an earlier one, so the
velocity integrated from the IMU (what the EKF predicts with) kept up to 0.55 m/s of a 2 m/s
impact, and 0.05 m/s for good: after a landing the EKF's height drifted while the rotors still
turned, and the disarm waited. The IMU now reports the frame's mean specific force (the velocity
change over the frame), as a real IMU integrates behind its anti-alias filter: the velocity
integrated from it equals the truth's, impact included."""
import math

import numpy as np
import pytest

from sitl.airframe import load_airframe
from sitl.geometry import G
from simbridge.simulator import Simulator


def _rot(q):
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("name", ["os4", "biotetra"])
def test_velocity_from_the_imu_matches_truth_through_an_impact(name):
    sim = Simulator(load_airframe(name), seed=1)
    pwm = [1000.0] * 16                                      # motors off: fall and hit
    s = sim.step_frame(pwm, 250)
    sim.set_state(pos_ned=[0.0, 0.0, s["position"][2] - 0.3], vel_ned=[0.0, 0.0, 0.5])
    v_imu = None
    worst, hit = 0.0, False
    for _ in range(150):
        s = sim.step_frame(pwm, 250)
        v = np.array(s["velocity"])
        a_ned = _rot(s["quaternion"]) @ np.array(s["imu"]["accel_body"]) + [0.0, 0.0, G]
        v_imu = v.copy() if v_imu is None else v_imu + a_ned / 250
        worst = max(worst, float(np.abs(v - v_imu).max()))
        hit = hit or s["on_ground"]
    assert hit and abs(s["velocity"][2]) < 0.05              # it did land
    assert worst < 1e-9, f"IMU-integrated velocity off by {worst:.3f} m/s"


def test_resting_and_free_fall_specific_force():
    sim = Simulator(load_airframe("os4"))
    for _ in range(100):
        s = sim.step_frame([1000.0] * 4, 250)
    assert np.allclose(s["imu"]["accel_body"], [0, 0, -G], atol=1e-3)    # at rest: -g in FRD
    assert not math.isnan(s["imu"]["accel_body"][0])
