"""Full parameter download (PARAM_REQUEST_LIST and FTP param.pck) through a link that drops 25 %
of datagrams both ways. Uses tests/tools/lossy_proxy.py when it exists, else the tiny proxy below."""
from __future__ import annotations

import random
import select
import socket
import struct
import threading
import time
from pathlib import Path

import pytest
from pymavlink import mavutil

from gcs_harness import SYSID, connect
from test_params_protocol import download

M = mavutil.mavlink
DROP = 0.25


class TinyLossyProxy:
    """UDP: a client talks to `port`; datagrams go on to (host, target_port) and back, each
    direction dropping DROP of them (seeded, so a failure can be replayed)."""

    def __init__(self, target_port: int, drop: float = DROP, seed: int = 1):
        self.target = ("127.0.0.1", target_port)
        self.drop = drop
        self.rng = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.client = None
        self.passed = self.dropped = 0
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop.is_set():
            r, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for s in r:
                data, addr = s.recvfrom(65535)
                if s is self.front:
                    self.client = addr
                    dest, out = self.target, self.back
                else:
                    dest, out = self.client, self.front
                if dest is None:
                    continue
                if self.rng.random() < self.drop:
                    self.dropped += 1
                    continue
                self.passed += 1
                out.sendto(data, dest)

    def close(self):
        self._stop.set()
        self.thread.join(1)
        self.front.close()
        self.back.close()


def _proxy(target_port, drop=DROP):
    """The team's tests/tools/lossy_proxy.py when it is there, else the tiny one above."""
    tools = Path(__file__).resolve().parents[1] / "tools"
    if (tools / "lossy_proxy.py").exists():
        from tests.tools.lossy_proxy import LossyProxy
        return LossyProxy(("127.0.0.1", target_port), drop=drop, seed=1)
    return TinyLossyProxy(target_port, drop)


def _dropped(proxy) -> int:
    st = getattr(proxy, "stats", None)
    if isinstance(st, dict):
        return st.get("up_dropped", 0) + st.get("down_dropped", 0)
    return proxy.dropped


@pytest.fixture(params=[0.25, 0.40], ids=["25pct", "40pct"])
def lossy_client(harness, request):
    """Both ways lossy: 25 % and 40 % of datagrams dropped (no vehicle-side timeout in either
    transfer: the client's re-requests carry it)."""
    proxy = _proxy(harness.port(), request.param)
    c = connect(proxy.port)
    deadline = time.monotonic() + 10
    hb = None
    while hb is None and time.monotonic() < deadline:
        c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = c.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
    assert hb is not None
    yield c, proxy
    c.close()
    proxy.close()


def test_param_list_download_completes_through_loss(lossy_client, harness):
    c, proxy = lossy_client
    t0 = time.monotonic()
    got, counts = download(c, timeout=30.0, silence=0.3)
    n = len(harness.params)
    assert counts == {n} and sorted(got) == list(range(n)), f"{len(got)}/{n}"
    for i, m in got.items():
        assert m.param_id == harness.params.name_at(i)
    assert _dropped(proxy) > 0
    assert time.monotonic() - t0 < 30.0


def _ftp(c, opcode, seq, session=0, size=0, offset=0, data=b""):
    hdr = struct.pack("<HBBBBBBI", seq & 0xFFFF, session, opcode, size or len(data), 0, 0, 0,
                      offset)
    c.mav.file_transfer_protocol_send(0, SYSID, 1, list((hdr + data).ljust(251, b"\0")))


def test_ftp_param_pck_completes_through_loss(lossy_client, harness):
    """MAVProxy's strategy: retry the open, burst, re-burst when stalled, ReadFile the gaps."""
    param_ftp = pytest.importorskip("MAVProxy.modules.lib.param_ftp")
    c, proxy = lossy_client
    seq = 0
    size = None
    deadline = time.monotonic() + 30
    while size is None and time.monotonic() < deadline:        # open, retried with the same seq
        _ftp(c, 4, seq, 1, data=b"@PARAM/param.pck\0")
        m = c.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=0.3)
        if m is not None:
            raw = bytes(m.payload)
            if raw[5] == 4 and raw[3] == 0x80:
                size = struct.unpack_from("<I", raw, 12)[0]
    assert size is not None
    seq += 1
    chunks: dict[int, bytes] = {}
    have = lambda: sum(len(v) for v in chunks.values())          # noqa: E731
    _ftp(c, 15, seq, 1, size=239, offset=0)
    last_rx = time.monotonic()
    while have() < size and time.monotonic() < deadline:
        m = c.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=0.1)
        if m is not None:
            raw = bytes(m.payload)
            op, n, off = raw[3], raw[4], struct.unpack_from("<I", raw, 8)[0]
            if op == 0x80 and raw[5] in (5, 15):
                chunks[off] = raw[12:12 + n]
                last_rx = time.monotonic()
            continue
        if time.monotonic() - last_rx > 0.2:                       # stalled: ask for the holes
            missing = [o for o in range(0, size, 239) if o not in chunks][:5]
            for o in missing:
                seq += 1
                _ftp(c, 5, seq, 1, size=239, offset=o)
            last_rx = time.monotonic()
    data = b"".join(chunks[k] for k in sorted(chunks))
    assert len(data) == size
    pd = param_ftp.ftp_param_decode(data)
    assert pd is not None and len(pd.params) == len(harness.params)


def test_param_writes_complete_through_loss(lossy_client, harness):
    """PARAM_SET repeated until its PARAM_VALUE comes back (as MAVProxy/QGC retry): 20 writes,
    every one stored once, read back over the same lossy link."""
    c, proxy = lossy_client
    p = harness.params
    names = [n for n in p.names() if not p.meta(n).is_int
             and p.meta(n).max - p.meta(n).min >= 40][:20]
    want = {n: p.meta(n).min + 20.0 + i for i, n in enumerate(names)}
    t0 = time.monotonic()
    for n, v in want.items():
        done, deadline = False, time.monotonic() + 10
        while not done and time.monotonic() < deadline:
            c.mav.param_set_send(SYSID, 1, n.encode(), v, M.MAV_PARAM_TYPE_REAL32)
            end = time.monotonic() + 0.05
            while not done and time.monotonic() < end:
                m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.01)
                done = m is not None and m.param_id == n and abs(m.param_value - v) < 1e-3
        assert done, n
    dt = time.monotonic() - t0
    for n, v in want.items():
        assert abs(p.get(n) - v) < 1e-3
    text = (harness.params.storage_path.read_text()
            if harness.params.storage_path and harness.params.storage_path.exists() else "")
    stored = {ln.split()[0] for ln in text.splitlines() if ln.strip()}
    assert {n for n in names if want[n] != p.default(n)} <= stored, stored
    assert _dropped(proxy) > 0
    print(f"\n20 PARAM_SET through loss in {dt:.2f} s")
