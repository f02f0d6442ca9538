"""Parameter protocol over loopback: list, read, set (accepted and rejected), C-cast, storage."""
from __future__ import annotations

import math
import time

from pymavlink import mavutil

from gcs_harness import SYSID, recv

M = mavutil.mavlink


def download(c, n_expected=None, timeout=10.0, silence=0.3):
    """PARAM_REQUEST_LIST, then PARAM_REQUEST_READ by index for what is missing (MAVProxy-like)."""
    c.mav.param_request_list_send(SYSID, 1)
    got, counts = {}, set()
    deadline = time.monotonic() + timeout
    last_rx = time.monotonic()
    requested_list = time.monotonic()
    while time.monotonic() < deadline:
        m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.05)
        now = time.monotonic()
        if m is not None:
            last_rx = now
            if m.param_index != 65535:
                counts.add(m.param_count)
                got[m.param_index] = m
            if len(got) == m.param_count:
                break
            continue
        if not got and now - requested_list > 1.0:
            c.mav.param_request_list_send(SYSID, 1)
            requested_list = now
        elif got and now - last_rx > silence:
            n = next(iter(counts))
            missing = [i for i in range(n) if i not in got][:10]
            for i in missing:
                c.mav.param_request_read_send(SYSID, 1, b"", i)
            last_rx = now
    return got, counts


def _set(c, name, value, ptype=M.MAV_PARAM_TYPE_REAL32):
    c.mav.param_set_send(SYSID, 1, name.encode(), value, ptype)
    return recv(c, "PARAM_VALUE", cond=lambda m: m.param_id == name)


def test_full_download_has_stable_indices_and_count(client, harness):
    p = harness.params
    first, counts1 = download(client)
    second, counts2 = download(client)
    assert counts1 == counts2 == {len(p)}
    assert sorted(first) == list(range(len(p)))
    for i in range(len(p)):
        assert first[i].param_id == second[i].param_id == p.name_at(i)
        assert first[i].param_type == p.meta(p.name_at(i)).mav_type
    assert [p.name_at(i) for i in range(len(p))] == sorted(p.names())


def test_ardupilot_names_present(client, harness):
    for name in ("SYSID_THISMAV", "WPNAV_SPEED", "RTL_ALT", "PILOT_TKOFF_ALT", "FS_GCS_ENABLE",
                 "FS_GCS_TIMEOUT", "BATT_FS_LOW_ACT", "BATT_FS_CRT_ACT", "BATT_LOW_MAH",
                 "FENCE_ENABLE", "FENCE_TYPE", "FENCE_ACTION", "FENCE_ALT_MAX", "FENCE_RADIUS",
                 "ARMING_CHECK", "ATC_RATE_Y_MAX", "STAT_FLTTIME", "COMPASS_OFS_X"):
        client.mav.param_request_read_send(SYSID, 1, name.encode(), -1)
        pv = recv(client, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n)
        assert pv is not None, name
    for name in ("COMPASS_OFS_X", "INS_ACCOFFS_X", "INS_GYROFFS_Z"):
        assert harness.params.get(name) != 0


def test_read_by_name_and_index(client, harness):
    p = harness.params
    for name in ("ANGLE_MAX", "WPNAV_SPEED", p.name_at(0), p.name_at(len(p) - 1)):
        client.mav.param_request_read_send(SYSID, 1, name.encode(), -1)
        by_name = recv(client, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n)
        client.mav.param_request_read_send(SYSID, 1, b"", p.index_of(name))
        by_index = recv(client, "PARAM_VALUE", cond=lambda m, n=name: m.param_id == n)
        assert by_name.param_index == by_index.param_index == p.index_of(name)
        assert by_name.param_count == len(p) and by_name.param_value == by_index.param_value
    client.mav.param_request_read_send(SYSID, 1, b"", len(p) + 5)
    err = recv(client, "PARAM_ERROR")
    assert err is not None and err.error == M.MAV_PARAM_ERROR_DOES_NOT_EXIST


def test_rejected_sets_leave_the_value_and_say_why(client, harness):
    p = harness.params
    cases = [("WPNAV_SPEED", math.nan, M.MAV_PARAM_TYPE_REAL32, "finite"),
             ("WPNAV_SPEED", math.inf, M.MAV_PARAM_TYPE_REAL32, "finite"),
             ("WPNAV_SPEED", 1e6, M.MAV_PARAM_TYPE_REAL32, "range"),
             ("ANGLE_MAX", 4500.5, M.MAV_PARAM_TYPE_INT16, "integer"),
             ("FENCE_TYPE", 1.25, M.MAV_PARAM_TYPE_INT8, "integer"),
             ("ANGLE_MAX", 100.0, M.MAV_PARAM_TYPE_INT16, "range"),
             ("ARMING_CHECK", -1.0, M.MAV_PARAM_TYPE_INT32, "range")]
    for name, value, ptype, why in cases:
        before = p.get(name)
        pv = _set(client, name, value, ptype)
        assert pv is not None, (name, value)
        assert pv.param_value == before and pv.param_index == p.index_of(name)
        st = recv(client, "STATUSTEXT", cond=lambda m, n=name: n in m.text)
        assert st is not None and why in st.text, (name, value, st and st.text)
        assert p.get(name) == before
    # a bytewise-encoded int (PX4 style) is a denormal float: rejected, not stored as garbage
    import struct
    bytewise = struct.unpack("<f", struct.pack("<i", 4500))[0]
    assert _set(client, "ANGLE_MAX", bytewise, M.MAV_PARAM_TYPE_INT16).param_value == 3000
    client.mav.param_set_send(SYSID, 1, b"NO_SUCH_PARAM", 1.0, M.MAV_PARAM_TYPE_REAL32)
    err = recv(client, "PARAM_ERROR")
    assert err is not None and err.error == M.MAV_PARAM_ERROR_DOES_NOT_EXIST
    st = recv(client, "STATUSTEXT", cond=lambda m: "NO_SUCH_PARAM" in m.text)
    assert st is not None and "unknown" in st.text


def test_int_params_use_c_cast_encoding(client, harness):
    p = harness.params
    for name, value, ptype in (("ANGLE_MAX", 4500, M.MAV_PARAM_TYPE_INT16),
                               ("FENCE_TYPE", 5, M.MAV_PARAM_TYPE_INT8),
                               ("RTL_LOIT_TIME", 12345, M.MAV_PARAM_TYPE_INT32),
                               ("FENCE_ENABLE", 1, M.MAV_PARAM_TYPE_REAL32)):   # type ignored
        pv = _set(client, name, float(value), ptype)
        assert pv.param_value == float(value)                        # C-cast: the plain number
        assert pv.param_type == p.meta(name).mav_type
        assert p.get(name) == value


def test_set_is_persisted_and_broadcast_to_other_listed_links(tmp_path):
    from gcs_harness import Harness, connect
    h = Harness(["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"], tmp_path)
    try:
        a, b = connect(h.port(0)), connect(h.port(1))
        for c in (a, b):
            c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            assert c.wait_heartbeat(timeout=3)
        got, _ = download(b)
        assert len(got) == len(h.params)
        pv = _set(a, "WPNAV_SPEED", 777.0)
        assert pv.param_value == 777.0
        other = recv(b, "PARAM_VALUE", cond=lambda m: m.param_id == "WPNAV_SPEED")
        assert other is not None and other.param_value == 777.0
        assert "WPNAV_SPEED 777.0" in (tmp_path / "params.parm").read_text()
    finally:
        h.stop()


def _storage(c, p1):
    c.mav.command_long_send(SYSID, 1, M.MAV_CMD_PREFLIGHT_STORAGE, 0, p1, -1, 0, 0, 0, 0, 0)
    return recv(c, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_PREFLIGHT_STORAGE)


def test_preflight_storage_write_read_reset(client, harness, tmp_path):
    p = harness.params
    path = tmp_path / "params.parm"
    assert _set(client, "WPNAV_SPEED", 900.0).param_value == 900.0
    assert _storage(client, 1).result == M.MAV_RESULT_ACCEPTED
    assert "WPNAV_SPEED 900.0" in path.read_text()
    # read (p1 = 0): the file is the truth again
    path.write_text("WPNAV_SPEED 650\nRTL_ALT 3000\n")
    assert _storage(client, 0).result == M.MAV_RESULT_ACCEPTED
    assert p.get("WPNAV_SPEED") == 650.0 and p.get("RTL_ALT") == 3000.0
    # reset (p1 = 2): defaults, saved, and the SYSID kept
    p.set("SYSID_THISMAV", 7, persist=False)
    assert _storage(client, 2).result == M.MAV_RESULT_ACCEPTED
    assert p.get("WPNAV_SPEED") == p.default("WPNAV_SPEED") and p.get("RTL_ALT") == p.default("RTL_ALT")
    assert p.get("SYSID_THISMAV") == 7
    assert "WPNAV_SPEED" not in path.read_text()
    client.mav.param_request_read_send(SYSID, 1, b"WPNAV_SPEED", -1)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == "WPNAV_SPEED")
    assert pv.param_value == p.default("WPNAV_SPEED")
    assert _storage(client, 3).result == M.MAV_RESULT_UNSUPPORTED
    assert _storage(client, math.nan).result == M.MAV_RESULT_ACCEPTED      # nothing to do


def test_preflight_storage_fails_without_storage(tmp_path):
    from gcs_harness import Harness, connect
    from autopilot.params.store import ParamStore, load_schema
    h = Harness(["udpin:127.0.0.1:0"], tmp_path, params=ParamStore(load_schema()))
    try:
        c = connect(h.port())
        c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert c.wait_heartbeat(timeout=3)
        ack = _storage(c, 1)
        assert ack.result == M.MAV_RESULT_FAILED
        st = recv(c, "STATUSTEXT", cond=lambda m: "storage" in m.text)
        assert st is not None
        assert _storage(c, 2).result == M.MAV_RESULT_ACCEPTED         # reset works in memory
    finally:
        h.stop()
