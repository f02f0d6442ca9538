"""Malformed and hostile input: the service never raises and keeps answering correctly."""
from __future__ import annotations

import math
import random
import socket

from pymavlink import mavutil

from gcs_harness import SYSID, recv
from sitl.geo import DEFAULT_HOME

M = mavutil.mavlink
NAN, INF = float("nan"), float("inf")


def _raw_socket_to(harness):
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.connect(("127.0.0.1", harness.port()))
    return s


def _still_answers(client):
    client.mav.command_long_send(SYSID, 1, 31999, 0, 0, 0, 0, 0, 0, 0, 0)
    ack = recv(client, "COMMAND_ACK", cond=lambda m: m.command == 31999)
    assert ack is not None and ack.result == M.MAV_RESULT_UNSUPPORTED


def test_random_bytes_and_truncated_packets(client, harness):
    s = _raw_socket_to(harness)
    rng = random.Random(1234)
    good = M.MAVLink_command_long_message(SYSID, 1, M.MAV_CMD_NAV_LAND, 0, 0, 0, 0, 0, 0, 0, 0)
    enc = M.MAVLink(None, 255, 190)
    buf = good.pack(enc)
    for i in range(300):
        kind = i % 5
        if kind == 0:
            data = bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300)))
        elif kind == 1:
            data = buf[:rng.randint(1, len(buf) - 1)]              # truncated
        elif kind == 2:
            b = bytearray(buf)
            b[rng.randint(0, len(b) - 1)] ^= 0xFF                  # bad CRC / header
            data = bytes(b)
        elif kind == 3:
            data = b"\xfd" + bytes([255]) + bytes(rng.getrandbits(8) for _ in range(20))
        else:
            data = b"\xfe\x09" + bytes(rng.getrandbits(8) for _ in range(30))   # MAVLink 1-ish
        s.send(data)
    s.close()
    _still_answers(client)
    assert harness.gcs.errors == 0, harness.gcs.last_error
    assert harness.vehicle.called("land") == []
    assert harness.gcs.links[0].rx_bad > 0


def test_nan_inf_huge_fields_with_valid_crc(client, harness):
    c = client
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_DO_REPOSITION, 0, NAN, INF, -INF, NAN, 1e9, 1e9, 1e9)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_REPOSITION).result \
        == M.MAV_RESULT_DENIED
    c.mav.command_int_send(SYSID, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                           NAN, NAN, NAN, NAN, 2 ** 31 - 2, -2 ** 31, NAN)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_REPOSITION).result \
        == M.MAV_RESULT_DENIED
    c.mav.command_int_send(SYSID, 1, 77, M.MAV_CMD_DO_REPOSITION, 0, 0, 0, 0, 0, 0, 0, 0, 0)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_REPOSITION).result \
        != M.MAV_RESULT_ACCEPTED
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0, 0, 0, 1e9)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_NAV_TAKEOFF).result \
        == M.MAV_RESULT_DENIED
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, INF, NAN, 0, 0, 0, 0, 0)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_SET_MESSAGE_INTERVAL) \
        .result == M.MAV_RESULT_DENIED
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_CONDITION_YAW, 0, NAN, 0, 0, 0, 0, 0, 0)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_CONDITION_YAW).result \
        == M.MAV_RESULT_DENIED
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_DO_SET_HOME, 0, 0, 0, 0, 0, NAN, 200, 1e9)
    assert recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_SET_HOME).result \
        == M.MAV_RESULT_DENIED
    c.mav.param_set_send(SYSID, 1, b"ANGLE_MAX", NAN, M.MAV_PARAM_TYPE_REAL32)
    pv = recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == "ANGLE_MAX")
    assert pv is not None and math.isfinite(pv.param_value)
    v = harness.vehicle
    assert not v.called("reposition") and not v.called("takeoff") and not v.called("set_home")
    assert harness.gcs.errors == 0, harness.gcs.last_error


def _local(c, frame, mask, x=0, y=0, z=0, vx=0, vy=0, vz=0, yaw=0.0, yaw_rate=0.0):
    c.mav.set_position_target_local_ned_send(0, SYSID, 1, frame, mask, x, y, z, vx, vy, vz,
                                             0, 0, 0, yaw, yaw_rate)


def _targets(harness, n, timeout=1.0):
    import time
    end = time.monotonic() + timeout
    while time.monotonic() < end and len(harness.vehicle.called("set_guided_target")) < n:
        time.sleep(0.01)
    return harness.vehicle.called("set_guided_target")


def test_set_position_target_local(client, harness):
    IGN_VEL_ACC_YAWRATE = 0b100111111000
    harness.vehicle.pos = (10.0, 20.0, -5.0)
    harness.vehicle.yaw = math.pi / 2                      # facing east
    import time
    time.sleep(0.02)
    _local(client, M.MAV_FRAME_LOCAL_NED, IGN_VEL_ACC_YAWRATE, 1, 2, -3, yaw=0.5)
    _local(client, M.MAV_FRAME_LOCAL_OFFSET_NED, 0xFFF8, 0, 0, -2)       # QGC change altitude
    _local(client, M.MAV_FRAME_BODY_NED, 0b110111000111, vx=1.0)          # forward 1 m/s
    _local(client, M.MAV_FRAME_LOCAL_NED, IGN_VEL_ACC_YAWRATE, NAN, 2, -3)   # rejected
    _local(client, M.MAV_FRAME_LOCAL_NED, 0b1000000000)                      # force: rejected
    _local(client, M.MAV_FRAME_GLOBAL_INT, 0)                                # bad frame
    _local(client, M.MAV_FRAME_LOCAL_NED, 0b110111000111, vx=INF)            # rejected
    calls = _targets(harness, 3)
    time.sleep(0.2)
    calls = harness.vehicle.called("set_guided_target")
    assert len(calls) == 3, calls
    _, pos, vel, acc, yaw, rate = calls[0]
    assert pos == (1, 2, -3) and vel is None and acc is None and yaw == 0.5 and rate is None
    _, pos, vel, acc, yaw, rate = calls[1]
    assert pos == (10.0, 20.0, -7.0) and vel is None and yaw is None
    _, pos, vel, acc, yaw, rate = calls[2]
    assert pos is None and abs(vel[0]) < 1e-9 and abs(vel[1] - 1.0) < 1e-9 and rate is None
    assert harness.gcs.rejected_targets == 4


def test_set_position_target_global(client, harness):
    lat = int((DEFAULT_HOME.lat_deg + 0.0001) * 1e7)
    lon = int(DEFAULT_HOME.lon_deg * 1e7)
    client.mav.set_position_target_global_int_send(
        0, SYSID, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, 0b110111111000, lat, lon, 15.0,
        0, 0, 0, 0, 0, 0, 0, 0)
    client.mav.set_position_target_global_int_send(
        0, SYSID, 1, M.MAV_FRAME_GLOBAL_INT, 0b110111111000, lat, lon, NAN, 0, 0, 0, 0, 0, 0, 0, 0)
    client.mav.set_position_target_global_int_send(
        0, SYSID, 1, M.MAV_FRAME_GLOBAL_INT, 0b110111111000, 2 ** 31 - 1, lon, 600, 0, 0, 0, 0, 0,
        0, 0, 0)
    import time
    _targets(harness, 1)
    time.sleep(0.2)
    calls = harness.vehicle.called("set_guided_target")
    assert len(calls) == 1
    _, pos, vel, acc, yaw, rate = calls[0]
    assert abs(pos[0] - 11.09) < 0.1 and abs(pos[1]) < 0.05 and abs(pos[2] + 15.0) < 1e-6


def test_manual_control(client, harness):
    client.mav.manual_control_send(SYSID, 500, -1000, 750, 32767, 0)
    client.mav.manual_control_send(99, 0, 0, 0, 0, 0)                # not for us
    import time
    time.sleep(0.2)
    calls = harness.vehicle.called("manual_control")
    assert calls == [("manual_control", 0.5, -1.0, 0.75, 1.0)]


def test_flood_of_bad_requests_every_one_answered_texts_bounded(client, harness):
    """Every bad PARAM_SET / command / mission request gets its protocol answer; the STATUSTEXTs
    they cause are bounded by the shared limiter (autopilot/mavlink/textlimit.py)."""
    import time
    from autopilot.mavlink import textlimit
    c = client
    n = 600
    want = {"PARAM_ERROR": 0, "PARAM_VALUE": 0, "COMMAND_ACK": 0, "MISSION_ACK": 0}
    got = dict.fromkeys(want, 0)
    texts = 0
    t0 = time.monotonic()

    def pump(timeout):
        nonlocal texts
        end = time.monotonic() + timeout
        while True:
            m = c.recv_match(blocking=True, timeout=max(0.0, end - time.monotonic()))
            if m is None:
                return
            t = m.get_type()
            if t == "STATUSTEXT":
                texts += 1
            elif t in got:
                got[t] += 1

    for i in range(n):
        k = i % 4
        if k == 0:
            c.mav.param_set_send(SYSID, 1, f"NOPE{i}".encode(), 1.0, M.MAV_PARAM_TYPE_REAL32)
            want["PARAM_ERROR"] += 1
        elif k == 1:
            c.mav.param_set_send(SYSID, 1, b"WPNAV_SPEED", 1e6 + i, M.MAV_PARAM_TYPE_REAL32)
            want["PARAM_VALUE"] += 1
        elif k == 2:
            c.mav.command_long_send(SYSID, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 5 + i, 0, 0, 0,
                                    0, 0, 0)
            want["COMMAND_ACK"] += 1
        else:
            c.mav.mission_count_send(SYSID, 1, 3, 9)         # no such plan type
            want["MISSION_ACK"] += 1
        if i % 20 == 19:
            pump(0.002)
    pump(1.0)
    dt = time.monotonic() - t0
    assert got == want, (got, want)
    bound = 2 * textlimit.BURST + 2 * textlimit.RATE_PER_S * dt + dt / textlimit.REPORT_S + 1
    print(f"\nflood: {n} bad requests in {dt:.2f} s, {sum(got.values())} answers, "
          f"{texts} STATUSTEXT (bound {bound:.0f}), limiter {harness.gcs.text_limiter.suppressed} "
          "suppressed")
    assert 0 < texts <= bound
    assert harness.gcs.errors == 0, harness.gcs.last_error
