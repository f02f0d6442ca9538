"""COMMAND_LONG / COMMAND_INT behaviour seen from a pymavlink client."""
from __future__ import annotations

import math
import time

from pymavlink import mavutil

from autopilot.vehicle_api import CommandResult, MavResult
from gcs_harness import SYSID, recv
from sitl.geo import DEFAULT_HOME, GeoOrigin

M = mavutil.mavlink
NAN = float("nan")


def cmd_long(c, command, *p, target_comp=1):
    p = list(p) + [0.0] * (7 - len(p))
    c.mav.command_long_send(SYSID, target_comp, command, 0, *p)


def ack_for(c, command, timeout=2.0):
    return recv(c, "COMMAND_ACK", timeout, cond=lambda m: m.command == command)


def test_arm_denied_with_statustext(client, harness):
    harness.vehicle.arm_result = CommandResult(MavResult.DENIED, "PreArm: GPS not healthy")
    cmd_long(client, M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    ack = ack_for(client, M.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == M.MAV_RESULT_DENIED
    st = recv(client, "STATUSTEXT", cond=lambda m: "PreArm" in m.text)
    assert st is not None and st.text == "PreArm: GPS not healthy"
    assert st.severity <= M.MAV_SEVERITY_WARNING


def test_force_arm_magic(client, harness):
    cmd_long(client, M.MAV_CMD_COMPONENT_ARM_DISARM, 1, 2989)
    assert ack_for(client, M.MAV_CMD_COMPONENT_ARM_DISARM).result == M.MAV_RESULT_ACCEPTED
    cmd_long(client, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 21196)
    assert ack_for(client, M.MAV_CMD_COMPONENT_ARM_DISARM).result == M.MAV_RESULT_ACCEPTED
    assert harness.vehicle.called("arm") == [("arm", True)]
    assert harness.vehicle.called("disarm") == [("disarm", True)]


def test_unknown_command_unsupported(client, harness):
    cmd_long(client, 31999, 1, 2, 3)
    ack = ack_for(client, 31999)
    assert ack is not None and ack.result == M.MAV_RESULT_UNSUPPORTED


def test_duplicate_command_executed_once(client, harness):
    for _ in range(3):                       # MAVSDK retransmits the same message
        cmd_long(client, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 5.0)
    acks = [ack_for(client, M.MAV_CMD_NAV_TAKEOFF) for _ in range(3)]
    assert all(a is not None and a.result == M.MAV_RESULT_ACCEPTED for a in acks)
    assert harness.vehicle.called("takeoff") == [("takeoff", 5.0)]
    # a different command in between is a new request
    cmd_long(client, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, 7.0)
    assert ack_for(client, M.MAV_CMD_NAV_TAKEOFF).result == M.MAV_RESULT_ACCEPTED
    assert harness.vehicle.called("takeoff")[-1] == ("takeoff", 7.0)


def test_takeoff_nan_alt_means_default(client, harness):
    cmd_long(client, M.MAV_CMD_NAV_TAKEOFF, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack_for(client, M.MAV_CMD_NAV_TAKEOFF).result == M.MAV_RESULT_ACCEPTED
    (_, alt), = harness.vehicle.called("takeoff")
    assert math.isnan(alt)


def test_autopilot_version(client, harness):
    cmd_long(client, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, target_comp=0)
    assert ack_for(client, M.MAV_CMD_REQUEST_MESSAGE).result == M.MAV_RESULT_ACCEPTED
    av = recv(client, "AUTOPILOT_VERSION")
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_INT
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE
    assert av.capabilities & M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
    assert av.flight_sw_version == 0x040500FF
    assert av.uid != 0
    cmd_long(client, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES, 1)
    assert ack_for(client, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES).result == 0
    av2 = recv(client, "AUTOPILOT_VERSION")
    assert av2.uid == av.uid


def _count(c, mtype, seconds):
    end = time.monotonic() + seconds
    n = 0
    while time.monotonic() < end:
        m = c.recv_match(type=mtype, blocking=True, timeout=end - time.monotonic())
        if m is not None:
            n += 1
    return n


def test_set_and_get_message_interval(client, harness):
    cmd_long(client, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD, 20000)  # 50 Hz
    assert ack_for(client, M.MAV_CMD_SET_MESSAGE_INTERVAL).result == M.MAV_RESULT_ACCEPTED
    n = _count(client, "VFR_HUD", 1.0)
    assert 35 <= n <= 60, n
    cmd_long(client, M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD)
    assert ack_for(client, M.MAV_CMD_GET_MESSAGE_INTERVAL).result == M.MAV_RESULT_ACCEPTED
    mi = recv(client, "MESSAGE_INTERVAL")
    assert mi.message_id == M.MAVLINK_MSG_ID_VFR_HUD and mi.interval_us == 20000
    cmd_long(client, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD, -1)
    assert ack_for(client, M.MAV_CMD_SET_MESSAGE_INTERVAL).result == M.MAV_RESULT_ACCEPTED
    time.sleep(0.1)
    assert _count(client, "VFR_HUD", 0.6) == 0
    cmd_long(client, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_VFR_HUD, 0)   # default
    assert ack_for(client, M.MAV_CMD_SET_MESSAGE_INTERVAL).result == M.MAV_RESULT_ACCEPTED
    n = _count(client, "VFR_HUD", 1.0)
    assert 2 <= n <= 6, n
    cmd_long(client, M.MAV_CMD_SET_MESSAGE_INTERVAL, 31000, 1000)   # nothing we can stream
    assert ack_for(client, M.MAV_CMD_SET_MESSAGE_INTERVAL).result == M.MAV_RESULT_UNSUPPORTED


def test_request_data_stream_legacy(client, harness):
    client.mav.request_data_stream_send(SYSID, 1, M.MAV_DATA_STREAM_ALL, 0, 0)   # stop all
    time.sleep(0.2)
    assert _count(client, "GLOBAL_POSITION_INT", 0.6) == 0
    client.mav.request_data_stream_send(SYSID, 1, M.MAV_DATA_STREAM_POSITION, 20, 1)
    n = _count(client, "GLOBAL_POSITION_INT", 1.0)
    assert 14 <= n <= 26, n


def test_request_home_and_unsupported_requests(client, harness):
    cmd_long(client, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HOME_POSITION)
    assert ack_for(client, M.MAV_CMD_REQUEST_MESSAGE).result == M.MAV_RESULT_ACCEPTED
    hp = recv(client, "HOME_POSITION")
    assert abs(hp.latitude - DEFAULT_HOME.lat_deg * 1e7) < 2
    for mid in (300, 395, 397):
        cmd_long(client, M.MAV_CMD_REQUEST_MESSAGE, mid)
        assert ack_for(client, M.MAV_CMD_REQUEST_MESSAGE).result == M.MAV_RESULT_UNSUPPORTED
    harness.vehicle.home = None
    time.sleep(0.05)
    cmd_long(client, M.MAV_CMD_GET_HOME_POSITION)
    assert ack_for(client, M.MAV_CMD_GET_HOME_POSITION).result == M.MAV_RESULT_FAILED


def test_reposition_command_int(client, harness):
    lat, lon = DEFAULT_HOME.lat_deg + 0.0001, DEFAULT_HOME.lon_deg
    client.mav.command_int_send(SYSID, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                M.MAV_CMD_DO_REPOSITION, 0, 0, -1,
                                M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, NAN,
                                int(lat * 1e7), int(lon * 1e7), 10.0)
    assert ack_for(client, M.MAV_CMD_DO_REPOSITION).result == M.MAV_RESULT_ACCEPTED
    (_, pos, yaw, change), = harness.vehicle.called("reposition")
    assert abs(pos[0] - 11.09) < 0.1 and abs(pos[1]) < 0.05 and abs(pos[2] + 10.0) < 1e-6
    assert yaw is None and change is True


def test_reposition_absurd_denied(client, harness):
    cmd_long(client, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, 1e9, 149.0, 600.0)
    assert ack_for(client, M.MAV_CMD_DO_REPOSITION).result == M.MAV_RESULT_DENIED
    cmd_long(client, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, DEFAULT_HOME.lat_deg,
             DEFAULT_HOME.lon_deg, 1e9)
    assert ack_for(client, M.MAV_CMD_DO_REPOSITION).result == M.MAV_RESULT_DENIED
    cmd_long(client, M.MAV_CMD_DO_REPOSITION, -1, 1, 0, NAN, float("inf"), 0, 0)
    assert ack_for(client, M.MAV_CMD_DO_REPOSITION).result == M.MAV_RESULT_DENIED
    assert harness.vehicle.called("reposition") == []


def test_nan_params_handled(client, harness):
    cmd_long(client, M.MAV_CMD_COMPONENT_ARM_DISARM, NAN, NAN, NAN, NAN, NAN, NAN, NAN)
    assert ack_for(client, M.MAV_CMD_COMPONENT_ARM_DISARM).result == M.MAV_RESULT_DENIED
    cmd_long(client, M.MAV_CMD_DO_SET_MODE, 1, NAN)
    assert ack_for(client, M.MAV_CMD_DO_SET_MODE).result == M.MAV_RESULT_DENIED
    cmd_long(client, M.MAV_CMD_DO_CHANGE_SPEED, 1, NAN, -1, 0)
    assert ack_for(client, M.MAV_CMD_DO_CHANGE_SPEED).result == M.MAV_RESULT_ACCEPTED
    cmd_long(client, M.MAV_CMD_REQUEST_MESSAGE, NAN)
    assert ack_for(client, M.MAV_CMD_REQUEST_MESSAGE).result == M.MAV_RESULT_DENIED
    assert harness.vehicle.called("arm") == [] and harness.vehicle.called("change_speed") == []
    assert harness.gcs.errors == 0


def test_simple_vehicle_commands(client, harness):
    v = harness.vehicle
    cmd_long(client, M.MAV_CMD_NAV_LAND)
    assert ack_for(client, M.MAV_CMD_NAV_LAND).result == 0
    cmd_long(client, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
    assert ack_for(client, M.MAV_CMD_NAV_RETURN_TO_LAUNCH).result == 0
    cmd_long(client, M.MAV_CMD_NAV_LOITER_UNLIM)
    assert ack_for(client, M.MAV_CMD_NAV_LOITER_UNLIM).result == 0
    cmd_long(client, M.MAV_CMD_DO_CHANGE_SPEED, 1, 7.5, -1, 0)
    assert ack_for(client, M.MAV_CMD_DO_CHANGE_SPEED).result == 0
    cmd_long(client, M.MAV_CMD_CONDITION_YAW, 90, 30, 1, 1)
    assert ack_for(client, M.MAV_CMD_CONDITION_YAW).result == 0
    cmd_long(client, M.MAV_CMD_DO_SET_HOME, 1)
    assert ack_for(client, M.MAV_CMD_DO_SET_HOME).result == 0
    cmd_long(client, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, -35.0, 149.0, 600.0)
    assert ack_for(client, M.MAV_CMD_DO_SET_HOME).result == 0
    cmd_long(client, M.MAV_CMD_MISSION_START, 0, 0)
    assert ack_for(client, M.MAV_CMD_MISSION_START).result == M.MAV_RESULT_DENIED
    assert v.called("land") and v.called("return_to_launch")
    assert ("set_mode", 5) in v.calls and ("change_speed", 7.5) in v.calls
    (_, yaw, rate, rel, d), = v.called("condition_yaw")
    assert abs(yaw - math.pi / 2) < 1e-9 and abs(rate - math.radians(30)) < 1e-9 and rel and d == 1
    homes = v.called("set_home")
    assert homes[0] == ("set_home", None) and abs(homes[1][1].lat_deg + 35.0) < 1e-6


def test_run_prearm_checks(client, harness):
    harness.vehicle.prearm_failures = ("Compass not calibrated", "Battery low")
    time.sleep(0.05)
    cmd_long(client, M.MAV_CMD_RUN_PREARM_CHECKS)
    assert ack_for(client, M.MAV_CMD_RUN_PREARM_CHECKS).result == M.MAV_RESULT_ACCEPTED
    texts = {recv(client, "STATUSTEXT").text for _ in range(2)}
    assert texts == {"PreArm: Compass not calibrated", "PreArm: Battery low"}


def test_ack_only_for_our_target(client, harness):
    client.mav.command_long_send(42, 1, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
    client.mav.command_long_send(SYSID, 154, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
    assert ack_for(client, M.MAV_CMD_NAV_LAND, timeout=0.5) is None
    assert harness.vehicle.called("land") == []


def test_home_change_is_pushed_at_once(client, harness):
    """ArduPilot sends HOME_POSITION whenever home is set; the 0.5 Hz stream alone would leave
    a station with the old home for up to 2 s (streams are in sim time: longer at speed-up 1)."""
    client.mav.command_long_send(SYSID, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                 M.MAVLINK_MSG_ID_HOME_POSITION, -1, 0, 0, 0, 0, 0)
    assert ack_for(client, M.MAV_CMD_SET_MESSAGE_INTERVAL).result == M.MAV_RESULT_ACCEPTED
    time.sleep(0.1)
    harness.vehicle.home = GeoOrigin(-35.0, 149.0, 600.0)
    hp = recv(client, "HOME_POSITION", timeout=1.0)
    assert hp is not None and abs(hp.latitude + 35.0 * 1e7) < 2 and abs(hp.altitude - 600000) < 2
