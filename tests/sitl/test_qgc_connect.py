"""QGroundControl's initial connect sequence (MAVLINK_COMPAT.md §1.2, ArduPilot plugin) against
the real SITL, with pymavlink: every request must be answered well inside QGC's 3 s timeout."""
import os
import struct
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

pytestmark = pytest.mark.sitl
M = mavutil.mavlink
QGC_SYSID, QGC_COMPID = 255, 190
ANSWER_S = 1.0          # QGC waits 3 s per try; we want far less


def _ftp(seq, session, opcode, size=0, offset=0, data=b""):
    hdr = struct.pack("<HBBBBBBI", seq, session, opcode, size, 0, 0, 0, offset)
    return list((hdr + data).ljust(251, b"\0"))


def _ftp_reply(msg):
    raw = bytes(msg.payload)
    seq, session, opcode, size, req, burst, _pad, offset = struct.unpack("<HBBBBBBI", raw[:12])
    return seq, opcode, req, burst, offset, raw[12:12 + size]


def test_qgc_initial_connect_sequence(sitl_factory):
    s, g = sitl_factory(speedup=1)
    # home (mission item 0) exists once the default EKF has a GPS-aided position, ~0.3 s of sim
    # time after boot (the truth estimator had one at the first frame): connect after that
    g.wait(g.prearm_ok, what="pre-arm ok (position estimate)", sim_s=10)
    m = g.m
    tgt = m.target_system
    # QGC identifies itself and keeps a 1 Hz heartbeat
    m.mav.srcSystem, m.mav.srcComponent = QGC_SYSID, QGC_COMPID
    m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def request(cmd, *p, expect=None):
        t0 = time.monotonic()
        a = g.command(cmd, *p, timeout=ANSWER_S)
        assert time.monotonic() - t0 < ANSWER_S
        if expect is not None:
            assert a.result in expect, (cmd, p, a.result)
        assert (a.target_system, a.target_component) == (QGC_SYSID, QGC_COMPID)
        return a

    # 1. AUTOPILOT_VERSION
    request(M.MAV_CMD_REQUEST_MESSAGE, 148, expect={M.MAV_RESULT_ACCEPTED})
    g.wait(lambda: "AUTOPILOT_VERSION" in g.last, wall_s=ANSWER_S, what="AUTOPILOT_VERSION")
    caps = g.last["AUTOPILOT_VERSION"].capabilities
    for bit in (M.MAV_PROTOCOL_CAPABILITY_MAVLINK2, M.MAV_PROTOCOL_CAPABILITY_MISSION_INT,
                M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT, M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE,
                M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY):
        assert caps & bit
    # 2. standard modes, 3. component metadata / information: an answer, whatever it is
    request(M.MAV_CMD_REQUEST_MESSAGE, 435, 0)
    request(M.MAV_CMD_REQUEST_MESSAGE, 397)
    request(M.MAV_CMD_REQUEST_MESSAGE, 395)
    # 4. parameters: the ArduPilot plugin tries MAVLink FTP @PARAM/param.pck first
    m.mav.file_transfer_protocol_send(0, tgt, 1, _ftp(1, 0, 4, 17, 0, b"@PARAM/param.pck\0"))
    r = m.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=ANSWER_S)
    assert r is not None
    seq, op, req, _b, _o, data = _ftp_reply(r)
    assert (op, req) == (128, 4), "OpenFileRO of @PARAM/param.pck must be ACKed"
    file_size = struct.unpack("<I", data[:4])[0]
    blob = bytearray()
    m.mav.file_transfer_protocol_send(0, tgt, 1, _ftp(2, 0, 15, 239, 0))      # BurstReadFile
    t0 = time.monotonic()
    while len(blob) < file_size and time.monotonic() - t0 < 5:
        r = m.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=1)
        if r is None:
            m.mav.file_transfer_protocol_send(0, tgt, 1, _ftp(3, 0, 15, 239, len(blob)))
            continue
        _s, op, req, burst, off, data = _ftp_reply(r)
        if op == 128 and off == len(blob):
            blob += data
        elif op == 128 and off > len(blob):               # a gap: ask again from the hole
            m.mav.file_transfer_protocol_send(0, tgt, 1, _ftp(3, 0, 15, 239, len(blob)))
    m.mav.file_transfer_protocol_send(0, tgt, 1, _ftp(4, 0, 1))                  # Terminate
    from MAVProxy.modules.lib.param_ftp import ftp_param_decode
    pdata = ftp_param_decode(bytes(blob))
    assert pdata is not None and len(pdata.params) > 50
    names = {p[0].decode() if isinstance(p[0], bytes) else p[0] for p in pdata.params}
    for needed in ("SYSID_THISMAV", "WPNAV_SPEED", "RTL_ALT", "PILOT_TKOFF_ALT", "FS_GCS_ENABLE",
                   "BATT_CAPACITY", "FENCE_ENABLE", "ARMING_CHECK", "ANGLE_MAX"):
        assert needed in names
    # 5. mission, fence, rally
    for mtype in (0, 1, 2):
        m.mav.mission_request_list_send(tgt, 1, mtype)
        c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=ANSWER_S,
                         condition=f"MISSION_COUNT.mission_type=={mtype}")
        assert c is not None, f"MISSION_COUNT for type {mtype}"
        for seq in range(c.count):
            m.mav.mission_request_int_send(tgt, 1, seq, mtype)
            it = m.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=ANSWER_S)
            assert it is not None and it.seq == seq
        m.mav.mission_ack_send(tgt, 1, M.MAV_MISSION_ACCEPTED, mtype)
        if mtype == 0:
            assert c.count >= 1                          # home at seq 0 (ArduPilot)
    # 6. time, then the APM plugin's stream requests
    for _ in range(2):
        m.mav.system_time_send(int(time.time() * 1e6), 0)
    for stream in (1, 2, 3, 6, 10, 11, 12):
        m.mav.request_data_stream_send(tgt, 1, stream, 2, 1)
    request(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HOME_POSITION, 1e6,
            expect={M.MAV_RESULT_ACCEPTED})
    request(M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 1e6,
            expect={M.MAV_RESULT_ACCEPTED})
    g.last.clear()
    g.wait(lambda: all(k in g.last for k in ("HOME_POSITION", "EXTENDED_SYS_STATE",
                                            "BATTERY_STATUS", "SYS_STATUS", "GPS_RAW_INT",
                                            "GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD")),
           wall_s=3, what="QGC's telemetry")
    hb = g.heartbeat() or m.wait_heartbeat(timeout=2)
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
