"""Identity, heartbeat, mode changes and the three link kinds, against a real pymavlink client."""
from __future__ import annotations

import socket
import time

from pymavlink import mavutil

from gcs_harness import SYSID, Harness, connect, recv

M = mavutil.mavlink


def test_heartbeat_identity(client, harness):
    hb = recv(client, "HEARTBEAT", cond=lambda m: m.get_srcComponent() == 1)
    assert hb.get_srcSystem() == SYSID and hb.get_srcComponent() == M.MAV_COMP_ID_AUTOPILOT1
    assert hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb.type == M.MAV_TYPE_QUADROTOR
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert hb.mavlink_version == 3
    assert hb.get_msgbuf()[0] == 0xFD                      # MAVLink 2 framing
    assert client.flightmode == "STABILIZE"


def test_set_mode_guided_acked_and_reflected(client, harness):
    client.set_mode("GUIDED")
    ack = recv(client, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_SET_MODE)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
    assert ack.get_srcComponent() == 1
    assert (ack.target_system, ack.target_component) == (255, 190)
    assert harness.vehicle.called("set_mode") == [("set_mode", 4)]
    hb = recv(client, "HEARTBEAT", timeout=1.5, cond=lambda m: m.custom_mode == 4)
    assert hb is not None and hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
    client.recv_match(type="HEARTBEAT", blocking=True, timeout=1.5)
    assert client.flightmode == "GUIDED"


def test_heartbeat_is_immediate_on_arm(client, harness):
    recv(client, "HEARTBEAT")                      # just after a periodic one
    t0 = time.monotonic()
    client.arducopter_arm()
    hb = recv(client, "HEARTBEAT", timeout=1.0,
              cond=lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
    assert hb is not None and time.monotonic() - t0 < 0.5
    assert hb.system_status == M.MAV_STATE_ACTIVE


def test_set_mode_message_path(client, harness):
    client.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 5)
    hb = recv(client, "HEARTBEAT", timeout=2.0, cond=lambda m: m.custom_mode == 5)
    assert hb is not None
    assert harness.vehicle.called("set_mode") == [("set_mode", 5)]


def test_gcs_heartbeat_tracked(client, harness):
    t = harness.gcs.last_gcs_heartbeat_wall()
    assert t is not None and time.monotonic() - t < 5


def _free_udp_port() -> int:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    p = s.getsockname()[1]
    s.close()
    return p


def test_udpout_link(tmp_path):
    port = _free_udp_port()
    gcs_side = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255)
    h = Harness([f"udpout:127.0.0.1:{port}"], tmp_path)
    try:
        hb = gcs_side.wait_heartbeat(timeout=3)
        assert hb is not None and hb.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
        gcs_side.mav.command_long_send(SYSID, 0, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                       M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        assert recv(gcs_side, "AUTOPILOT_VERSION") is not None
    finally:
        h.stop()
        gcs_side.close()


def test_tcpin_link_with_reconnect(tmp_path):
    h = Harness(["tcpin:127.0.0.1:0"], tmp_path)
    try:
        for _ in range(2):                       # connect, drop, connect again
            c = mavutil.mavlink_connection(f"tcp:127.0.0.1:{h.port()}", source_system=255,
                                           autoreconnect=False)
            assert c.wait_heartbeat(timeout=3) is not None
            c.mav.command_long_send(SYSID, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0,
                                    0, 0)
            ack = recv(c, "COMMAND_ACK")
            assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
            c.close()
        c1 = mavutil.mavlink_connection(f"tcp:127.0.0.1:{h.port()}", source_system=250)
        c2 = mavutil.mavlink_connection(f"tcp:127.0.0.1:{h.port()}", source_system=251)
        assert c1.wait_heartbeat(timeout=3) and c2.wait_heartbeat(timeout=3)
        c1.close()
        c2.close()
    finally:
        h.stop()


def test_two_links_independent_rates(tmp_path):
    h = Harness(["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"], tmp_path)
    try:
        a, b = connect(h.port(0)), connect(h.port(1), source_system=254)
        for c in (a, b):
            c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            assert c.wait_heartbeat(timeout=3)
        a.mav.command_long_send(SYSID, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                M.MAVLINK_MSG_ID_ATTITUDE, -1, 0, 0, 0, 0, 0)
        assert recv(a, "COMMAND_ACK").result == M.MAV_RESULT_ACCEPTED
        time.sleep(0.2)
        while a.recv_match(blocking=False):
            pass
        while b.recv_match(blocking=False):
            pass
        time.sleep(0.6)
        na = nb = 0
        for c in (a, b):
            while (m := c.recv_match(type="ATTITUDE", blocking=False)) is not None:
                if c is a:
                    na += 1
                else:
                    nb += 1
        assert na == 0 and nb >= 3
    finally:
        h.stop()
