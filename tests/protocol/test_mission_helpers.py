"""Shared pieces of the mission-protocol tests (no tests here).

- `MissionVehicle`: FakeVehicle + the VehicleApi mission calls and a settable mission state.
- `MissionHarness` / fixtures `mh`, `mc`: GcsService(missions=MissionStore) + a pymavlink client.
- `upload()` / `download()`: a robust GCS-side client that retries like QGC/MAVProxy do (re-sends
  MISSION_COUNT until the first request arrives, re-sends the last item when no new request
  comes, re-sends requests on download), so it also works through tests/tools/lossy_proxy.py.
- `wp()` and friends: MissionItem builders; `same_item()` compares NaN-aware.
"""
from __future__ import annotations

import dataclasses
import math
import threading
import time

import pytest
from pymavlink import mavutil

from autopilot.mission.items import MissionItem
from autopilot.mission.store import MissionStore
from autopilot.params.store import ParamStore, load_schema
from autopilot.vehicle_api import CommandResult, MavResult
from sitl.airframe import load_airframe

from fake_vehicle import FakeVehicle
from gcs_harness import SYSID, Harness, connect

M = mavutil.mavlink
NAN = float("nan")
HOME_LAT, HOME_LON = -35.363262, 149.165237


class MissionVehicle(FakeVehicle):
    def __init__(self, clock=time.monotonic):
        super().__init__(clock)
        self.mission_seq = 0
        self.mission_state = M.MISSION_STATE_NO_MISSION
        self.reached: list[int] = []
        self.set_current_result = CommandResult.ok()
        self._lock = threading.Lock()

    def status(self):
        return dataclasses.replace(super().status(), mission_seq=self.mission_seq,
                                   mission_state=self.mission_state)

    def mission_set_current(self, seq: int) -> CommandResult:
        self.calls.append(("mission_set_current", seq))
        if self.set_current_result.result == MavResult.ACCEPTED:
            self.mission_seq = seq
        return self.set_current_result

    def mission_start(self, first: int, last: int) -> CommandResult:
        self.calls.append(("mission_start", first, last))
        self.mode = 3
        self.mission_state = M.MISSION_STATE_ACTIVE
        return CommandResult.ok()

    def reach(self, *seqs: int) -> None:
        with self._lock:
            self.reached.extend(seqs)

    def drain_mission_reached(self) -> list[int]:
        with self._lock:
            out, self.reached = self.reached, []
        return out


class MissionHarness(Harness):
    """Harness with a MissionVehicle and an explicit MissionStore."""

    def __init__(self, urls, tmp_path, period_s=0.001, airframe="os4"):  # noqa: no super()
        self.vehicle = MissionVehicle()
        self.params = ParamStore(load_schema(), storage_path=tmp_path / "params.parm")
        self.store = MissionStore(tmp_path / "missions")
        from autopilot.mavlink.gcs import GcsService
        self.airframe = load_airframe(airframe)
        self.gcs = GcsService(urls, SYSID, self.airframe, self.params, self.vehicle,
                              missions=self.store)
        self.period = period_s
        self._stop = threading.Event()
        self.exc = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()


@pytest.fixture
def mh(tmp_path):
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path)
    yield h
    h.stop()


def gcs_client(port: int, source_system=255, source_component=190):
    m = connect(port, source_system=source_system, source_component=source_component)
    m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert m.wait_heartbeat(timeout=3) is not None, "no heartbeat from the vehicle"
    return m


@pytest.fixture
def mc(mh):
    m = gcs_client(mh.port())
    yield m
    m.close()


# -- items -----------------------------------------------------------------------------------
def wp(seq, lat=HOME_LAT, lon=HOME_LON, alt=20.0, cmd=M.MAV_CMD_NAV_WAYPOINT,
       frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, p=(0.0, 0.0, 0.0, 0.0), mtype=0, current=0,
       x=None, y=None):
    return MissionItem(seq, frame, cmd, current, 1, *p,
                       int(round(lat * 1e7)) if x is None else x,
                       int(round(lon * 1e7)) if y is None else y, alt, mtype)


def sample_mission(n: int) -> list[MissionItem]:
    """Home placeholder at 0, takeoff, waypoints (NaN params), a DO_JUMP, RTL."""
    items = [wp(0, frame=M.MAV_FRAME_GLOBAL, alt=584.0, current=1),
             wp(1, cmd=M.MAV_CMD_NAV_TAKEOFF, p=(NAN, 0, 0, NAN), x=0, y=0, alt=10.0)]
    for i in range(2, n - 2):
        items.append(wp(i, HOME_LAT + 1e-4 * i, HOME_LON - 1e-4 * i, 10.0 + i,
                        p=(NAN, NAN, NAN, NAN) if i % 2 else (1.0, 2.0, 0.0, 90.0)))
    items.append(wp(n - 2, cmd=M.MAV_CMD_DO_JUMP, frame=M.MAV_FRAME_MISSION, p=(2, 1, 0, 0),
                    x=0, y=0, alt=0.0))
    items.append(wp(n - 1, cmd=M.MAV_CMD_NAV_RETURN_TO_LAUNCH, frame=M.MAV_FRAME_MISSION, x=0,
                    y=0, alt=0.0))
    return items[:n]


def sample_fence() -> list[MissionItem]:
    f = M.MAV_FRAME_GLOBAL
    pts = [(HOME_LAT - 1e-3, HOME_LON - 1e-3), (HOME_LAT - 1e-3, HOME_LON + 1e-3),
           (HOME_LAT + 1e-3, HOME_LON + 1e-3), (HOME_LAT + 1e-3, HOME_LON - 1e-3)]
    items = [wp(i, la, lo, 0.0, M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, f, (4, 0, 0, 0), 1)
             for i, (la, lo) in enumerate(pts)]
    items.append(wp(4, alt=0.0, cmd=M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, frame=f,
                    p=(30.0, 0, 0, 0), mtype=1))
    items.append(wp(5, alt=15.0, cmd=M.MAV_CMD_NAV_FENCE_RETURN_POINT, frame=f, mtype=1))
    return items


def sample_rally() -> list[MissionItem]:
    return [wp(i, HOME_LAT + 2e-4 * i, HOME_LON, 30.0, M.MAV_CMD_NAV_RALLY_POINT, mtype=2)
            for i in range(3)]


def item_msg(it: MissionItem, legacy=False, seq=None, mtype=None):
    seq = it.seq if seq is None else seq
    mtype = it.mission_type if mtype is None else mtype
    args = (SYSID, 1, seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4)
    if legacy:
        return M.MAVLink_mission_item_message(*args, it.x / 1e7, it.y / 1e7, it.z, mtype)
    return M.MAVLink_mission_item_int_message(*args, it.x, it.y, it.z, mtype)


def _eq(a, b, tol=0.0) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return abs(a - b) <= tol


def same_item(got, want: MissionItem, xy_tol=0) -> bool:
    """A received MISSION_ITEM(_INT) (or MissionItem) equals `want` (NaN == NaN)."""
    x, y = got.x, got.y
    if isinstance(x, float):                       # legacy MISSION_ITEM: degrees
        x, y = round(x * 1e7), round(y * 1e7)
    return (got.seq == want.seq and got.frame == want.frame and got.command == want.command
            and all(_eq(float(getattr(got, f"param{i}")), float(getattr(want, f"param{i}")),
                        1e-6) for i in range(1, 5))
            and abs(x - want.x) <= xy_tol and abs(y - want.y) <= xy_tol
            and _eq(float(got.z), float(want.z), 1e-3))


def payload_u32(msg, offset: int) -> int:
    """An extension field pymavlink 2.4.50 does not decode (MAVLink 2 trims trailing zeros)."""
    buf = bytes(msg.get_msgbuf())
    hlen = 10 if buf[0] == 0xFD else 6          # get_payload() assumes a MAVLink 1 header
    raw = buf[hlen:hlen + msg.get_header().mlen].ljust(offset + 4, b"\0")
    return int.from_bytes(raw[offset:offset + 4], "little")


# -- a robust GCS-side client ------------------------------------------------------------------
def upload(c, items, mtype=0, legacy=False, timeout=10.0, retry_s=0.3, skip_first=(),
           on_request=None):
    """Upload `items`; returns (final MISSION_ACK or None, list of requests seen).
    `skip_first`: seqs whose first request is not answered (a dropped item)."""
    requests: list = []
    skipped = set()
    c.mav.mission_count_send(SYSID, 1, len(items), mtype)
    deadline = time.monotonic() + timeout
    last_tx = time.monotonic()
    last_item = None
    poll = min(0.02, retry_s / 2)
    while time.monotonic() < deadline:
        m = c.recv_match(type=["MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK"],
                         blocking=True, timeout=poll)
        now = time.monotonic()
        if m is None or m.mission_type != mtype:
            if now - last_tx > retry_s:                   # nothing new: repeat ourselves
                if last_item is None:
                    c.mav.mission_count_send(SYSID, 1, len(items), mtype)
                else:
                    c.mav.send(last_item)
                last_tx = now
            continue
        if m.get_type() == "MISSION_ACK":
            if m.type == M.MAV_MISSION_INVALID_SEQUENCE:      # QGC: ArduPilot noise, ignored
                continue
            return m, requests
        requests.append((m.get_type(), m.seq, now))
        if on_request is not None:
            on_request(m)
        if m.seq in skip_first and m.seq not in skipped:
            skipped.add(m.seq)
            continue
        if not 0 <= m.seq < len(items):
            continue
        last_item = item_msg(items[m.seq], legacy=legacy, mtype=mtype)
        c.mav.send(last_item)
        last_tx = now
    return None, requests


def download(c, mtype=0, legacy=False, timeout=10.0, retry_s=0.3):
    """Download a plan; returns (MISSION_COUNT, [items]) or (None, partial) on timeout."""
    deadline = time.monotonic() + timeout
    count = None
    poll = min(0.02, retry_s / 2)
    c.mav.mission_request_list_send(SYSID, 1, mtype)
    last_tx = time.monotonic()
    while count is None and time.monotonic() < deadline:
        count = c.recv_match(type="MISSION_COUNT", blocking=True, timeout=poll)
        if count is not None and count.mission_type != mtype:
            count = None
        if count is None and time.monotonic() - last_tx > retry_s:
            c.mav.mission_request_list_send(SYSID, 1, mtype)
            last_tx = time.monotonic()
    if count is None:
        return None, []
    items: dict[int, object] = {}
    want_type = "MISSION_ITEM" if legacy else "MISSION_ITEM_INT"
    send = c.mav.mission_request_send if legacy else c.mav.mission_request_int_send
    seq = 0
    if count.count:
        send(SYSID, 1, seq, mtype)
        last_tx = time.monotonic()
    while seq < count.count and time.monotonic() < deadline:
        m = c.recv_match(type=want_type, blocking=True, timeout=poll)
        if m is not None and m.mission_type == mtype and m.seq == seq:
            items[seq] = m
            seq += 1
            if seq < count.count:
                send(SYSID, 1, seq, mtype)
                last_tx = time.monotonic()
            continue
        if time.monotonic() - last_tx > retry_s:
            send(SYSID, 1, seq, mtype)
            last_tx = time.monotonic()
    c.mav.mission_ack_send(SYSID, 1, M.MAV_MISSION_ACCEPTED, mtype)
    if seq < count.count:
        return None, [items[i] for i in sorted(items)]
    return count, [items[i] for i in range(count.count)]


def wait_ack(c, mtype=None, timeout=2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        m = c.recv_match(type="MISSION_ACK", blocking=True, timeout=0.05)
        if m is not None and (mtype is None or m.mission_type == mtype):
            return m
    return None


def drain(c, t=0.05):
    """Drop whatever is queued on the client."""
    end = time.monotonic() + t
    while time.monotonic() < end:
        c.recv_match(blocking=True, timeout=0.01)


__all__ = ["MissionVehicle", "MissionHarness", "mh", "mc", "gcs_client", "wp", "sample_mission",
           "sample_fence", "sample_rally", "item_msg", "same_item", "payload_u32", "upload",
           "download", "wait_ack", "drain", "SYSID", "M", "NAN"]
