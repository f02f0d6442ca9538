"""Replay: the recorded sensor log reproduces the logged estimates bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.estimation.complementary import ComplementaryEstimator
from autopilot.estimation.ekf import EkfEstimator
from autopilot.estimation.truth import TruthEstimator
from autopilot.logs import open_logs, read_flight_log, replay_estimator
from autopilot.logs.replay import OfflineRecorder
from autopilot.vehicle_api import CopterMode
from sitl.airframe import load_airframe


def fly(tmp_path, params, seconds_pre=2.0, seconds_flight=4.0):
    L = OfflineLoop(load_airframe("os4"), params=params)
    logs = open_logs(tmp_path, meta={"airframe": "os4", "estimator": L.ap.estimator.name})
    rec = OfflineRecorder(L, logs)
    rec.run_for(seconds_pre)
    c = L.commander
    assert c.set_mode(CopterMode.GUIDED).result == 0
    assert c.arm().result == 0, c.prearm_failures()
    assert c.takeoff(3.0).result == 0
    rec.run_for(seconds_flight)
    rec.detach()
    logs.close()
    return L, logs


@pytest.mark.parametrize("params,factory", [
    ({"AHRS_EKF_TYPE": 10}, lambda L: TruthEstimator()),
    ({"AHRS_EKF_TYPE": 0}, lambda L: ComplementaryEstimator(L.ap.origin, L.ap.params)),
    ({"AHRS_EKF_TYPE": 3}, lambda L: EkfEstimator(L.ap.origin, L.ap.params)),
])
def test_replay_is_bit_identical(tmp_path, params, factory):
    L, logs = fly(tmp_path, params)
    assert type(factory(L)).__name__ == type(L.ap.estimator).__name__
    _, r = read_flight_log(logs.paths()["flight"])
    ests = replay_estimator(logs.paths()["sensors"], lambda: factory(L))
    assert len(ests) == len(r) == 1500
    assert r["armed"][-1] and r["est_pos"][-1][2] < -1.0        # it flew
    for field, attr in (("est_pos", "pos_ned_m"), ("est_vel", "vel_ned_m_s"),
                        ("est_q", "q_ned_frd"), ("est_omega", "omega_frd_rad_s"),
                        ("est_acc", "accel_ned_m_s2")):
        replayed = np.array([getattr(e, attr) for e in ests])
        assert replayed.tobytes() == np.ascontiguousarray(r[field]).tobytes(), field
    assert np.array_equal([e.time_s for e in ests], r["time_s"])
    assert [e.valid_position for e in ests] == r["est_valid_pos"].tolist()


def test_offline_recorder_logs_the_pipeline_estimate(tmp_path):
    """OfflineRecorder logs what the loop itself logs (Autopilot._record: the estimate after
    the CoM and airspeed stages), not the estimator's raw output: on the tiltrotor the
    recorder's .flight and the autopilot's own (OfflineLoop state_dir) agree, airspeed
    included (finite: the airspeed stage's estimate, synthetic below the pitot's usable speed)."""
    L = OfflineLoop(load_airframe("tiltrotor"), state_dir=tmp_path / "ap")
    logs = open_logs(tmp_path / "rec", meta={"airframe": "tiltrotor"})
    rec = OfflineRecorder(L, logs)
    rec.run_for(0.5)
    c = L.commander
    assert c.set_mode(CopterMode.GUIDED).result == 0
    assert c.arm().result == 0, c.prearm_failures()
    assert c.takeoff(2.0).result == 0
    rec.run_for(2.0)
    rec.detach()
    logs.close()
    L.close()
    _, mine = read_flight_log(logs.paths()["flight"])
    _, own = read_flight_log(L.ap.logs.paths()["flight"])
    assert len(mine) == len(own) == 625
    assert np.isfinite(mine["airspeed"]).all() and mine["airspeed"].max() > 0.3     # it climbed
    for field in ("airspeed", "airspeed_from_sensor", "est_pos", "est_vel", "est_q",
                  "surface_angle", "battery_power"):
        np.testing.assert_array_equal(mine[field], own[field], err_msg=field)
    assert mine["airspeed"][-1] == np.float32(L.ap.airspeed.last.airspeed_m_s)
    assert "_record" not in vars(L.ap)                                  # detached
