"""UDP lockstep server: one servo packet in, one JSON state line out (sitl.jsonlink contract).

Frame rules: a frame_count above the last one is stepped (gaps allowed); a duplicate is answered
with the cached reply without stepping; an older one is refused and counted, unless it is 0 or
arrives after more than `restart_silence_s` of silence: that is an autopilot restart, accepted,
and physics continues without a reset. Malformed packets are counted and ignored. The physics
clock advances only when a frame is stepped, never on a timeout.

Peer rule: the first servo packet's sender is the autopilot served. Servo packets from any other
address are ignored (counted in `stats["foreign"]`, logged once per `foreign_log_s` with the
sender's address: another autopilot or a second `sitl` aimed at this port), unless the served
peer has been silent for more than `restart_silence_s`: then the new sender is an autopilot that
restarted on a new socket (a reboot re-executes the process) and becomes the peer.

Control datagrams (docs/faults.md) share the port: a datagram whose first byte is '{' (servo
packets start with a binary magic) is a JSON object `{"fault": SPEC}`; SPEC is applied to
`sim.faults` at the current sim time and answered `{"fault_ack": STATE}` (plus `"error"` and the
unchanged state when SPEC is invalid); `{"sim_params": {NAME: value}}` sets run-time SIM_*
parameters (simbridge.sim_params, docs/sim_params.md) and is answered `{"sim_params_ack": VALUES,
"changed": [names]}` (plus `"error"` when rejected whole). A control datagram never steps, never
advances the clock and leaves the frame state (last frame, cached reply, silence timer) alone;
undecodable ones are counted in `control_stats` and dropped without an answer.

Waiting: a blocking recv costs ~75 us of wake-up latency, so after each reply the socket is polled
non-blocking for `spin_s` before falling back to a blocking select with a timeout (which is also
how `stop()` is noticed). The poll window is kept only while it catches the next frame
(sitl.spin.AdaptiveSpin): paced to real time, or on a machine busier than its cores, it does not,
and the server blocks instead of burning a core.
"""
from __future__ import annotations

import logging
import select
import socket
import time

import orjson

from simbridge.faults import FaultError
from sitl.sim_params import SimParamError
from sitl.jsonlink import PacketError, encode_state, unpack_servo
from sitl.spin import AdaptiveSpin


_log = logging.getLogger(__name__)


def _fmt(addr) -> str:
    return f"{addr[0]}:{addr[1]}" if isinstance(addr, tuple) and len(addr) >= 2 else str(addr)


def log(msg: str) -> None:
    _log.info(msg)


class PhysicsServer:
    def __init__(self, sim, host: str = "127.0.0.1", port: int = 9002, spin_s: float = 300e-6,
                 restart_silence_s: float = 1.0, logger=log, on_state=None,
                 foreign_log_s: float = 5.0):
        self.sim, self.spin_s, self.restart_silence_s, self.log = sim, spin_s, restart_silence_s, logger
        self.foreign_log_s = foreign_log_s
        self.spin = AdaptiveSpin(spin_s)
        # on_state(state dict): called with each stepped frame's state after its reply is sent
        # (the live viewer); None costs one test per frame
        self.on_state = on_state
        self._state = None
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
        except OSError:
            self.sock.close()
            raise
        self.sock.setblocking(False)
        self.last_frame: int | None = None
        self.last_rx = 0.0
        self.cached: bytes | None = None
        self.busy_s = 0.0       # wall time spent handling frames (step + sensors + encoding)
        self.step_s = 0.0       # ... of which Simulator.step_frame (physics + sensors)
        self.encode_s = 0.0     # ... of which the JSON state line
        self.io_s = 0.0         # wall time in sendto of the replies
        self.peer = None        # address of the autopilot served (first servo packet's sender)
        self.stats = {"stepped": 0, "duplicates": 0, "refused": 0, "malformed": 0, "restarts": 0,
                      "foreign": 0}
        self.control_stats = {"applied": 0, "rejected": 0, "malformed": 0}
        self._stop = False
        self._malformed_logged = -1e9
        self._foreign_logged = -1e9

    @property
    def address(self) -> tuple[str, int]:
        return self.sock.getsockname()

    # -- frame rules (no I/O: testable directly) --------------------------------------------
    def handle(self, data: bytes, addr=None) -> bytes | None:
        """The reply to one datagram from `addr`, or None when it is dropped."""
        if data[:1] == b"{":
            return self.handle_control(data)
        try:
            pkt = unpack_servo(data)
        except PacketError as exc:
            self._malformed(exc)
            return None
        now = time.monotonic()
        if addr is not None and addr != self.peer:
            if self.peer is not None and now - self.last_rx <= self.restart_silence_s:
                self._foreign(addr, now)
                return None
            if self.peer is not None:
                self.log(f"autopilot now at {_fmt(addr)} (the one at {_fmt(self.peer)} has been "
                         f"silent {now - self.last_rx:.1f} s)")
            self.peer = addr
        fc, last = pkt.frame_count, self.last_frame
        if last is None:
            self.log(f"first frame {fc} at {pkt.frame_rate_hz} Hz ({len(pkt.pwm_us)} channels)")
        elif fc == last:
            self.stats["duplicates"] += 1
            self.last_rx = now
            return self.cached
        elif fc < last:
            if fc == 0 or now - self.last_rx > self.restart_silence_s:
                self.stats["restarts"] += 1
                self.log(f"autopilot restart: frame {fc} after {last}; physics continues "
                         f"at t={self.sim.time_s:.3f} s")
            else:
                self.stats["refused"] += 1
                return None
        t0 = time.perf_counter()
        state = self.sim.step_frame(pkt.pwm_us, pkt.frame_rate_hz)
        state["frame_count"] = fc
        if self.on_state is not None:
            self._state = state
        t1 = time.perf_counter()
        self.cached = encode_state(state)
        self.step_s += t1 - t0
        self.encode_s += time.perf_counter() - t1
        self.last_frame, self.last_rx = fc, now
        self.stats["stepped"] += 1
        return self.cached

    def handle_control(self, data: bytes) -> bytes | None:
        """A JSON control datagram: never steps, never touches the frame state."""
        try:
            obj = orjson.loads(data)
            if not isinstance(obj, dict) or not ("fault" in obj or "sim_params" in obj):
                raise ValueError('expected {"fault": {...}} or {"sim_params": {...}}')
        except ValueError as exc:           # orjson.JSONDecodeError is a ValueError
            n = self.control_stats["malformed"] = self.control_stats["malformed"] + 1
            now = time.monotonic()
            if now - self._malformed_logged > 5.0:
                self._malformed_logged = now
                self.log(f"ignoring malformed control datagram ({exc}); {n} so far")
            return None
        if "sim_params" in obj:
            return self._sim_params(obj["sim_params"])
        faults = getattr(self.sim, "faults", None)
        reply: dict = {}
        if faults is None:
            self.control_stats["rejected"] += 1
            reply["error"] = "this simulator has no fault injection"
            reply["fault_ack"] = {}
        else:
            try:
                faults.apply(obj["fault"], self.sim.time_s)
                self.control_stats["applied"] += 1
                self.log(f"fault at t={self.sim.time_s:.3f} s: {orjson.dumps(obj['fault']).decode()}"
                         f"; active: {', '.join(faults.active()) or 'none'}")
            except FaultError as exc:
                self.control_stats["rejected"] += 1
                reply["error"] = str(exc)
            except Exception as exc:            # a bug must not stop the physics
                self.control_stats["rejected"] += 1
                reply["error"] = f"internal error: {exc!r}"[:200]
            state = faults.to_dict()
            state["time_s"] = self.sim.time_s
            reply["fault_ack"] = state
        return b"\n" + orjson.dumps(reply) + b"\n"

    def _sim_params(self, updates) -> bytes:
        sp = getattr(self.sim, "sim_params", None)
        reply: dict = {}
        if sp is None:
            self.control_stats["rejected"] += 1
            return b"\n" + orjson.dumps({"sim_params_ack": {},
                                         "error": "this simulator has no SIM_ parameters"}) + b"\n"
        try:
            changed = sp.apply(updates)
            self.control_stats["applied"] += 1
            reply["changed"] = sorted(changed)
            if changed:
                self.log(f"SIM_ parameters at t={self.sim.time_s:.3f} s: "
                         + ", ".join(f"{k}={v:g}" for k, v in sorted(changed.items())))
        except SimParamError as exc:
            self.control_stats["rejected"] += 1
            reply["error"] = str(exc)
        except Exception as exc:                # a bug must not stop the physics
            self.control_stats["rejected"] += 1
            reply["error"] = f"internal error: {exc!r}"[:200]
        reply["sim_params_ack"] = sp.to_dict()
        return b"\n" + orjson.dumps(reply) + b"\n"

    def _foreign(self, addr, now: float) -> None:
        n = self.stats["foreign"] = self.stats["foreign"] + 1
        if now - self._foreign_logged > self.foreign_log_s:
            self._foreign_logged = now
            self.log(f"ignoring servo packets from {_fmt(addr)}: serving the autopilot at "
                     f"{_fmt(self.peer)} ({n} ignored so far; another autopilot or a second sitl "
                     f"sending to this port? give it its own --instance)")

    def _malformed(self, exc: Exception) -> None:
        self.stats["malformed"] += 1
        now = time.monotonic()
        if now - self._malformed_logged > 5.0:
            self._malformed_logged = now
            self.log(f"ignoring malformed packet ({exc}); {self.stats['malformed']} so far")

    # -- transport ---------------------------------------------------------------------------
    def _recv(self):
        try:
            return self.sock.recvfrom(4096)
        except (BlockingIOError, InterruptedError):
            return None
        except OSError:          # e.g. ICMP port unreachable from a vanished peer
            return None

    def serve_forever(self, poll_timeout_s: float = 0.2) -> None:
        clock, spin, sock = time.perf_counter, self.spin, self.sock
        waiting = False          # a blocking select was needed since the last reply
        while not self._stop:
            got = self._recv()
            if got is None:
                deadline = clock() + spin.budget()
                while got is None and clock() < deadline:
                    got = self._recv()
                if got is None:
                    waiting = True
                    select.select([sock], [], [], poll_timeout_s)
                    continue
            data, addr = got
            spin.note(not waiting)
            waiting = False
            t0 = clock()
            reply = self.handle(data, addr)
            t1 = clock()
            self.busy_s += t1 - t0
            if reply is not None:
                try:
                    sock.sendto(reply, addr)
                except OSError as exc:
                    self.log(f"send to {addr} failed: {exc}")
                self.io_s += clock() - t1
            if self._state is not None:
                state, self._state = self._state, None
                self.on_state(state)

    def stop(self) -> None:
        """Ask serve_forever to return (within its poll timeout); safe from a signal handler."""
        self._stop = True

    def close(self) -> None:
        self.sock.close()
