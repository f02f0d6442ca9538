"""Parameter protocol, FTP fallback, minimal mission protocol and a QGC-like connect."""
from __future__ import annotations

import struct
import time

from pymavlink import mavutil

from gcs_harness import SYSID, recv

M = mavutil.mavlink


def download_all(c, timeout=10.0):
    c.mav.param_request_list_send(SYSID, 1)
    got, counts = {}, set()
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
        if m is None:
            continue
        counts.add(m.param_count)
        got[m.param_index] = m
        if len(got) == m.param_count:
            break
    return got, counts


def test_full_param_download(client, harness):
    n = len(harness.params)
    t0 = time.monotonic()
    got, counts = download_all(client)
    dt = time.monotonic() - t0
    assert counts == {n}
    assert sorted(got) == list(range(n))
    for i, m in got.items():
        name = harness.params.name_at(i)
        assert m.param_id == name
        assert m.param_type == harness.params.meta(name).mav_type
        assert abs(m.param_value - harness.params.get(name)) <= 1e-6 * max(1, abs(m.param_value))
    assert dt < 2.0


def _a_float_param(store):
    for n in store.names():
        m = store.meta(n)
        if not m.is_int and m.max > m.min:
            return n, m


def test_param_set_out_of_range_answers_unchanged(client, harness):
    name, meta = _a_float_param(harness.params)
    before = harness.params.get(name)
    client.mav.param_set_send(SYSID, 1, name.encode(), meta.max + 1000.0, M.MAV_PARAM_TYPE_REAL32)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert pv is not None and abs(pv.param_value - before) < 1e-6
    st = recv(client, "STATUSTEXT", cond=lambda m: name in m.text)
    assert st is not None and "range" in st.text
    assert harness.params.get(name) == before


def test_param_set_then_read(client, harness):
    name, meta = _a_float_param(harness.params)
    new = (meta.min + meta.max) / 2.0
    client.mav.param_set_send(SYSID, 1, name.encode(), new, M.MAV_PARAM_TYPE_REAL32)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert abs(pv.param_value - new) < 1e-4 * max(1.0, abs(new))
    assert pv.param_index == harness.params.index_of(name)
    client.mav.param_request_read_send(SYSID, 1, name.encode(), -1)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert abs(pv.param_value - new) < 1e-4 * max(1.0, abs(new))
    client.mav.param_request_read_send(SYSID, 1, b"", harness.params.index_of(name))
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert pv is not None
    assert (tmp := harness.params._storage) is None or tmp.exists()


def test_param_int_type_and_unknown(client, harness):
    ints = [n for n in harness.params.names() if harness.params.meta(n).is_int]
    name = ints[0]
    client.mav.param_request_read_send(SYSID, 1, name.encode(), -1)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == name)
    assert pv.param_type == harness.params.meta(name).mav_type
    assert pv.param_value == harness.params.get(name)          # C-cast: plain float value
    client.mav.param_request_read_send(SYSID, 1, b"NO_SUCH_PARAM", -1)
    err = recv(client, "PARAM_ERROR")
    assert err is not None and err.error == M.MAV_PARAM_ERROR_DOES_NOT_EXIST


def ftp_request(opcode, seq=7, session=0, data=b""):
    hdr = struct.pack("<HBBBBBBI", seq, session, opcode, len(data), 0, 0, 0, 0)
    return list((hdr + data).ljust(251, b"\0"))


def ftp_reply(m):
    raw = bytes(m.payload)
    seq, session, opcode, size, req, burst, pad, off = struct.unpack_from("<HBBBBBBI", raw)
    return seq, opcode, req, raw[12:12 + size]


def test_ftp_open_file_not_found(client, harness):
    """Any path but @PARAM/param.pck: NAK FileNotFound at once (QGC/MAVProxy fall back)."""
    client.mav.file_transfer_protocol_send(0, SYSID, 1, ftp_request(4, data=b"@SYS/threads.txt\0"))
    m = recv(client, "FILE_TRANSFER_PROTOCOL")
    seq, op, req, data = ftp_reply(m)
    assert (seq, op, req, data) == (8, 129, 4, bytes([10]))
    assert (m.target_system, m.target_component) == (255, 190)
    client.mav.file_transfer_protocol_send(0, SYSID, 1, ftp_request(2, seq=9))
    assert ftp_reply(recv(client, "FILE_TRANSFER_PROTOCOL"))[1:3] == (128, 2)
    client.mav.file_transfer_protocol_send(0, SYSID, 1, ftp_request(5, seq=11))
    assert ftp_reply(recv(client, "FILE_TRANSFER_PROTOCOL"))[1:] == (129, 5, bytes([4]))  # InvalidSession


def test_mission_download_home_and_clear(client, harness):
    for mtype, expect in ((0, 1), (1, 0), (2, 0)):
        client.mav.mission_request_list_send(SYSID, 1, mtype)
        mc = recv(client, "MISSION_COUNT", cond=lambda m: m.mission_type == mtype)
        assert mc is not None and mc.count == expect
    client.mav.mission_request_int_send(SYSID, 1, 0, 0)
    item = recv(client, "MISSION_ITEM_INT")
    assert item.seq == 0 and item.command == M.MAV_CMD_NAV_WAYPOINT
    assert item.frame == M.MAV_FRAME_GLOBAL and item.x != 0
    client.mav.mission_request_send(SYSID, 1, 0, 0)                # legacy (pymavlink waypoints)
    assert recv(client, "MISSION_ITEM").seq == 0
    client.mav.mission_clear_all_send(SYSID, 1, 2)                 # clears are accepted now
    ack = recv(client, "MISSION_ACK")
    assert ack.type == M.MAV_MISSION_ACCEPTED and ack.mission_type == 2


def test_qgc_like_connect_sequence(client, harness):
    """Every request of QGC's InitialConnectStateMachine answered well within its timeouts."""
    t0 = time.monotonic()
    for mid, want in ((148, 0), (435, 0), (397, 3), (395, 3)):
        client.mav.command_long_send(SYSID, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, mid, 0, 0, 0, 0, 0, 0)
        ack = recv(client, "COMMAND_ACK", timeout=0.5,
                   cond=lambda m: m.command == M.MAV_CMD_REQUEST_MESSAGE)
        assert ack is not None and ack.result == want, mid
    client.mav.file_transfer_protocol_send(0, SYSID, 1, ftp_request(4, data=b"@PARAM/param.pck"))
    assert recv(client, "FILE_TRANSFER_PROTOCOL", timeout=0.5) is not None
    got, counts = download_all(client)
    assert len(got) == len(harness.params) and len(counts) == 1
    for mtype in (0, 1, 2):
        client.mav.mission_request_list_send(SYSID, 1, mtype)
        assert recv(client, "MISSION_COUNT", timeout=0.5,
                    cond=lambda m: m.mission_type == mtype) is not None
    client.mav.system_time_send(int(time.time() * 1e6), 0)
    assert time.monotonic() - t0 < 3.0
    time.sleep(0.05)
    assert harness.gcs.gcs_unix_time_us is not None


def test_timesync_and_ping(client, harness):
    client.mav.timesync_send(0, 123456789)
    ts = recv(client, "TIMESYNC", cond=lambda m: m.ts1 == 123456789)
    assert ts is not None and ts.tc1 > 0
    client.mav.ping_send(42, 17, 0, 0)
    p = recv(client, "PING")
    assert (p.time_usec, p.seq, p.target_system, p.target_component) == (42, 17, 255, 190)
