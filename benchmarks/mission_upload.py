#!/usr/bin/env python3
"""Mission upload and download time against a real `sitl` at --speedup 1.

    python benchmarks/mission_upload.py [--port 14643] [--items 100] [--runs 5]

Starts `python -m sitl.launcher --speedup 1 --instance 41 --mavlink udpout:127.0.0.1:PORT`,
waits for its heartbeat, then per run (best and median of --runs):
  - upload: MISSION_COUNT -> answer every MISSION_REQUEST(_INT) at once with MISSION_ITEM_INT ->
    MISSION_ACK (time from COUNT to ACK);
  - download: MISSION_REQUEST_LIST -> MISSION_COUNT -> MISSION_REQUEST_INT each item -> ACK.
Target: upload of 100 items <= 0.3 s (ArduCopter SITL here: 1.55 s). Stops sitl at the end.
"""
from __future__ import annotations

import argparse
import math
import os
import signal
import statistics
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
M = mavutil.mavlink
TARGET_S = 0.3


def make_items(sysid: int, n: int, lat: float, lon: float) -> list:
    items = [M.MAVLink_mission_item_int_message(sysid, 1, 0, M.MAV_FRAME_GLOBAL,
                                                M.MAV_CMD_NAV_WAYPOINT, 1, 1, 0, 0, 0, 0,
                                                int(lat * 1e7), int(lon * 1e7), 0.0)]
    items.append(M.MAVLink_mission_item_int_message(
        sysid, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_TAKEOFF, 0, 1,
        math.nan, 0, 0, math.nan, 0, 0, 20.0))
    for i in range(2, n):
        a = 2 * math.pi * i / n
        items.append(M.MAVLink_mission_item_int_message(
            sysid, 1, i, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT, 0, 1,
            0, 2.0, 0, math.nan, int((lat + 5e-4 * math.cos(a)) * 1e7),
            int((lon + 5e-4 * math.sin(a)) * 1e7), 20.0 + i % 10))
    return items[:n]


def upload(m, sysid: int, items: list, timeout: float = 10.0) -> float | None:
    """Seconds from MISSION_COUNT to MISSION_ACK(ACCEPTED), or None."""
    while m.recv_match(blocking=False) is not None:
        pass
    t0 = time.perf_counter()
    m.mav.mission_count_send(sysid, 1, len(items), 0)
    deadline = t0 + timeout
    while time.perf_counter() < deadline:
        r = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                         blocking=True, timeout=0.5)
        if r is None:
            continue
        if r.get_type() == "MISSION_ACK":
            if r.type == M.MAV_MISSION_INVALID_SEQUENCE:
                continue
            dt = time.perf_counter() - t0
            return dt if r.type == M.MAV_MISSION_ACCEPTED else None
        if 0 <= r.seq < len(items):
            m.mav.send(items[r.seq])
    return None


def download(m, sysid: int, timeout: float = 10.0) -> tuple[float, int] | None:
    while m.recv_match(blocking=False) is not None:
        pass
    t0 = time.perf_counter()
    m.mav.mission_request_list_send(sysid, 1, 0)
    c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=2.0)
    if c is None:
        return None
    deadline = t0 + timeout
    seq = 0
    while seq < c.count and time.perf_counter() < deadline:
        m.mav.mission_request_int_send(sysid, 1, seq, 0)
        it = m.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=0.5)
        if it is not None and it.seq == seq:
            seq += 1
    m.mav.mission_ack_send(sysid, 1, M.MAV_MISSION_ACCEPTED, 0)
    return (time.perf_counter() - t0, c.count) if seq == c.count else None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", type=int, default=14643)
    ap.add_argument("--items", type=int, default=100)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    cmd = [sys.executable, "-m", "sitl.launcher", "--speedup", "1", "--instance", "41",
           "--mavlink", f"udpout:127.0.0.1:{a.port}"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{a.port}", source_system=255,
                                       source_component=190)
        hb = m.wait_heartbeat(timeout=30.0)
        if hb is None:
            print("no heartbeat from sitl")
            return 2
        sysid = hb.get_srcSystem()
        m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        home = m.recv_match(type="HOME_POSITION", blocking=True, timeout=10.0)
        lat, lon = (home.latitude / 1e7, home.longitude / 1e7) if home else (-35.36, 149.16)
        items = make_items(sysid, a.items, lat, lon)
        ups, downs = [], []
        for run in range(a.runs):
            dt = upload(m, sysid, items)
            if dt is None:
                print(f"upload run {run}: failed")
            else:
                ups.append(dt)
            time.sleep(0.2)
            d = download(m, sysid)
            if d is None:
                print(f"download run {run}: failed")
            else:
                downs.append(d[0])
            time.sleep(0.2)
        for label, ts in (("upload", ups), ("download", downs)):
            if ts:
                print(f"{label:9s} {a.items} items: best {min(ts) * 1e3:7.1f} ms, median "
                      f"{statistics.median(ts) * 1e3:7.1f} ms over {len(ts)} runs")
            else:
                print(f"{label}: no complete run")
        ok = bool(ups) and statistics.median(ups) <= TARGET_S
        print(f"target upload <= {TARGET_S} s (median): {'met' if ok else 'NOT met'}"
              " (ArduCopter SITL here: 1.55 s)")
        return 0 if ok else 1
    finally:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(5)
        except Exception:
            os.killpg(proc.pid, signal.SIGKILL)


if __name__ == "__main__":
    sys.exit(main())
