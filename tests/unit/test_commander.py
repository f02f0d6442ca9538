"""Commander: arming rules, modes, commands in the wrong state, bad values, RTL and LAND."""
import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.types import LandedState
from autopilot.vehicle_api import CopterMode, MavResult
from sitl.airframe import load_airframe


@pytest.fixture()
def loop():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(0.5)
    return L


def test_takeoff_while_disarmed_is_denied(loop):
    c = loop.commander
    assert c.set_mode(CopterMode.GUIDED).result == MavResult.ACCEPTED
    r = c.takeoff(10.0)
    assert r.result == MavResult.DENIED and "not armed" in r.reason


def test_takeoff_outside_guided_is_denied(loop):
    c = loop.commander
    assert c.arm().result == MavResult.ACCEPTED          # STABILIZE is armable
    assert c.takeoff(5.0).result == MavResult.DENIED


@pytest.mark.parametrize("mode", [CopterMode.RTL, CopterMode.LAND])
def test_not_armable_modes(loop, mode):
    c = loop.commander
    c.set_mode(mode)
    r = c.arm()
    assert r.result != MavResult.ACCEPTED and "Mode not armable" in r.reason
    assert not c.armed


def test_unknown_and_unsupported_modes(loop):
    c = loop.commander
    assert c.set_mode(99).result == MavResult.DENIED
    assert c.set_mode(CopterMode.AUTO).result == MavResult.DENIED
    assert c.mode == CopterMode.STABILIZE


def test_bad_values_never_change_state(loop):
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(5.0)
    loop.run_for(6.0)
    goal = tuple(c.shaper.goal)
    for bad in ((math.nan, 0.0, 0.0), (math.inf, 0.0, -5.0), (1e12, 0.0, -5.0)):
        assert c.set_guided_target(bad, None, None, None, None).result == MavResult.DENIED
    assert c.set_guided_target(None, (math.nan, 0, 0), None, None, None).result == MavResult.DENIED
    assert c.reposition((1e9, 0.0, -5.0), None, False).result == MavResult.DENIED
    assert c.change_speed(math.nan).result == MavResult.DENIED
    assert c.condition_yaw(math.inf, 0, False, 1).result == MavResult.DENIED
    assert tuple(c.shaper.goal) == goal
    c.manual_control(math.nan, 0, 0, 0)          # ignored silently


def test_disarm_in_flight_needs_force(loop):
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(5.0)
    loop.run_for(5.0)
    assert not c.landed
    assert c.disarm().result == MavResult.DENIED
    assert c.disarm(force=True).result == MavResult.ACCEPTED and not c.armed


def test_auto_disarm_when_not_taking_off(loop):
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    loop.run_for(c.p["DISARM_DELAY"] + 1.0)
    assert not c.armed


def test_rtl_climbs_returns_and_lands(loop):
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.takeoff(5.0)
    loop.run_for(6.0)
    c.set_guided_target((20.0, 10.0, -5.0), None, None, None, None)
    loop.run_for(15.0)
    assert c.set_mode(CopterMode.RTL).result == MavResult.ACCEPTED
    max_alt = [0.0]
    loop.run_for(60.0, lambda f, _: max_alt.__setitem__(0, max(max_alt[0], -f.pos_ned_m[2])))
    assert max_alt[0] == pytest.approx(c.p["RTL_ALT"] / 100 + 0.09, abs=0.3)
    f = loop.frame
    # true landing point vs home, flown on the default EKF: the estimate's horizontal error
    # (GPS 0.3 m 1-sigma per fix) is in it, measured 0.35 m (0.3 m was the truth estimator's bound)
    assert math.hypot(f.pos_ned_m[0], f.pos_ned_m[1]) < 0.6
    assert not c.armed and c.landed_state == LandedState.ON_GROUND


def test_loiter_sticks_fly_in_heading_frame_and_hold_when_centred(loop):
    c = loop.commander
    c.set_mode(CopterMode.LOITER)
    c.arm()
    for _ in range(int(3 * 250)):                 # throttle up to take off
        c.manual_control(0, 0, 0.9, 0)
        loop.step()
    for _ in range(int(4 * 250)):
        c.manual_control(0, 0, 0.5, 0)
        loop.step()
    assert not c.landed
    z0 = loop.frame.pos_ned_m[2]
    for _ in range(int(3 * 250)):                 # pitch forward: north at yaw 0
        c.manual_control(0.5, 0, 0.5, 0)
        loop.step()
    assert loop.frame.vel_ned_m_s[0] > 2.0
    for _ in range(int(8 * 250)):                 # centred: brake and hold
        c.manual_control(0, 0, 0.5, 0)
        loop.step()
    f = loop.frame
    assert math.hypot(*f.vel_ned_m_s[:2]) < 0.1
    assert f.pos_ned_m[2] == pytest.approx(z0, abs=0.3)


def test_stabilize_throttle_mid_is_about_hover(loop):
    c = loop.commander
    c.arm()
    for _ in range(int(2 * 250)):
        c.manual_control(0, 0, 0.6, 0)
        loop.step()
    assert not c.landed and loop.frame.vel_ned_m_s[2] < 0     # climbing
