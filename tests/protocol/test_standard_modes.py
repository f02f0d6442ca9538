"""Standard modes: AVAILABLE_MODES enumeration, CURRENT_MODE, DO_SET_STANDARD_MODE."""
from gcs_harness import SYSID, Harness, recv
from pymavlink import mavutil

from autopilot.mavlink.dialect import mavlink as M
from autopilot.vehicle_api import CopterMode


def _cmd(c, cmd, *p):
    p = list(p) + [0.0] * (7 - len(p))
    c.mav.command_long_send(SYSID, 1, cmd, 0, *p)
    return recv(c, ["COMMAND_ACK"], 2.0, lambda a: a.command == cmd)


def test_available_modes_all_and_by_index(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    try:
        # a client that knows the development messages (QGroundControl's dialect does)
        c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{h.port()}", source_system=255,
                                       source_component=190, dialect="all")
        c.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert recv(c, ["HEARTBEAT"], 3)
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, 435, 0).result == 0
        got = {}
        while True:
            m = recv(c, ["AVAILABLE_MODES"], 1.0)
            if m is None:
                break
            got[m.mode_index] = m
            if len(got) == m.number_modes:
                break
        n = next(iter(got.values())).number_modes
        assert sorted(got) == list(range(1, n + 1))          # QGC stops at mode_index == n
        names = {m.mode_name: m for m in got.values()}
        assert names["LOITER"].standard_mode == M.MAV_STANDARD_MODE_POSITION_HOLD
        assert names["RTL"].custom_mode == CopterMode.RTL
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, 435, 3).result == 0
        assert recv(c, ["AVAILABLE_MODES"], 1.0).mode_index == 3
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, 435, 99).result == M.MAV_RESULT_DENIED
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, 436).result == 0
        assert recv(c, ["CURRENT_MODE"], 1.0) is not None
        assert _cmd(c, M.MAV_CMD_DO_SET_STANDARD_MODE, M.MAV_STANDARD_MODE_ALTITUDE_HOLD).result == 0
        assert h.vehicle.called("set_mode")[-1][1] == CopterMode.ALT_HOLD
        assert _cmd(c, M.MAV_CMD_DO_SET_STANDARD_MODE, M.MAV_STANDARD_MODE_ORBIT).result == \
            M.MAV_RESULT_FAILED
    finally:
        h.stop()
