"""Minimal MAVLink FTP (FILE_TRANSFER_PROTOCOL) so QGC/MAVProxy fall back to PARAM_REQUEST_LIST.

OpenFileRO -> NAK FileNotFound at once (no files, in particular no @PARAM/param.pck);
TerminateSession / ResetSessions -> ACK; everything else -> NAK UnknownCommand.
Payload layout (en/services/ftp.md): seq u16, session u8, opcode u8, size u8, req_opcode u8,
burst_complete u8, padding u8, offset u32, data[239].
"""
from __future__ import annotations

import struct

from autopilot.mavlink.dialect import mavlink as M

_HDR = struct.Struct("<HBBBBBBI")
PAYLOAD_LEN = 251

OP_TERMINATE_SESSION = 1
OP_RESET_SESSIONS = 2
OP_OPEN_FILE_RO = 4
OP_ACK = 128
OP_NAK = 129

ERR_FAIL = 1
ERR_UNKNOWN_COMMAND = 7
ERR_FILE_NOT_FOUND = 10


def _payload(seq: int, session: int, opcode: int, req_opcode: int, data: bytes = b"") -> list:
    hdr = _HDR.pack(seq & 0xFFFF, session, opcode, len(data), req_opcode, 0, 0, 0)
    return list((hdr + data).ljust(PAYLOAD_LEN, b"\0"))


def reply_for(msg, sysid: int):
    """FILE_TRANSFER_PROTOCOL request -> reply message, or None if not for us / malformed."""
    if msg.target_system not in (0, sysid) or msg.target_component not in (0, 1):
        return None
    raw = bytes(msg.payload)
    if len(raw) < _HDR.size:
        raw = raw.ljust(_HDR.size, b"\0")
    seq, session, opcode, _size, _req, _burst, _pad, _off = _HDR.unpack_from(raw)
    if opcode in (OP_ACK, OP_NAK):           # a reply, not a request
        return None
    if opcode in (OP_TERMINATE_SESSION, OP_RESET_SESSIONS):
        body = _payload(seq + 1, session, OP_ACK, opcode)
    elif opcode == OP_OPEN_FILE_RO:
        body = _payload(seq + 1, session, OP_NAK, opcode, bytes((ERR_FILE_NOT_FOUND,)))
    else:
        body = _payload(seq + 1, session, OP_NAK, opcode, bytes((ERR_UNKNOWN_COMMAND,)))
    return M.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                    body)
