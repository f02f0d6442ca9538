"""MAVLink FTP (FILE_TRANSFER_PROTOCOL) server for ArduPilot's `@PARAM/param.pck`.

QGroundControl and MAVProxy try FTP first when they talk to ArduPilot; serving the packed
parameter file makes a full download a handful of packets (en/services/ftp.md, ArduPilot
AP_Filesystem README, MAVProxy mavproxy_ftp.py / lib/param_ftp.py were read for the behaviour).

- OpenFileRO "@PARAM/param.pck" (optionally "?withdefaults=1", "&start=N&count=M"): takes a
  snapshot of the values, ACK with session = the request's session (ArduPilot and MAVProxy keep
  the client's id; QGC reads it from the ACK) and size 4, data = file length. Any other path:
  NAK FileNotFound at once (QGC then falls back to PARAM_REQUEST_LIST immediately).
- ReadFile: `size` bytes at `offset` (0 means 239); BurstReadFile: the whole rest of the file
  from `offset` in successive ACKs of `size` bytes, `burst_complete` on the last; at or past
  the end: NAK EOF. The first read fixes the block size the file is padded for (entries never
  cross a block boundary); the bytes never change while the session is open.
- OpenFileRO repeated on an open session before any read (a retry after a lost ACK) keeps the
  snapshot; after reads it starts afresh.
- TerminateSession / ResetSessions: ACK (ResetSessions closes this client's sessions only, so two
  ground stations do not break each other). ListDirectory "@PARAM": the one file.
- Every other opcode: NAK UnknownCommand. A request repeating the previous one's seq and opcode
  gets the previous replies again (the spec's "lost response" rule).

Payload layout: seq u16, session u8, opcode u8, size u8, req_opcode u8, burst_complete u8,
padding u8, offset u32, data[239]. Reply seq = request seq + 1 (+1 per further burst packet).
"""
from __future__ import annotations

import struct
import time

from autopilot.mavlink.dialect import mavlink as M
from autopilot.params import param_pck

_HDR = struct.Struct("<HBBBBBBI")
PAYLOAD_LEN = 251
MAX_DATA = PAYLOAD_LEN - _HDR.size          # 239

OP_NONE = 0
OP_TERMINATE_SESSION = 1
OP_RESET_SESSIONS = 2
OP_LIST_DIRECTORY = 3
OP_OPEN_FILE_RO = 4
OP_READ_FILE = 5
OP_CALC_FILE_CRC32 = 14
OP_BURST_READ_FILE = 15
OP_ACK = 128
OP_NAK = 129

ERR_FAIL = 1
ERR_INVALID_SESSION = 4
ERR_NO_SESSIONS = 5
ERR_EOF = 6
ERR_UNKNOWN_COMMAND = 7
ERR_FILE_NOT_FOUND = 10

MAX_SESSIONS = 8                             # over all clients; the least recently used goes
REOPEN_RETRY_S = 3.0                         # an OpenFileRO repeated this soon is a retry


def _payload(seq: int, session: int, opcode: int, req_opcode: int, data: bytes = b"",
             offset: int = 0, burst_complete: int = 0) -> list:
    hdr = _HDR.pack(seq & 0xFFFF, session & 0xFF, opcode, len(data), req_opcode,
                    burst_complete, 0, offset & 0xFFFFFFFF)
    return list((hdr + data).ljust(PAYLOAD_LEN, b"\0"))


def _msg(req, body):
    return M.MAVLink_file_transfer_protocol_message(0, req.get_srcSystem(), req.get_srcComponent(),
                                                    body)


def _for_us(msg, sysid: int) -> bool:
    return msg.target_system in (0, sysid) and msg.target_component in (0, 1)


def _parse(msg):
    raw = bytes(msg.payload)
    if len(raw) < _HDR.size:
        raw = raw.ljust(_HDR.size, b"\0")
    seq, session, opcode, size, _req, _burst, _pad, offset = _HDR.unpack_from(raw)
    data = raw[_HDR.size:_HDR.size + min(size, MAX_DATA)]
    return seq, session, opcode, size, offset, data


def _path(data: bytes) -> str:
    return data.split(b"\0", 1)[0].decode("utf-8", errors="replace").strip()


class _Session:
    __slots__ = ("path", "req", "entries", "total", "block", "data", "read", "last_use", "opened")

    def __init__(self, path: str, req: param_pck.PckRequest, store, now: float):
        self.path = path
        self.req = req
        self.entries = param_pck.snapshot(store, req)
        self.total = len(store)
        self.block = MAX_DATA
        self.data = param_pck.build(self.entries, self.total, req.with_defaults, self.block)
        self.read = False
        self.last_use = now
        self.opened = now

    def fix_block(self, size: int) -> None:
        """The first read decides the block size the file is padded for."""
        if self.read:
            return
        self.read = True
        block = size if 0 < size <= MAX_DATA else MAX_DATA
        if block != self.block:
            self.block = block
            self.data = param_pck.build(self.entries, self.total, self.req.with_defaults, block)


class FtpServer:
    """One per vehicle; `handle(link, msg)` returns the reply messages for one request."""

    def __init__(self, store, sysid: int, clock=time.monotonic, max_sessions: int = MAX_SESSIONS):
        self.store = store
        self.sysid = int(sysid)
        self.clock = clock
        self.max_sessions = max_sessions
        self._sessions: dict[tuple, _Session] = {}
        self._last: dict[tuple, tuple] = {}       # client -> (seq, opcode, replies)
        self.requests = 0

    def handle(self, link, msg) -> list:
        if not _for_us(msg, self.sysid):
            return []
        seq, session, opcode, size, offset, data = _parse(msg)
        if opcode in (OP_ACK, OP_NAK):
            return []
        self.requests += 1
        client = (id(link), msg.get_srcSystem(), msg.get_srcComponent())
        prev = self._last.get(client)
        if prev is not None and prev[0] == seq and prev[1] == opcode:
            return list(prev[2])                   # our reply was lost: the same again
        bodies = self._dispatch(client, seq, session, opcode, size, offset, data)
        replies = [_msg(msg, b) for b in bodies]
        self._last[client] = (seq, opcode, replies)
        if len(self._last) > 64:
            self._last.pop(next(iter(self._last)))
        return replies

    # -- opcodes -------------------------------------------------------------------------------
    def _dispatch(self, client, seq, session, opcode, size, offset, data) -> list:
        ack = lambda d=b"", **kw: _payload(seq + 1, session, OP_ACK, opcode, d, **kw)  # noqa: E731
        nak = lambda err, **kw: _payload(seq + 1, session, OP_NAK, opcode,  # noqa: E731
                                         bytes((err,)), **kw)
        now = self.clock()
        key = client + (session,)
        if opcode == OP_NONE:
            return [ack()]
        if opcode == OP_TERMINATE_SESSION:
            self._sessions.pop(key, None)
            return [ack()]
        if opcode == OP_RESET_SESSIONS:
            for k in [k for k in self._sessions if k[:3] == client]:
                del self._sessions[k]
            return [ack()]
        if opcode == OP_OPEN_FILE_RO:
            path = _path(data)
            req = param_pck.PckRequest.parse(path)
            if req is None:
                return [nak(ERR_FILE_NOT_FOUND)]
            s = self._sessions.get(key)
            # a retried open (same path, nothing read yet, moments ago) keeps its snapshot;
            # anything else is a new download and sees the current values
            if s is None or s.path != path or s.read or now - s.opened > REOPEN_RETRY_S:
                if key not in self._sessions:
                    self._make_room(now)
                s = self._sessions[key] = _Session(path, req, self.store, now)
            s.last_use = now
            return [ack(struct.pack("<I", len(s.data)))]
        if opcode == OP_LIST_DIRECTORY:
            path = _path(data).rstrip("/")
            if path != "@PARAM":
                return [nak(ERR_FILE_NOT_FOUND)]
            if offset > 0:
                return [nak(ERR_EOF)]
            size_now = len(param_pck.build(param_pck.snapshot(self.store), len(self.store)))
            return [ack(f"F{param_pck.PATH.split('/')[-1]}\t{size_now}\0".encode())]
        if opcode in (OP_READ_FILE, OP_BURST_READ_FILE):
            s = self._sessions.get(key)
            if s is None:
                return [nak(ERR_INVALID_SESSION)]
            s.last_use = now
            s.fix_block(size)
            chunk = size if 0 < size <= MAX_DATA else MAX_DATA
            n = len(s.data)
            if offset >= n:
                return [nak(ERR_EOF, offset=offset,
                            burst_complete=int(opcode == OP_BURST_READ_FILE))]
            if opcode == OP_READ_FILE:
                return [ack(s.data[offset:offset + chunk], offset=offset)]
            out = []
            pos = offset
            while pos < n:
                part = s.data[pos:pos + chunk]
                last = pos + len(part) >= n
                out.append(_payload(seq + 1 + len(out), session, OP_ACK, opcode, part,
                                    offset=pos, burst_complete=int(last)))
                pos += len(part)
            return out
        return [nak(ERR_UNKNOWN_COMMAND)]

    def _make_room(self, now: float) -> None:
        while len(self._sessions) >= self.max_sessions:
            oldest = min(self._sessions, key=lambda k: self._sessions[k].last_use)
            del self._sessions[oldest]

    @property
    def open_sessions(self) -> int:
        return len(self._sessions)
