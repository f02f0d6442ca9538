"""Home position: taken at the first trusted fix, refined while disarmed as the estimator
converges, re-taken on arming unless a ground station set it (ArduPilot's home lock)."""
import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.vehicle_api import MavResult
from sitl.airframe import load_airframe
from sitl.geo import GeoOrigin, ned_to_geodetic


def _home_changes(loop, seconds):
    seen = []
    last = [loop.commander.home]

    def each(_f, L):
        h = L.commander.home
        if h is not last[0]:
            last[0] = h
            seen.append((L.frame.time_s, L.commander.home_ned))
    loop.run_for(seconds, each)
    return seen


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_ekf_home_converges_to_where_the_vehicle_stands(seed):
    L = OfflineLoop(load_airframe("os4"), seed=seed)        # EKF, 0.3 m GPS
    changes = _home_changes(L, 30.0)
    truth = L.frame.pos_ned_m
    assert changes and changes[0][0] < 1.0                   # the first trusted fix
    assert len(changes) >= 2                                 # the rough first home was refined
    assert changes[-1][0] < 10.0                             # ... and refinement stopped
    hn, he, hd = L.commander.home_ned
    # home vs the true spot: the converged estimate's horizontal sigma is 0.09 m (hypot);
    # the first fix alone was 0.4 m off on seed 0
    assert math.hypot(hn - truth[0], he - truth[1]) < 0.3
    assert abs(hd - truth[2]) < 0.3


def test_truth_estimator_keeps_its_first_home():
    L = OfflineLoop(load_airframe("os4"), params={"AHRS_EKF_TYPE": 10})
    changes = _home_changes(L, 5.0)
    assert len(changes) == 1


def test_home_set_by_a_station_survives_arming():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(3.0)
    c = L.commander
    far = GeoOrigin(*ned_to_geodetic(c.origin, 30.0, -20.0, 0.0))
    assert c.set_home(far).result == MavResult.ACCEPTED
    L.run_for(3.0)                                           # no refinement over it
    assert c.home is far
    assert c.arm().result == MavResult.ACCEPTED
    assert c.home is far and c.home_ned[0] == pytest.approx(30.0, abs=1e-6)


def test_home_follows_arming_when_not_set_by_a_station():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(3.0)
    c = L.commander
    before = c.home
    assert c.arm().result == MavResult.ACCEPTED
    assert c.home is not before                               # ArduPilot: home on arming
    assert c.home_ned == pytest.approx(c._pos())


def test_mission_home_is_not_locked():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(3.0)
    c = L.commander
    far = GeoOrigin(*ned_to_geodetic(c.origin, 30.0, -20.0, 0.0))
    assert c.set_home(far, lock=False).result == MavResult.ACCEPTED    # as AUTO's DO_SET_HOME
    assert c.home is far and not c.home_locked
    assert c.arm().result == MavResult.ACCEPTED
    assert c.home is not far and c.home_ned == pytest.approx(c._pos())
