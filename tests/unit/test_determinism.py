"""Lockstep makes a flight a pure function of its inputs: two runs are bit-identical."""
from autopilot.app.offline import OfflineLoop
from autopilot.vehicle_api import CopterMode
from sitl.airframe import load_airframe


def _flight(seed: int, estimator: int):
    L = OfflineLoop(load_airframe("os4"), seed=seed, params={"AHRS_EKF_TYPE": estimator})
    L.run_for(1.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(4.0)
    L.run_for(6.0)
    c.set_guided_target((5.0, -3.0, -4.0), None, None, None, None)
    f = L.run_for(4.0)
    return f.pos_ned_m, f.q_ned_frd, f.gyro_frd_rad_s, L.ap.out.pwm_us


def test_same_seed_same_flight():
    assert _flight(3, 0) == _flight(3, 0)


def test_other_seed_other_noise():
    assert _flight(3, 0)[2] != _flight(4, 0)[2]
