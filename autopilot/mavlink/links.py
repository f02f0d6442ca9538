"""Non-blocking MAVLink links opened from pymavlink-style URLs.

- `udpout:HOST:PORT` - we send to a listening station; replies to our source port are read.
- `udpin:HOST:PORT`  - we listen; telemetry goes to every peer heard in the last `PEER_TIMEOUT_S`.
- `tcpin:HOST:PORT`  - TCP server; any number of clients, reconnects welcome.

Sockets are ours (never pymavlink's mavutil, which blocks and mixes transport with vehicle
logic); pymavlink's generated `MAVLink` class does all framing: one encoder per link (its own
sequence numbers) and one robust parser per peer, so interleaved or broken datagrams from one
peer never corrupt another's stream. Nothing here raises on bad input or on a peer going away.
"""
from __future__ import annotations

import errno
import socket
import time
from typing import Callable

from autopilot.mavlink import signing
from autopilot.mavlink.dialect import mavlink

PEER_TIMEOUT_S = 30.0          # udpin: forget a peer silent for this long (wall clock)
MAX_PEERS = 16
MAX_DATAGRAMS_PER_POLL = 256   # bound the time one poll can take under a flood
TCP_MAX_BACKLOG_BYTES = 512 * 1024

_IGNORED_TYPES = frozenset(("BAD_DATA", "BAD_SIGNATURE"))


def parse_url(url: str) -> tuple[str, str, int]:
    """'udpin:0.0.0.0:14550' (also 'udpin://...', 'udp:' = udpin) -> (kind, host, port)."""
    kind, sep, rest = url.partition(":")
    if not sep:
        raise ValueError(f"bad MAVLink URL {url!r} (want udpin:/udpout:/tcpin:HOST:PORT)")
    kind = kind.strip().lower()
    kind = {"udp": "udpin"}.get(kind, kind)
    if kind not in ("udpin", "udpout", "tcpin"):
        raise ValueError(f"unsupported MAVLink link kind {kind!r} in {url!r}")
    rest = rest.lstrip("/")
    host, sep, port = rest.rpartition(":")
    if not sep:
        raise ValueError(f"bad MAVLink URL {url!r}: missing :PORT")
    try:
        p = int(port)
    except ValueError:
        raise ValueError(f"bad MAVLink URL {url!r}: port {port!r}") from None
    if not 0 <= p <= 65535:
        raise ValueError(f"bad MAVLink URL {url!r}: port out of range")
    return kind, (host or "0.0.0.0"), p


def _new_parser(sysid: int) -> "mavlink.MAVLink":
    p = mavlink.MAVLink(None, sysid, 1)
    p.robust_parsing = True
    return p


class Link:
    """One transport plus its MAVLink encoder. Subclasses implement `_recv` and `_write`."""

    kind = "?"

    def __init__(self, url: str, sysid: int, wall_clock: Callable[[], float] = time.monotonic):
        self.url = url
        self.sysid = sysid
        self.wall = wall_clock
        self.mav = mavlink.MAVLink(self, sysid, 1)    # encoder: `self.write` gets the bytes
        self.component_encoders: dict[int, "mavlink.MAVLink"] = {}   # other compids (send_as)
        self.rx_msgs = 0
        self.rx_bad = 0
        self.tx_msgs = 0
        self.tx_errors = 0
        self.last_gcs_heartbeat_wall: float | None = None
        self.streams = None            # a streams.LinkStreams, attached by GcsService
        self.signing_key: bytes | None = None
        # tap(raw_packet: bytes, outgoing: bool): sees every packet sent and every valid packet
        # received (e.g. autopilot.logs.TlogWriter.tap); must not raise
        self.tap: Callable[[bytes, bool], None] | None = None

    # -- signing (autopilot/mavlink/signing.py) ------------------------------------------------
    def set_signing(self, key: bytes | None, timestamp: int, link_id: int) -> None:
        """Sign outgoing and require signed incoming packets with `key` (None: off)."""
        self.signing_key = key
        self._signing = (key, timestamp, link_id)
        signing.configure_encoder(self.mav, key, timestamp, link_id)
        for enc in self.component_encoders.values():
            signing.configure_encoder(enc, key, timestamp, link_id)
        for parser in getattr(self, "_parsers", {}).values():
            signing.configure_parser(parser, key, timestamp)

    # -- sending ---------------------------------------------------------------------------
    def send(self, msg) -> bool:
        """Pack and send one message; False (never an exception) on any failure."""
        try:
            self.mav.send(msg)
            self.tx_msgs += 1
            return True
        except Exception:
            self.tx_errors += 1
            return False

    def send_as(self, compid: int, msg) -> bool:
        """send() from another component of this system (its own encoder: sequence numbers
        per component, signed like the link)."""
        enc = self.component_encoders.get(compid)
        if enc is None:
            enc = self.component_encoders[compid] = mavlink.MAVLink(self, self.sysid, compid)
            if self.signing_key is not None:
                key, ts, link_id = self._signing
                signing.configure_encoder(enc, key, max(ts, self.mav.signing.timestamp), link_id)
        try:
            enc.send(msg)
            self.tx_msgs += 1
            return True
        except Exception:
            self.tx_errors += 1
            return False

    def write(self, buf: bytes) -> None:      # called by pymavlink's MAVLink.send
        buf = bytes(buf)
        if self.tap is not None:
            self.tap(buf, True)
        self._write(buf)

    def _write(self, buf: bytes) -> None:
        raise NotImplementedError

    # -- receiving -------------------------------------------------------------------------
    def poll(self) -> list:
        """Every complete, CRC-valid message waiting on the link (never blocks)."""
        out: list = []
        try:
            self._recv(out)
        except Exception:
            self.rx_bad += 1
        return out

    def _recv(self, out: list) -> None:
        raise NotImplementedError

    def _parse(self, parser_holder: dict, key, data: bytes, out: list) -> None:
        parser = parser_holder.get(key)
        if parser is None:
            parser = parser_holder[key] = _new_parser(self.sysid)
            if self.signing_key is not None:
                signing.configure_parser(parser, self.signing_key, self.mav.signing.timestamp)
        try:
            msgs = parser.parse_buffer(data)
        except Exception:
            self.rx_bad += 1
            parser_holder[key] = p = _new_parser(self.sysid)
            if self.signing_key is not None:
                signing.configure_parser(p, self.signing_key, self.mav.signing.timestamp)
            return
        if not msgs:
            return
        for m in msgs:
            t = m.get_type()
            if t in _IGNORED_TYPES or t.startswith("UNKNOWN"):
                self.rx_bad += 1
                continue
            self.rx_msgs += 1
            if self.tap is not None:
                self.tap(m.get_msgbuf(), False)
            out.append(m)

    @property
    def has_peer(self) -> bool:
        return True

    def local_address(self) -> tuple[str, int]:
        raise NotImplementedError

    def close(self) -> None:
        pass

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.url}>"


class _UdpLink(Link):
    def __init__(self, url: str, sysid: int, wall_clock=time.monotonic):
        super().__init__(url, sysid, wall_clock)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
        try:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 1 << 20)
        except OSError:
            pass
        self.sock.setblocking(False)
        self._parsers: dict = {}

    def _recv(self, out: list) -> None:
        recvfrom = self.sock.recvfrom
        for _ in range(MAX_DATAGRAMS_PER_POLL):
            try:
                data, addr = recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:                      # e.g. ECONNREFUSED from an ICMP error
                continue
            self._heard(addr)
            self._parse(self._parsers, addr, data, out)

    def _heard(self, addr) -> None:
        pass

    def local_address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass


class UdpOutLink(_UdpLink):
    """We send to HOST:PORT (a listening station) and read whatever comes back."""

    kind = "udpout"

    def __init__(self, url: str, sysid: int, wall_clock=time.monotonic):
        super().__init__(url, sysid, wall_clock)
        _, host, port = parse_url(url)
        self.target = (host, port)
        # a station on this machine: answer only from loopback (nothing else can reach us)
        self.sock.bind(("127.0.0.1" if host.startswith("127.") or host == "localhost"
                        else "0.0.0.0", 0))

    def _write(self, buf: bytes) -> None:
        try:
            self.sock.sendto(buf, self.target)
        except OSError:
            self.tx_errors += 1


class UdpInLink(_UdpLink):
    """We listen on HOST:PORT and send to every peer heard recently."""

    kind = "udpin"

    def __init__(self, url: str, sysid: int, wall_clock=time.monotonic):
        super().__init__(url, sysid, wall_clock)
        _, host, port = parse_url(url)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind((host, port))
        self.peers: dict[tuple, float] = {}

    def _heard(self, addr) -> None:
        peers = self.peers
        if addr not in peers and len(peers) >= MAX_PEERS:
            oldest = min(peers, key=peers.get)
            del peers[oldest]
            self._parsers.pop(oldest, None)
        peers[addr] = self.wall()

    @property
    def has_peer(self) -> bool:
        return bool(self.peers)

    def _write(self, buf: bytes) -> None:
        if not self.peers:
            return
        now = self.wall()
        stale = None
        for addr, seen in self.peers.items():
            if now - seen > PEER_TIMEOUT_S:
                stale = stale or []
                stale.append(addr)
                continue
            try:
                self.sock.sendto(buf, addr)
            except OSError:
                self.tx_errors += 1
        if stale:
            for a in stale:
                self.peers.pop(a, None)
                self._parsers.pop(a, None)


class TcpInLink(Link):
    """TCP server: accepts any number of clients; each has its own parser and send backlog."""

    kind = "tcpin"

    def __init__(self, url: str, sysid: int, wall_clock=time.monotonic):
        super().__init__(url, sysid, wall_clock)
        _, host, port = parse_url(url)
        self.server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.server.bind((host, port))
        self.server.listen(8)
        self.server.setblocking(False)
        self.clients: dict[socket.socket, bytearray] = {}   # socket -> unsent bytes
        self._parsers: dict = {}

    @property
    def has_peer(self) -> bool:
        return bool(self.clients)

    def _accept(self) -> None:
        while True:
            try:
                sock, _addr = self.server.accept()
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                return
            sock.setblocking(False)
            try:
                sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            except OSError:
                pass
            self.clients[sock] = bytearray()

    def _drop(self, sock) -> None:
        self.clients.pop(sock, None)
        self._parsers.pop(sock, None)
        try:
            sock.close()
        except OSError:
            pass

    def _recv(self, out: list) -> None:
        self._accept()
        for sock in list(self.clients):
            backlog = self.clients.get(sock)
            if backlog:
                self._flush(sock, backlog)
            for _ in range(64):
                try:
                    data = sock.recv(65536)
                except (BlockingIOError, InterruptedError):
                    break
                except OSError:
                    self._drop(sock)
                    break
                if not data:                      # orderly close
                    self._drop(sock)
                    break
                self._parse(self._parsers, sock, data, out)

    def _flush(self, sock, backlog: bytearray) -> None:
        try:
            n = sock.send(backlog)
            del backlog[:n]
        except (BlockingIOError, InterruptedError):
            pass
        except OSError:
            self._drop(sock)

    def _write(self, buf: bytes) -> None:
        for sock, backlog in list(self.clients.items()):
            if backlog:
                if len(backlog) + len(buf) > TCP_MAX_BACKLOG_BYTES:
                    self.tx_errors += 1            # slow client: drop rather than stall
                    continue
                backlog += buf
                self._flush(sock, backlog)
                continue
            try:
                n = sock.send(buf)
            except (BlockingIOError, InterruptedError):
                n = 0
            except OSError as exc:
                if exc.errno not in (errno.EAGAIN, errno.EWOULDBLOCK):
                    self._drop(sock)
                    continue
                n = 0
            if n < len(buf):
                backlog += buf[n:]

    def local_address(self) -> tuple[str, int]:
        return self.server.getsockname()

    def close(self) -> None:
        for sock in list(self.clients):
            self._drop(sock)
        try:
            self.server.close()
        except OSError:
            pass


_KINDS = {"udpout": UdpOutLink, "udpin": UdpInLink, "tcpin": TcpInLink}


class LinkOpenError(OSError):
    """A link that cannot be opened; the message names the URL at fault."""


def resolve_host(url: str) -> None:
    """Raise LinkOpenError naming `url` if its host does not resolve (ValueError if malformed)."""
    _, host, port = parse_url(url)
    try:
        socket.getaddrinfo(host, port, socket.AF_INET)
    except OSError as exc:
        raise LinkOpenError(f"MAVLink link {url}: unknown host {host!r} "
                            f"({exc.strerror or exc})") from None


def open_link(url: str, sysid: int, wall_clock=time.monotonic) -> Link:
    kind, host, port = parse_url(url)
    resolve_host(url)
    try:
        return _KINDS[kind](url, sysid, wall_clock)
    except LinkOpenError:
        raise
    except OSError as exc:
        hint = ""
        if exc.errno == errno.EADDRINUSE:
            hint = " (another sitl or ground station uses it? try another port or --instance N)"
        elif exc.errno == errno.EADDRNOTAVAIL:
            hint = " (not an address of this machine: listen on 0.0.0.0 or 127.0.0.1)"
        raise LinkOpenError(f"MAVLink link {url}: cannot {'bind' if kind != 'udpout' else 'open'} "
                            f"{host}:{port}: {exc.strerror or exc}{hint}") from None


def open_links(urls: list[str], sysid: int, wall_clock=time.monotonic) -> list[Link]:
    """Open every URL; on any failure close the ones already open and re-raise."""
    links: list[Link] = []
    try:
        for u in urls:
            links.append(open_link(u, sysid, wall_clock))
    except Exception:
        for ln in links:
            ln.close()
        raise
    return links
