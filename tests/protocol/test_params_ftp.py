"""MAVLink FTP @PARAM/param.pck: open, burst and plain reads, decoded with MAVProxy's decoder."""
from __future__ import annotations

import struct
import time

import pytest
from pymavlink import mavutil

from gcs_harness import SYSID, recv

M = mavutil.mavlink
param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")

OPEN, READ, BURST, TERMINATE, RESET, LIST = 4, 5, 15, 1, 2, 3
ACK, NAK = 128, 129


def send(c, opcode, seq, session=0, size=None, offset=0, data=b""):
    size = len(data) if size is None else size
    hdr = struct.pack("<HBBBBBBI", seq, session, opcode, size, 0, 0, 0, offset)
    c.mav.file_transfer_protocol_send(0, SYSID, 1, list((hdr + data).ljust(251, b"\0")))


def parse(m):
    raw = bytes(m.payload)
    seq, session, op, size, req, burst, _pad, off = struct.unpack_from("<HBBBBBBI", raw)
    return dict(seq=seq, session=session, op=op, size=size, req=req, burst=burst, offset=off,
                data=raw[12:12 + size])


def reply(c, req, timeout=1.0):
    m = recv(c, "FILE_TRANSFER_PROTOCOL", timeout=timeout, cond=lambda m: parse(m)["req"] == req)
    return None if m is None else parse(m)


def open_pck(c, path=b"@PARAM/param.pck", session=3, seq=1):
    send(c, OPEN, seq, session, data=path + b"\0")
    r = reply(c, OPEN)
    assert r is not None and r["op"] == ACK and r["session"] == session and r["size"] == 4, r
    return struct.unpack("<I", r["data"])[0]


def burst(c, session=3, seq=2, size=0, offset=0):
    send(c, BURST, seq, session, size=size, offset=offset)
    parts = {}
    while True:
        r = reply(c, BURST)
        assert r is not None, "burst stalled"
        if r["op"] == NAK:
            return parts, r
        parts[r["offset"]] = r["data"]
        if r["burst"]:
            return parts, r


def _check_matches_store(data, store, with_defaults=False):
    pd = param_ftp.ftp_param_decode(data)
    assert pd is not None
    assert [n.decode() for n, _, _ in pd.params] == store.names()
    for (n, v, _t) in pd.params:
        want = store.get(n.decode())
        assert abs(v - want) <= 1e-6 * max(1.0, abs(want)), n
    if with_defaults:
        for (n, v, _t) in pd.defaults:
            assert abs(v - store.default(n.decode())) <= 1e-6 * max(1.0, abs(v)), n
    return pd


def test_burst_download_decodes_with_mavproxy(client, harness):
    harness.params.set("WPNAV_SPEED", 812.5)
    t0 = time.monotonic()
    n = open_pck(client)
    parts, last = burst(client)
    dt = time.monotonic() - t0
    data = b"".join(parts[k] for k in sorted(parts))
    assert len(data) == n and last["burst"] == 1 and last["op"] == ACK
    assert all(len(v) == 239 for k, v in sorted(parts.items())[:-1])
    _check_matches_store(data, harness.params)
    assert dt < 1.0
    # another burst past the end: NAK EOF
    parts, last = burst(client, seq=10, offset=n)
    assert not parts and last["op"] == NAK and last["data"] == bytes([6])
    send(client, TERMINATE, 11, 3)
    assert reply(client, TERMINATE)["op"] == ACK
    send(client, READ, 12, 3, size=10)
    r = reply(client, READ)
    assert r["op"] == NAK and r["data"] == bytes([4])          # session closed: InvalidSession


def test_with_defaults_and_small_blocks(client, harness):
    p = harness.params
    p.set("ANGLE_MAX", 4500)
    p.set("FENCE_ENABLE", 1)
    open_pck(client, b"@PARAM/param.pck?withdefaults=1", session=5)
    parts, last = burst(client, session=5, size=80)            # MAVProxy's burst size extension
    assert all(len(v) == 80 for k, v in sorted(parts.items())[:-1])
    data = b"".join(parts[k] for k in sorted(parts))
    assert struct.unpack_from("<H", data)[0] == 0x671C
    pd = _check_matches_store(data, p, with_defaults=True)
    d = {n.decode(): v for n, v, _ in pd.defaults}
    assert d["ANGLE_MAX"] == 3000 and d["FENCE_ENABLE"] == 0


def test_plain_reads_until_eof_and_retransmission(client, harness):
    n = open_pck(client, session=0)
    data, off, seq = b"", 0, 20
    while True:
        send(client, READ, seq, 0, size=100, offset=off)
        r = reply(client, READ)
        if r["op"] == NAK:
            assert r["data"] == bytes([6])
            break
        assert r["seq"] == seq + 1 and r["offset"] == off
        data += r["data"]
        off += r["size"]
        seq += 1
    _check_matches_store(data, harness.params)
    # a request repeated with the same seq (our reply was lost) gets the same reply
    send(client, READ, 99, 0, size=100, offset=100)
    r1 = reply(client, READ)
    send(client, READ, 99, 0, size=100, offset=100)
    r2 = reply(client, READ)
    assert r1 == r2 and r1["data"] == data[100:200]
    send(client, RESET, 100)
    assert reply(client, RESET)["op"] == ACK


def test_other_paths_and_opcodes_nak_quickly(client, harness):
    for path in (b"@SYS/threads.txt", b"/APM/LOGS/1.BIN", b"@MISSION/mission.dat", b""):
        t0 = time.monotonic()
        send(client, OPEN, 30, 1, data=path + b"\0")
        r = reply(client, OPEN)
        assert r["op"] == NAK and r["data"] == bytes([10]) and time.monotonic() - t0 < 0.5
    send(client, READ, 31, 9, size=10)                   # no such session
    assert reply(client, READ)["data"] == bytes([4])
    for opcode in (6, 7, 8, 9, 10, 11, 12, 13, 14, 200):
        send(client, opcode, 40 + opcode % 50, 1, data=b"x")
        r = reply(client, opcode)
        assert r["op"] == NAK and r["data"] == bytes([7]), opcode
    send(client, LIST, 60, 0, data=b"@PARAM\0")
    r = reply(client, LIST)
    assert r["op"] == ACK and r["data"].startswith(b"Fparam.pck\t")


def test_reopen_retry_is_idempotent(client, harness):
    n1 = open_pck(client, session=2, seq=70)
    harness.params.set("WPNAV_SPEED", 1234.0)
    n2 = open_pck(client, session=2, seq=71)              # a retried open: same snapshot
    parts, _ = burst(client, session=2, seq=72)
    data = b"".join(parts[k] for k in sorted(parts))
    assert n1 == n2 == len(data)
    pd = param_ftp.ftp_param_decode(data)
    assert dict((k.decode(), v) for k, v, _ in pd.params)["WPNAV_SPEED"] != 1234.0


def test_reopen_after_reading_sees_new_values(client, harness):
    open_pck(client, session=4, seq=80)
    burst(client, session=4, seq=81)
    harness.params.set("WPNAV_SPEED", 1500.0)
    open_pck(client, session=4, seq=82)                   # no Terminate: a new download
    parts, _ = burst(client, session=4, seq=83)
    pd = param_ftp.ftp_param_decode(b"".join(parts[k] for k in sorted(parts)))
    assert dict((k.decode(), v) for k, v, _ in pd.params)["WPNAV_SPEED"] == 1500.0
