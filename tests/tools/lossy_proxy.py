"""A lossy UDP proxy for protocol tests (missions, parameters, anything datagram-based).

    from tests.tools.lossy_proxy import LossyProxy

    with LossyProxy(("127.0.0.1", vehicle_port), drop=0.25, seed=1) as proxy:
        client = mavutil.mavlink_connection(f"udpout:127.0.0.1:{proxy.port}")
        ...
        print(proxy.stats)        # {'up': n, 'up_dropped': k, 'down': n, 'down_dropped': k}

The client talks to `proxy.port`; the proxy forwards each datagram to `upstream` from its own
socket (so a `udpin` vehicle sees one peer) and sends every reply back to the client address
heard last. Each datagram is dropped with probability `drop` in BOTH directions (or `drop_up`
client->vehicle / `drop_down` vehicle->client), decided by one `random.Random(seed)`, so a run
is repeatable up to thread timing. Nothing is reordered, duplicated or delayed. The forwarding
thread is a daemon and stops on `close()` / leaving the `with` block, or at the latest after
`lifetime_s` (a forgotten proxy cannot outlive its test for long).
"""
from __future__ import annotations

import random
import selectors
import socket
import threading
import time


class LossyProxy:
    def __init__(self, upstream: tuple[str, int], drop: float = 0.25, seed: int = 0,
                 lifetime_s: float = 60.0, listen: tuple[str, int] = ("127.0.0.1", 0),
                 drop_up: float | None = None, drop_down: float | None = None):
        if not 0.0 <= drop <= 1.0:
            raise ValueError("drop must be in [0, 1]")
        self.upstream = (upstream[0], int(upstream[1]))
        self.drop_up = drop if drop_up is None else float(drop_up)
        self.drop_down = drop if drop_down is None else float(drop_down)
        self.rng = random.Random(seed)
        self.deadline = time.monotonic() + float(lifetime_s)
        self.stats = {"up": 0, "up_dropped": 0, "down": 0, "down_dropped": 0}
        self.client_addr: tuple | None = None
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)    # clients talk here
        self._front.bind(listen)
        self._back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)     # we talk upstream
        self._back.bind((listen[0], 0))
        for s in (self._front, self._back):
            s.setblocking(False)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lossy-proxy", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        """Where clients send (udpout:127.0.0.1:<port>)."""
        return self._front.getsockname()[1]

    def _drop(self, p: float) -> bool:
        return p > 0.0 and self.rng.random() < p

    def _run(self) -> None:
        sel = selectors.DefaultSelector()
        sel.register(self._front, selectors.EVENT_READ, "up")
        sel.register(self._back, selectors.EVENT_READ, "down")
        try:
            while not self._stop.is_set() and time.monotonic() < self.deadline:
                for key, _ in sel.select(timeout=0.05):
                    self._pump(key.data)
        finally:
            sel.close()

    def _pump(self, direction: str) -> None:
        src = self._front if direction == "up" else self._back
        for _ in range(256):
            try:
                data, addr = src.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:
                continue
            if direction == "up":
                self.client_addr = addr
                self.stats["up"] += 1
                if self._drop(self.drop_up):
                    self.stats["up_dropped"] += 1
                    continue
                dst, out = self.upstream, self._back
            else:
                self.stats["down"] += 1
                if self.client_addr is None or self._drop(self.drop_down):
                    self.stats["down_dropped"] += 1
                    continue
                dst, out = self.client_addr, self._front
            try:
                out.sendto(data, dst)
            except OSError:
                pass

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)
        for s in (self._front, self._back):
            try:
                s.close()
            except OSError:
                pass

    def __enter__(self) -> "LossyProxy":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["LossyProxy"]
