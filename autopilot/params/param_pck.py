"""ArduPilot's packed parameter file `@PARAM/param.pck`, served over MAVLink FTP.

Format (ArduPilot libraries/AP_Filesystem/README.md; MAVProxy modules/lib/param_ftp.py decodes it):

    header   <HHH  magic (0x671b; 0x671c when defaults are included), num_params, total_params
    entry    u8 type | flags << 4      type 1 int8, 2 int16, 3 int32, 4 float; flags bit 0: a
                                       default follows the value (only with 0x671c, and only
                                       when the default differs from the value)
             u8 (name_len - 1) << 4 | common_len
                                       common_len: leading bytes shared with the previous name
                                       (0..15); name_len: bytes of name that follow (1..16)
             name suffix, value (little-endian, 1/2/4 bytes), [default]
    padding  zero bytes before an entry so that no entry crosses a `block_size` boundary (the
             FTP read size), so a re-fetched block can never split a value.

Values are taken once (`snapshot`), so every read of one open file sees the same bytes.
"""
from __future__ import annotations

import struct
from urllib.parse import parse_qs

MAGIC = 0x671B
MAGIC_DEFAULTS = 0x671C
MAX_BLOCK = 239                      # MAVLink FTP data bytes per packet

PCK_TYPES = {"int8": (1, "<b"), "int16": (2, "<h"), "int32": (3, "<i"), "float": (4, "<f")}
FLAG_HAS_DEFAULT = 1
PATH = "@PARAM/param.pck"


class PckRequest:
    """A parsed `@PARAM/param.pck[?withdefaults=1&start=N&count=M]` path (None if not ours)."""
    __slots__ = ("with_defaults", "start", "count")

    def __init__(self, with_defaults: bool = False, start: int = 0, count: int | None = None):
        self.with_defaults = with_defaults
        self.start = start
        self.count = count

    @classmethod
    def parse(cls, path: str) -> "PckRequest | None":
        base, _, query = path.partition("?")
        if base.lstrip("/") != PATH:
            return None
        q = parse_qs(query, keep_blank_values=True)

        def num(key, default):
            try:
                return max(0, int(q[key][-1]))
            except (KeyError, ValueError, IndexError):
                return default
        return cls(with_defaults=num("withdefaults", 0) != 0, start=num("start", 0),
                   count=num("count", None))


def snapshot(store, req: PckRequest | None = None) -> list[tuple[str, str, float, float]]:
    """(name, type, value, default) in index order, the subset `req` asks for."""
    req = req or PckRequest()
    names = store.names()
    end = len(names) if req.count is None else min(len(names), req.start + req.count)
    return [(n, store.meta(n).type, store.get(n), store.default(n)) for n in names[req.start:end]]


def _pack_value(fmt: str, v: float) -> bytes:
    if fmt == "<f":
        return struct.pack(fmt, float(v))
    return struct.pack(fmt, int(round(v)))


def build(entries, total: int, with_defaults: bool = False, block_size: int = MAX_BLOCK) -> bytes:
    """The packed file for `entries` (from `snapshot`), padded for reads of `block_size` bytes."""
    if not 1 <= block_size <= MAX_BLOCK:
        block_size = MAX_BLOCK
    out = bytearray(struct.pack("<HHH", MAGIC_DEFAULTS if with_defaults else MAGIC,
                                len(entries), total))
    last = b""
    for name, ptype, value, default in entries:
        code, fmt = PCK_TYPES[ptype]
        bname = name.encode("ascii")
        common = 0
        limit = min(15, len(bname) - 1, len(last))
        while common < limit and bname[common] == last[common]:
            common += 1
        suffix = bname[common:]
        body = _pack_value(fmt, value)
        flags = 0
        if with_defaults:
            dbytes = _pack_value(fmt, default)
            if dbytes != body:
                flags |= FLAG_HAS_DEFAULT
                body += dbytes
        entry = bytes((code | flags << 4, (len(suffix) - 1) << 4 | common)) + suffix + body
        room = block_size - len(out) % block_size
        if len(entry) > room:
            out += bytes(room)
        out += entry
        last = bname
    return bytes(out)


def decode(data: bytes):
    """Our own reader (for tests and tools): (magic, num, total, [(name, type_code, value,
    default or None)]). ValueError on a malformed file."""
    if len(data) < 6:
        raise ValueError("short file")
    magic, num, total = struct.unpack_from("<HHH", data)
    if magic not in (MAGIC, MAGIC_DEFAULTS):
        raise ValueError(f"bad magic 0x{magic:x}")
    fmts = {c: f for c, f in PCK_TYPES.values()}
    pos, last, out = 6, b"", []
    while pos < len(data):
        if data[pos] == 0:
            pos += 1
            continue
        if pos + 2 > len(data):
            raise ValueError("truncated entry")
        t, plen = data[pos], data[pos + 1]
        code, flags = t & 0x0F, t >> 4
        if code not in fmts:
            raise ValueError(f"bad type {code}")
        fmt = fmts[code]
        size = struct.calcsize(fmt)
        nlen, common = (plen >> 4) + 1, plen & 0x0F
        name = last[:common] + data[pos + 2:pos + 2 + nlen]
        p = pos + 2 + nlen
        value = struct.unpack_from(fmt, data, p)[0]
        p += size
        default = None
        if magic == MAGIC_DEFAULTS and flags & FLAG_HAS_DEFAULT:
            default = struct.unpack_from(fmt, data, p)[0]
            p += size
        if p > len(data):
            raise ValueError("truncated entry")
        out.append((name.decode("ascii"), code, value, default))
        last, pos = name, p
    if len(out) != num:
        raise ValueError(f"{len(out)} entries, header says {num}")
    return magic, num, total, out
