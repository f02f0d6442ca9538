"""ATTITUDE_TARGET, POSITION_TARGET_LOCAL_NED and GPS_GLOBAL_ORIGIN built from a live
closed loop (one process): what the controllers track, as PX4 streams it in offboard."""
import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.telemetry import BUILDERS, Identity
from autopilot.vehicle_api import MavResult
from sitl.airframe import load_airframe
from sitl.geometry import euler_to_quat, quat_angle_between
from sitl.geometry import G

ATT, POS = M.MAVLINK_MSG_ID_ATTITUDE_TARGET, M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED
ORIGIN = M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN


def _build(loop, mid):
    msg = BUILDERS[mid](loop.commander.status(), Identity(sysid=1, mav_type=M.MAV_TYPE_QUADROTOR))
    if msg is not None:
        msg.pack(M.MAVLink(None, srcSystem=1, srcComponent=1))     # fits its wire types
    return msg


@pytest.fixture()
def hover():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(3.0)
    L.guided_takeoff(5.0, settle_s=12.0)
    return L


def test_nothing_is_targeted_while_disarmed():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(2.0)
    assert _build(L, ATT) is None and _build(L, POS) is None
    o = _build(L, ORIGIN)
    org = L.commander.origin
    assert o.latitude == round(org.lat_deg * 1e7) and o.altitude == round(org.alt_amsl_m * 1000)


def test_hover_targets(hover):
    L, c = hover, hover.commander
    p = _build(L, POS)
    assert p.coordinate_frame == M.MAV_FRAME_LOCAL_NED
    assert not p.type_mask & 0b111                                 # position is used
    assert p.z == pytest.approx(c.home_ned[2] - 5.0, abs=1e-3)
    assert math.hypot(p.vx, p.vy) < 0.05 and abs(p.vz) < 0.05       # arrived: nothing ahead
    a = _build(L, ATT)
    af = L.ap.af
    hover_frac = af.mass_kg * G / af.max_thrust_n()
    assert a.thrust == pytest.approx(hover_frac, rel=0.05)          # weight, over max thrust
    assert quat_angle_between(a.q, euler_to_quat(0.0, 0.0, c._yaw())) < math.radians(2.0)


def test_velocity_target_shows_up(hover):
    L, c = hover, hover.commander
    assert c.set_guided_target(None, (2.0, 0.0, 0.0), None, None, None).result == MavResult.ACCEPTED
    L.run_for(3.0)
    p = _build(L, POS)
    assert p.vx == pytest.approx(2.0, abs=0.05)
    a = _build(L, ATT)
    assert quat_angle_between(a.q, L.frame.q_ned_frd) < math.radians(2.0)      # the vehicle flies its target
    assert a.q[2] < -1e-3                    # nose down against the drag of eq. 7 at 2 m/s


def test_omnidirectional_attitude_target_is_reported():
    L = OfflineLoop(load_airframe("biotetra_ideal"), params={"AHRS_EKF_TYPE": 10})
    L.run_for(1.0)
    L.guided_takeoff(1.0, settle_s=8.0)
    c = L.commander
    q = euler_to_quat(0.0, math.radians(30.0), 0.0)
    for _ in range(250):                                          # a streamed target, 1 s
        assert c.set_attitude_target(q, None).result == MavResult.ACCEPTED
        L.step()
    a = _build(L, ATT)
    assert tuple(a.q) == pytest.approx(q, abs=1e-12)              # the target itself
    assert quat_angle_between(L.frame.q_ned_frd, q) < math.radians(1.0)        # ... and the vehicle is there
    p = _build(L, POS)
    assert p.z == pytest.approx(c.home_ned[2] - 1.0, abs=1e-3)    # position held independently


def test_type_mask_marks_what_is_unused(hover):
    L, c = hover, hover.commander
    assert c.set_guided_target(None, (1.0, 0.5, 0.0), None, None, None).result == MavResult.ACCEPTED
    L.run_for(1.0)
    p = _build(L, POS)
    assert p.type_mask & 0b111 == 0b111          # a velocity command: no position is tracked
    assert not p.type_mask & 0b111000            # ... the velocity is
    assert (p.vx, p.vy, p.vz) == pytest.approx((1.0, 0.5, 0.0), abs=0.05)
    assert c.set_guided_target((5.0, 5.0, -5.0), None, None, None, None).result == MavResult.ACCEPTED
    L.run_for(1.0)
    assert not _build(L, POS).type_mask & 0b111  # back to a position target
