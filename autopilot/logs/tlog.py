"""MAVProxy-compatible telemetry log (.tlog): every MAVLink packet, sent and received.

Format (what MAVProxy writes and pymavlink's `mavutil.mavlink_connection("x.tlog")`,
mavlogdump.py and MAVExplorer read): for each packet, an 8-byte big-endian unsigned integer of
microseconds since the Unix epoch (wall clock), then the raw packet bytes (MAVLink 1 or 2 frame,
signature included when signed). No header, no direction flag: both directions are interleaved
in the order they happened.

Writes are buffered and flushed about once a second; any OS error disables the log with a
warning - nothing here ever raises into the caller.
"""
from __future__ import annotations

import struct
import time
from pathlib import Path

from autopilot.logs.writer import FLUSH_EVERY_S, SafeWriter

_TS = struct.Struct(">Q")


class TlogWriter(SafeWriter):
    """`tap(buf, outgoing)` is the hook the MAVLink links call for every raw packet."""
    label = "tlog"

    def __init__(self, path, clock=time.time, buffer_bytes: int = 256 * 1024):
        self.path = Path(path)
        self.clock = clock
        self.packets = 0
        self._last_flush = 0.0
        self._open(self.path, buffer_bytes)

    def tap(self, buf, outgoing: bool = True) -> None:
        """Log one raw MAVLink packet (bytes-like). Never raises."""
        f = self._f
        if f is None:
            return
        try:
            now = self.clock()
            f.write(_TS.pack(int(now * 1e6)))
            f.write(buf)
            self.packets += 1
            if now - self._last_flush >= FLUSH_EVERY_S:
                self._last_flush = now
                f.flush()
        except Exception as exc:          # disk full, closed file, bad buffer: stop logging
            self._disable(f"tlog disabled after write error: {exc}")

    write_packet = tap


def read_tlog(path):
    """Yield (unix_time_s, message) for every packet, via pymavlink (the reference reader)."""
    from pymavlink import mavutil
    m = mavutil.mavlink_connection(str(path), robust_parsing=True)
    try:
        while True:
            msg = m.recv_msg()
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                continue
            yield msg._timestamp, msg
    finally:
        m.close()
