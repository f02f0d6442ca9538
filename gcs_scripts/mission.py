#!/usr/bin/env python3
"""Upload a QGroundControl `.plan` or a `QGC WPL 110` file and fly it, reporting progress.

    sitl &
    python gcs_scripts/mission.py my_mission.plan            # upload, GUIDED, arm, MISSION_START
    python gcs_scripts/mission.py route.waypoints --no-fly   # upload (and verify) only

The upload answers the vehicle's MISSION_REQUEST_INT (or legacy MISSION_REQUEST) with
MISSION_ITEM_INT, re-sending on silence as QGroundControl does; the plan is downloaded again and
compared. Flying: GUIDED, arm, MAV_CMD_MISSION_START (QGroundControl's "start mission" on the
ground), then MISSION_CURRENT / MISSION_ITEM_REACHED are printed until the mission completes
(and, for a plan that ends by landing, the vehicle disarms). Exit 0 on success.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from plan_files import PlanFileError, read_any  # noqa: E402

M = mavutil.mavlink
TYPE_NAMES = {0: "mission", 1: "fence", 2: "rally"}


class Fail(RuntimeError):
    pass


def upload(m, items, mission_type: int, timeout: float = 10.0) -> float:
    """Upload one plan; returns the seconds it took. Raises Fail on an error ACK."""
    t0 = time.monotonic()
    m.mav.mission_count_send(m.target_system, 1, len(items), mission_type)
    last = time.monotonic()
    retries = 0
    while time.monotonic() - t0 < timeout:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                           blocking=True, timeout=0.25)
        if msg is None:
            if time.monotonic() - last > 1.5:
                if retries >= 5:
                    raise Fail(f"{TYPE_NAMES[mission_type]} upload: vehicle silent")
                retries += 1
                last = time.monotonic()
                m.mav.mission_count_send(m.target_system, 1, len(items), mission_type)
            continue
        if getattr(msg, "mission_type", 0) != mission_type:
            continue
        last = time.monotonic()
        if msg.get_type() == "MISSION_ACK":
            if msg.type != M.MAV_MISSION_ACCEPTED:
                raise Fail(f"{TYPE_NAMES[mission_type]} upload refused: MISSION_ACK {msg.type}")
            return time.monotonic() - t0
        if not 0 <= msg.seq < len(items):
            continue
        it = items[msg.seq]
        m.mav.mission_item_int_send(m.target_system, 1, it.seq, it.frame, it.command,
                                    1 if it.seq == 0 and mission_type == 0 else 0,
                                    it.autocontinue, *it.params, it.x, it.y, it.z, mission_type)
    raise Fail(f"{TYPE_NAMES[mission_type]} upload timed out")


def download(m, mission_type: int, timeout: float = 10.0) -> list:
    m.mav.mission_request_list_send(m.target_system, 1, mission_type)
    t0 = time.monotonic()
    count = None
    got: dict[int, object] = {}
    while time.monotonic() - t0 < timeout:
        msg = m.recv_match(type=["MISSION_COUNT", "MISSION_ITEM_INT"], blocking=True, timeout=0.25)
        if msg is None:
            if count is None:
                m.mav.mission_request_list_send(m.target_system, 1, mission_type)
            else:
                missing = [s for s in range(count) if s not in got]
                m.mav.mission_request_int_send(m.target_system, 1, missing[0], mission_type)
            continue
        if getattr(msg, "mission_type", 0) != mission_type:
            continue
        if msg.get_type() == "MISSION_COUNT" and count is None:
            count = msg.count
        elif msg.get_type() == "MISSION_ITEM_INT":
            got[msg.seq] = msg
        if count is not None:
            missing = [s for s in range(count) if s not in got]
            if not missing:
                m.mav.mission_ack_send(m.target_system, 1, M.MAV_MISSION_ACCEPTED, mission_type)
                return [got[s] for s in range(count)]
            m.mav.mission_request_int_send(m.target_system, 1, missing[0], mission_type)
    raise Fail("download timed out")


def command(m, cmd: int, *p) -> int:
    p = list(p) + [0.0] * (7 - len(p))
    m.mav.command_long_send(m.target_system, 1, cmd, 0, *p)
    ack = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=3,
                       condition=f"COMMAND_ACK.command=={cmd}")
    if ack is None:
        raise Fail(f"command {cmd}: no COMMAND_ACK")
    return ack.result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("plan", help=".plan (QGroundControl) or QGC WPL 110 file")
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550")
    ap.add_argument("--no-fly", action="store_true", help="upload and verify only")
    ap.add_argument("--timeout", type=float, default=600.0, help="simulated seconds to finish")
    args = ap.parse_args(argv)
    try:
        plans = read_any(args.plan)
    except (OSError, PlanFileError) as exc:
        print(f"FAIL: {exc}")
        return 2
    m = mavutil.mavlink_connection(args.connect, source_system=253, source_component=190)
    if m.wait_heartbeat(timeout=30) is None:
        print("FAIL: no heartbeat")
        return 1
    try:
        for t, items in sorted(plans.items()):
            if t != 0 and not items:
                continue
            dt = upload(m, items, t)
            back = download(m, t)
            n_ok = len(back) == len(items) and all(
                b.command == a.command and b.x == a.x and b.y == a.y for a, b in
                zip(items[1:] if t == 0 else items, back[1:] if t == 0 else back))
            print(f"uploaded {len(items)} {TYPE_NAMES[t]} items in {dt * 1000:.0f} ms; "
                  f"download {'matches' if n_ok else 'DIFFERS'}")
            if not n_ok:
                raise Fail("downloaded plan differs from the file")
        if args.no_fly:
            return 0
        for _ in range(240):                      # wait for the pre-arm checks
            s = m.recv_match(type="SYS_STATUS", blocking=True, timeout=1)
            if s and s.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK:
                break
        m.set_mode("GUIDED")
        if command(m, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) != 0:
            raise Fail("arming refused")
        if command(m, M.MAV_CMD_MISSION_START, 0, 0) != 0:
            raise Fail("MISSION_START refused")
        last_item = plans[0][-1].command if plans.get(0) else None
        t0_sim, seq, armed = None, -1, True
        t_wall = time.monotonic()
        while True:
            msg = m.recv_match(type=["MISSION_CURRENT", "MISSION_ITEM_REACHED", "HEARTBEAT",
                                     "STATUSTEXT", "SYSTEM_TIME"], blocking=True, timeout=1)
            if msg is None:
                if time.monotonic() - t_wall > 60:
                    raise Fail("link silent")
                continue
            t_wall = time.monotonic()
            typ = msg.get_type()
            if typ == "SYSTEM_TIME":
                t0_sim = msg.time_boot_ms / 1000 if t0_sim is None else t0_sim
                if msg.time_boot_ms / 1000 - t0_sim > args.timeout:
                    raise Fail("mission did not finish in time")
            elif typ == "MISSION_CURRENT" and msg.seq != seq:
                seq = msg.seq
                print(f"  current item {seq} of {msg.total}")
            elif typ == "MISSION_ITEM_REACHED":
                print(f"  reached item {msg.seq}")
            elif typ == "STATUSTEXT":
                print(f"  vehicle: {msg.text}")
            elif typ == "HEARTBEAT" and msg.get_srcComponent() == 1:
                armed = bool(msg.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)
            state = getattr(msg, "mission_state", 0) if typ == "MISSION_CURRENT" else 0
            if state == M.MISSION_STATE_COMPLETE and (last_item not in (20, 21) or not armed):
                print("PASS: mission complete" + ("" if armed else ", landed and disarmed"))
                return 0
            if not armed and last_item in (20, 21) and seq >= len(plans[0]) - 1:
                print("PASS: mission complete, landed and disarmed")
                return 0
    except Fail as exc:
        print(f"FAIL: {exc}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
