"""Whole-SITL flights over UDP with pymavlink: modes, acknowledgements, positions, bad input."""
import math
import os
import random

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

pytestmark = pytest.mark.sitl
M = mavutil.mavlink


def test_identity_and_mode_names(sitl_factory):
    s, g = sitl_factory()
    hb = g.heartbeat() or g.m.wait_heartbeat(timeout=10)
    assert hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA and hb.type == M.MAV_TYPE_QUADROTOR
    assert g.m.flightmode == "STABILIZE"
    g.m.set_mode("ALT_HOLD")
    g.wait(lambda: g.mode() == 2, what="ALT_HOLD")
    g.wait(lambda: g.m.flightmode == "ALT_HOLD", what="pymavlink's flightmode ALT_HOLD", sim_s=2)


def test_commands_in_wrong_state_get_the_right_ack(sitl_factory):
    s, g = sitl_factory()
    g.wait(g.prearm_ok, what="pre-arm")
    assert g.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 10).result == M.MAV_RESULT_DENIED
    assert g.command(176, 1, 6).result == M.MAV_RESULT_ACCEPTED       # RTL mode
    r = g.command(400, 1)
    assert r.result in (M.MAV_RESULT_DENIED, M.MAV_RESULT_FAILED)     # RTL is not armable
    g.wait(lambda: any("armable" in t for t in g.texts), what="STATUSTEXT reason")
    assert not g.armed()
    assert g.command(176, 1, 99).result == M.MAV_RESULT_DENIED        # no such mode
    assert g.command(31999).result == M.MAV_RESULT_UNSUPPORTED        # unknown command
    assert g.command(400, math.nan).result != M.MAV_RESULT_ACCEPTED or not g.armed()


def test_guided_takeoff_goto_global_and_land(sitl_factory):
    s, g = sitl_factory()
    g.takeoff(8.0)
    g.wait(lambda: g.last["EXTENDED_SYS_STATE"].landed_state == M.MAV_LANDED_STATE_IN_AIR,
           what="IN_AIR")
    gp = g.last["GLOBAL_POSITION_INT"]
    # SET_POSITION_TARGET_GLOBAL_INT ~20 m east, same relative altitude
    lat, lon = gp.lat, gp.lon + int(20.0 / (111319.5 * math.cos(math.radians(gp.lat / 1e7))) * 1e7)
    for _ in range(3):
        g.m.mav.set_position_target_global_int_send(
            0, g.m.target_system, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0b110111111000,
            lat, lon, 8.0, 0, 0, 0, 0, 0, 0, 0, 0)
    g.wait(lambda: abs(g.pos()[1] - 20.0) < 0.5 and abs(g.pos()[0]) < 0.5, sim_s=30,
           what="20 m east")
    # the tracked targets come back (PX4-style default streams, armed only); once settled, a
    # target stamped after the position it is compared with (an older one, sent while the
    # vehicle still moved at metres per second, lags it by up to a stream period)
    g.wait(lambda: math.hypot(g.last["LOCAL_POSITION_NED"].vx, g.last["LOCAL_POSITION_NED"].vy)
           < 0.3, sim_s=10, what="settled at 20 m east")
    t_pos = g.last["LOCAL_POSITION_NED"].time_boot_ms
    g.wait(lambda: "POSITION_TARGET_LOCAL_NED" in g.last and "ATTITUDE_TARGET" in g.last
           and g.last["POSITION_TARGET_LOCAL_NED"].time_boot_ms >= t_pos,
           sim_s=3, what="target telemetry")
    pt, at = g.last["POSITION_TARGET_LOCAL_NED"], g.last["ATTITUDE_TARGET"]
    assert abs(pt.y - g.pos()[1]) < 1.0 and not pt.type_mask & 0b111
    assert 0.2 < at.thrust < 0.8                                # hover, as a fraction of max
    # SET_POSITION_TARGET_LOCAL_NED velocity: 2 m/s north for a while
    for _ in range(10):
        g.m.mav.set_position_target_local_ned_send(0, g.m.target_system, 1, M.MAV_FRAME_LOCAL_NED,
                                                   0b110111000111, 0, 0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0)
        g.pump(0.02)
    g.wait(lambda: g.last["LOCAL_POSITION_NED"].vx > 1.5, sim_s=5, what="velocity target")
    # land via NAV_LAND: LAND mode, touchdown, auto-disarm
    assert g.command(M.MAV_CMD_NAV_LAND).result == 0
    g.wait(lambda: g.mode() == 9, what="LAND mode")
    g.wait(lambda: not g.armed(), sim_s=60, what="disarm after landing")
    # the reported (estimated) height on the ground: the default EKF's baro/GPS height error is in
    # it, measured 0.22 m (the truth estimator's bound was 0.2 m)
    assert abs(g.pos()[2]) < 0.4
    g.wait(lambda: g.last["EXTENDED_SYS_STATE"].landed_state == M.MAV_LANDED_STATE_ON_GROUND,
           sim_s=3, what="EXTENDED_SYS_STATE on ground")


def test_rtl_returns_home(sitl_factory):
    s, g = sitl_factory()
    g.takeoff(5.0)
    g.m.mav.set_position_target_local_ned_send(0, g.m.target_system, 1, M.MAV_FRAME_LOCAL_NED,
                                               0b110111111000, 15, -10, -5, 0, 0, 0, 0, 0, 0, 0, 0)
    g.wait(lambda: math.dist(g.pos(), (15, -10, -5)) < 0.5, sim_s=30, what="goto")
    assert g.command(M.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == 0
    g.wait(lambda: g.mode() == 6, what="RTL mode")
    g.wait(lambda: -g.pos()[2] > 14.0, sim_s=30, what="RTL climb to RTL_ALT 15 m")
    g.wait(lambda: not g.armed(), sim_s=120, what="RTL land and disarm")
    assert math.hypot(*g.pos()[:2]) < 0.5


def test_manual_control_alt_hold_and_stabilize(sitl_factory):
    s, g = sitl_factory(speedup=1)
    g.wait(g.prearm_ok, what="pre-arm")

    def sticks(x, y, z, r, seconds):
        t0 = g.t_sim
        while g.t_sim - t0 < seconds:
            g.m.mav.manual_control_send(g.m.target_system, x, y, z, r, 0)
            g.pump(0.05)

    g.m.set_mode("ALT_HOLD")
    g.wait(lambda: g.mode() == 2, what="ALT_HOLD")
    sticks(0, 0, 0, 0, 0.5)
    assert g.command(400, 1).result == 0
    sticks(0, 0, 1000, 0, 3.0)                  # full throttle: climb at PILOT_SPEED_UP
    z1 = -g.pos()[2]
    assert z1 > 3.0
    sticks(0, 0, 500, 0, 2.0)                   # centred: hold height
    z2 = -g.pos()[2]
    sticks(0, 0, 500, 0, 2.0)
    assert abs(-g.pos()[2] - z2) < 0.3
    sticks(0, 500, 500, 0, 1.0)                 # roll right: moves east
    assert g.last["LOCAL_POSITION_NED"].vy > 0.3
    att = g.last["ATTITUDE"]
    assert att.roll > 0.05


def test_hostile_input_never_crashes(sitl_factory):
    s, g = sitl_factory()
    rng = random.Random(1)
    sock = g.m
    # garbage bytes and truncated frames straight into the autopilot's socket
    for _ in range(200):
        sock.write(bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300))))
    for cmd in (M.MAV_CMD_NAV_TAKEOFF, 176, 400, M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_SET_MESSAGE_INTERVAL,
                M.MAV_CMD_CONDITION_YAW, M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_REQUEST_MESSAGE):
        a = g.command(cmd, math.nan, math.inf, -math.inf, 1e38, math.nan, math.nan, math.nan)
        assert a.result != M.MAV_RESULT_ACCEPTED or cmd in (M.MAV_CMD_DO_CHANGE_SPEED,)
    g.m.mav.set_position_target_local_ned_send(0, g.m.target_system, 1, M.MAV_FRAME_LOCAL_NED, 0,
                                               math.nan, math.inf, 1e30, math.nan, 0, 0, 0, 0, 0,
                                               math.nan, 0)
    g.m.mav.manual_control_send(g.m.target_system, 32767, -32768, 32767, 0, 0)
    g.pump(0.5)
    # still alive and answering, still disarmed
    assert g.command(M.MAV_CMD_REQUEST_MESSAGE, 148).result == 0
    assert s.proc.poll() is None and not g.armed()
