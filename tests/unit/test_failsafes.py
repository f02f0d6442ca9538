"""Failsafes and geofence in closed loop (one process; wall clock injected where it matters)."""
import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.commander import geofence as gf
from autopilot.mission.items import FRAME_GLOBAL_INT, MissionItem
from autopilot.vehicle_api import CopterMode
from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME, ned_to_geodetic


class FakeWall:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def _airborne(params=None, alt=5.0):
    L = OfflineLoop(load_airframe("os4"), params=params or {})
    wall = FakeWall()
    L.commander.wall = wall
    L.run_for(0.5)
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    assert c.arm().result == 0
    c.takeoff(alt)
    L.run_for(8.0)
    return L, c, wall


def test_point_in_polygon_and_fence_shapes():
    sq = ((0.0, 0.0), (10.0, 0.0), (10.0, 10.0), (0.0, 10.0))
    assert gf.point_in_polygon(5, 5, sq) and not gf.point_in_polygon(15, 5, sq)
    o = DEFAULT_HOME
    items = []
    for i, (n, e) in enumerate(((-20, -20), (20, -20), (20, 20), (-20, 20))):
        lat, lon, _ = ned_to_geodetic(o, n, e, 0)
        items.append(MissionItem(i, FRAME_GLOBAL_INT, gf.POLY_INCL, 0, 1, 4, 0, 0, 0,
                                 int(lat * 1e7), int(lon * 1e7), 0.0, 1))
    lat, lon, _ = ned_to_geodetic(o, 5, 5, 0)
    items.append(MissionItem(4, FRAME_GLOBAL_INT, gf.CIRCLE_EXCL, 0, 1, 3.0, 0, 0, 0,
                             int(lat * 1e7), int(lon * 1e7), 0.0, 1))
    s = gf.build_fence(items, o)
    assert len(s.incl_polygons) == 1 and len(s.excl_circles) == 1
    home = (0.0, 0.0, 0.0)
    args = (4, 100.0, -10.0, 300.0, 1.0)
    assert gf.check((0.0, 0.0, -5.0), home, s, *args) == gf.BREACH_NONE
    assert gf.check((25.0, 0.0, -5.0), home, s, *args) == gf.BREACH_BOUNDARY
    assert gf.check((5.0, 6.0, -5.0), home, s, *args) == gf.BREACH_BOUNDARY   # in the hole
    assert gf.check((0.0, 0.0, -150.0), home, s, 1, 100.0, -10.0, 300.0, 1.0) == gf.BREACH_MAXALT


def test_altitude_fence_breach_triggers_rtl():
    L, c, _ = _airborne({"FENCE_ENABLE": 1, "FENCE_TYPE": 1, "FENCE_ALT_MAX": 12,
                         "FENCE_ACTION": 1})
    c.set_guided_target((0.0, 0.0, c.home_ned[2] - 20.0), None, None, None, None)
    alts = []
    L.run_for(20.0, lambda f, _: alts.append(c.home_ned[2] - f.pos_ned_m[2]))
    assert c.mode == CopterMode.RTL
    assert any("Fence breach" in m for _, m in c.messages)
    assert max(alts) < 13.0                          # turned back at the margin


def test_polygon_fence_from_the_fence_plan():
    L, c, _ = _airborne({"FENCE_ENABLE": 1, "FENCE_TYPE": 4, "FENCE_ACTION": 2})
    o = L.ap.origin
    items = []
    for i, (n, e) in enumerate(((-15, -15), (15, -15), (15, 15), (-15, 15))):
        lat, lon, _ = ned_to_geodetic(o, n, e, 0)
        items.append(MissionItem(i, FRAME_GLOBAL_INT, gf.POLY_INCL, 0, 1, 4, 0, 0, 0,
                                 int(lat * 1e7), int(lon * 1e7), 0.0, 1))
    L.ap.missions.replace(1, items)
    c.set_guided_target((40.0, 0.0, c.home_ned[2] - 5.0), None, None, None, None)
    xs = []
    L.run_for(25.0, lambda f, _: xs.append(f.pos_ned_m[0]))
    assert c.mode == CopterMode.LAND or not c.armed
    assert max(xs) < 13.0 + 5.0 + 2.5                # breach at 13 m (margin 2), v^2/2a = 5 m
    assert c.status().fence_breached or not c.armed


def test_gcs_heartbeat_loss_is_judged_in_wall_time():
    L, c, wall = _airborne({"FS_GCS_ENABLE": 1, "FS_GCS_TIMEOUT": 5})
    beat = [wall.t]
    c.gcs_heartbeat_wall = lambda: beat[0]
    L.run_for(30.0)                                   # 30 s simulated, no wall time passes
    assert c.mode == CopterMode.GUIDED
    wall.t += 6.0                                     # 6 s of wall time without a heartbeat
    L.run_for(0.5)
    assert c.mode == CopterMode.RTL
    assert any(m == "GCS Failsafe" for _, m in c.messages)
    beat[0] = wall.t
    L.run_for(0.5)
    assert any(m == "GCS Failsafe Cleared" for _, m in c.messages)


def test_low_battery_voltage_for_10_s_triggers_its_action():
    L, c, _ = _airborne({"BATT_LOW_VOLT": 12.55, "BATT_FS_LOW_ACT": 1})   # above the sagged voltage
    L.run_for(9.0)
    assert c.mode == CopterMode.GUIDED or any("Battery low" in m for _, m in c.messages)
    L.run_for(3.0)
    assert c.mode == CopterMode.LAND
    assert any("Battery low" in m for _, m in c.messages)


def test_streamed_velocity_stops_when_the_stream_is_lost():
    L, c, wall = _airborne()
    for _ in range(20):
        c.set_guided_target(None, (2.0, 0.0, 0.0), None, None, None)
        L.run_for(0.1)
    assert L.frame.vel_ned_m_s[0] > 1.5
    wall.t += 3.5                                     # GUID_TIMEOUT 3 s of wall time
    L.run_for(5.0)
    assert math.hypot(*L.frame.vel_ned_m_s[:2]) < 0.1
    assert any("stream lost" in m for _, m in c.messages)


def test_attitude_target_tilts_and_holds_height():
    L, c, wall = _airborne()
    from sitl.geometry import euler_to_quat
    z0 = L.frame.pos_ned_m[2]
    for _ in range(30):
        assert c.set_attitude_target(euler_to_quat(math.radians(10), 0.0, 0.0), 0.5).result == 0
        L.run_for(0.1)
    assert L.frame.vel_ned_m_s[1] > 1.0               # rolled right: accelerates east
    assert abs(L.frame.pos_ned_m[2] - z0) < 0.3       # thrust 0.5 = hold height
    assert c.set_attitude_target((math.nan, 0, 0, 0), 0.5).result != 0


def test_flight_termination_stops_the_motors():
    L, c, _ = _airborne()
    assert c.terminate_flight().result == 0
    assert not c.armed
    L.run_for(0.5)
    assert L.frame.vel_ned_m_s[2] > 3.0               # falling
    assert all(w < 300 for w in L.frame.rotor_speed_rad_s)


def _drop_gps(loop):
    orig = loop.sim.step_frame

    def step(pwm, rate):
        s = orig(pwm, rate)
        s.get("sensors", {}).pop("gps", None)
        return s
    loop.sim.step_frame = step


def test_permanent_gps_loss_lands_instead_of_flying_away():
    """Sensor-based estimate, GPS gone for good: EKF failsafe (FS_EKF_ACTION 1) lands."""
    L, c, _ = _airborne({"AHRS_EKF_TYPE": 0})
    assert c.est_health["position"]
    x0 = L.frame.pos_ned_m
    _drop_gps(L)
    L.run_for(60.0)
    assert any("EKF failsafe" in m for _, m in c.messages)
    assert not c.armed and c.landed
    f = L.frame
    assert abs(f.pos_ned_m[2]) < 0.2                             # on the ground
    # it comes down where dead reckoning has taken it: measured 17.8 m from a 5 m hover with the
    # complementary filter, whose tilt drifts ~1 deg once GPS stops correcting it
    assert math.hypot(f.pos_ned_m[0] - x0[0], f.pos_ned_m[1] - x0[1]) < 25.0
