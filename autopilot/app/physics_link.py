"""Client side of the lockstep physics link (ArduPilot JSON SITL contract, see sitl/jsonlink.py).

One `exchange()` sends actuator frame N and returns the state line that answers frame N. A reply
for another frame is refused. If nothing answers within `resend_s` of wall-clock time the *same*
frame is sent again (the physics side answers a duplicate from its cache without stepping), so a
wall-clock timeout never advances the simulated clock.

Waiting: a blocking recv costs ~75 us of kernel wake-up per frame; polling the non-blocking
socket for a short while first takes that to a few us when the physics answers quickly. The poll
window is kept only while it catches the answer (sitl.spin.AdaptiveSpin: on a machine busier
than its cores polling starves the physics process); `spin_s=0` never polls (paced runs).

Control: `send_control({"fault": {...}})` sends a JSON control datagram (docs/faults.md) to the
same physics address from the same socket; its `{"fault_ack": ...}` answer arrives among the state
replies, and `exchange()` skips it (keeping the newest in `last_fault_ack`).
"""
from __future__ import annotations

import select
import socket
import time

import orjson

from sitl.jsonlink import MAGIC_16, MAGIC_FLOAT16, PacketError, decode_state, pack_servo
from sitl.spin import AdaptiveSpin


class PhysicsLinkTimeout(RuntimeError):
    pass


class PhysicsLink:
    def __init__(self, host: str, port: int, frame_rate_hz: int, pwm16: bool = False,
                 spin_s: float = 0.0005, resend_s: float = 0.5):
        self.addr = (host, port)
        self.frame_rate_hz = int(frame_rate_hz)
        self.magic = MAGIC_16 if pwm16 else MAGIC_FLOAT16
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(("127.0.0.1" if host in ("127.0.0.1", "localhost") else "0.0.0.0", 0))
        self.sock.setblocking(False)
        self.spin_s = spin_s
        self.spin = AdaptiveSpin(spin_s)
        self.resend_s = resend_s
        self.frame_count = -1          # the first frame sent is 0: "a (re)started autopilot"
        self.refused = 0
        self.resends = 0
        self.last_raw = b""            # the datagram of the last accepted state (sensor log)
        self.last_fault_ack: dict | None = None    # newest {"fault_ack": ..., ["error": ...]}
        self.last_sim_params_ack: dict | None = None   # newest {"sim_params_ack": ..., ...}
        self.control_sent = 0
        self.control_errors = 0

    def exchange(self, pwm_us, on_wait=None, give_up_s: float | None = None,
                 overlap=None) -> dict:
        """Send the next frame and return its state reply (a dict).

        `on_wait()` is called about every `resend_s` while nothing answers (the autopilot keeps
        its ground-station links alive then); if it returns True the wait is abandoned.
        `overlap()` runs once right after the frame is sent, while the physics steps on the
        other core (the autopilot services its MAVLink links there: free time on 2 cores). `give_up_s`: raise PhysicsLinkTimeout after this
        much wall time without an answer (None: wait forever).
        """
        self.frame_count += 1
        pkt = pack_servo(self.frame_rate_hz, self.frame_count, pwm_us, self.magic)
        sock = self.sock
        sock.sendto(pkt, self.addr)
        if overlap is not None:
            overlap()
        t0 = time.perf_counter()
        spin = self.spin
        spin_end = t0 + spin.budget()
        blocked = False
        last_send = t0
        recv = sock.recv
        while True:
            try:
                data = recv(65536)
            except BlockingIOError:
                now = time.perf_counter()
                if now < spin_end:
                    continue
                blocked = True
                r, _, _ = select.select([sock], [], [], 0.05)
                if not r:
                    now = time.perf_counter()
                    if now - last_send >= self.resend_s:
                        sock.sendto(pkt, self.addr)     # same frame_count: no clock advance
                        self.resends += 1
                        last_send = now
                        if on_wait is not None and on_wait():
                            raise PhysicsLinkTimeout("stopped while waiting for physics")
                    if give_up_s is not None and now - t0 > give_up_s:
                        raise PhysicsLinkTimeout(
                            f"no answer from physics at {self.addr[0]}:{self.addr[1]} "
                            f"for {give_up_s:.0f} s")
                continue
            except ConnectionRefusedError:
                select.select([], [], [], 0.05)
                continue
            try:
                state = decode_state(data)
            except (PacketError, ValueError):
                self.refused += 1
                continue
            if "fault_ack" in state:       # answers to send_control, not state lines
                self.last_fault_ack = state
                continue
            if "sim_params_ack" in state:
                self.last_sim_params_ack = state
                continue
            fc = state.get("frame_count")
            if fc is not None and fc != self.frame_count:
                self.refused += 1          # stale answer to an earlier frame
                continue
            self.last_raw = data
            spin.note(not blocked)
            return state

    def send_control(self, obj: dict) -> None:
        """Send one JSON control datagram (e.g. {"fault": {"gps": {"mode": "lost"}}}).

        Fire and forget: never blocks, never touches the frame count; the physics applies it
        before the next frame it steps. The acknowledgement is picked up by `exchange()`
        (`last_fault_ack`). TypeError if `obj` is not a dict or not JSON-serialisable.
        """
        if not isinstance(obj, dict):
            raise TypeError(f"control datagram must be a dict, got {type(obj).__name__}")
        data = orjson.dumps(obj)
        try:
            self.sock.sendto(data, self.addr)
            self.control_sent += 1
        except OSError:                    # e.g. a pending ICMP error: UDP, best effort
            self.control_errors += 1

    def close(self) -> None:
        self.sock.close()
