"""MAVLink 2 message signing, opt-in per link (SETUP_SIGNING), keys persisted in the state dir.

A ground station sends SETUP_SIGNING(secret_key = SHA-256(passphrase), initial_timestamp) on a
link (QGroundControl and MAVProxy derive the key that way; MAVSDK has no signing, so signing is
never on by default). From then on that link signs what it sends and drops every unsigned or
badly signed packet, and replays (a timestamp not above the last one of its stream, or a new
stream more than a minute behind); only RADIO_STATUS may come unsigned (as ArduPilot and QGC
allow). An all-zero key and timestamp turns signing off. pymavlink's MAVLink class does the
cryptography; this module only decides and stores.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from autopilot.params.store import atomic_write_text

EPOCH_2015 = 1420070400           # signing timestamps: 10 us units since 2015-01-01
UNSIGNED_OK = frozenset((109,))   # RADIO_STATUS


def now_timestamp(unix_now: float | None = None) -> int:
    t = time.time() if unix_now is None else unix_now
    return max(0, int((t - EPOCH_2015) * 100_000))


MAX_TIMESTAMP = (1 << 48) - 1      # the signature's timestamp field is 48 bits
MAX_AHEAD_S = 366 * 86400         # an initial timestamp further ahead of our clock is refused


def setup_problem(key: bytes, initial_timestamp: int, unix_now: float | None = None) -> str:
    """Why a SETUP_SIGNING (not the all-zero "off") is refused, or "" to accept it. An all-zero
    key with a timestamp is no key; a timestamp beyond 48 bits or a year ahead would make our
    own packets overflow or every honest packet look like a replay (locking the link)."""
    if not any(key):
        return "all-zero key refused (all-zero key and timestamp turn signing off)"
    if not 0 <= initial_timestamp <= MAX_TIMESTAMP:
        return f"timestamp out of range ({initial_timestamp})"
    if initial_timestamp > now_timestamp(unix_now) + MAX_AHEAD_S * 100_000:
        return "timestamp too far in the future"
    return ""


def allow_unsigned(_mav, msg_id: int) -> bool:
    return msg_id in UNSIGNED_OK


def configure_parser(parser, key: bytes | None, timestamp: int) -> None:
    """Make a per-peer parser verify signatures with `key` (None: accept unsigned again)."""
    s = parser.signing
    s.secret_key = key
    s.allow_unsigned_callback = allow_unsigned if key is not None else None
    s.timestamp = max(s.timestamp, timestamp)


def configure_encoder(mav, key: bytes | None, timestamp: int, link_id: int) -> None:
    s = mav.signing
    s.secret_key = key
    s.sign_outgoing = key is not None
    s.link_id = link_id & 0xFF
    s.timestamp = max(s.timestamp, timestamp)


def keep_timestamp_current(mav) -> None:
    """Outgoing timestamps must track real time, or a GCS joining later rejects the stream."""
    if mav.signing.sign_outgoing:
        mav.signing.timestamp = max(mav.signing.timestamp, now_timestamp())


class SigningStore:
    """Keys per link URL in `<state_dir>/signing.json` (hex), written atomically."""

    def __init__(self, state_dir: Path | None):
        self.path = Path(state_dir) / "signing.json" if state_dir else None
        self.keys: dict[str, str] = {}
        if self.path and self.path.exists():
            try:
                raw = json.loads(self.path.read_text())
                self.keys = {str(k): str(v) for k, v in raw.items()
                             if isinstance(v, str) and len(bytes.fromhex(v)) == 32}
            except (OSError, ValueError, AttributeError):
                self.keys = {}

    def get(self, url: str) -> bytes | None:
        v = self.keys.get(url)
        return bytes.fromhex(v) if v else None

    def set(self, url: str, key: bytes | None) -> None:
        if key is None:
            self.keys.pop(url, None)
        else:
            self.keys[url] = key.hex()
        if self.path:
            atomic_write_text(self.path, json.dumps(self.keys, indent=1))
