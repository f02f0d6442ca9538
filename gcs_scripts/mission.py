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

import sys
import time

from gcs_scripts import script_parser
from gcs_scripts.client import M, ClientError, CommandError, NoHeartbeat, Vehicle
from gcs_scripts.plan_files import PlanFileError, read_any

TYPE_NAMES = {0: "mission", 1: "fence", 2: "rally"}
Fail = ClientError


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("plan", help=".plan (QGroundControl) or QGC WPL 110 file")
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550",
                    help="pymavlink URL to listen on (sitl sends to 127.0.0.1:14550)")
    ap.add_argument("--no-fly", action="store_true", help="upload and verify only")
    ap.add_argument("--timeout", type=float, default=600.0, help="simulated seconds to finish")
    args = ap.parse_args(argv)
    try:
        plans = read_any(args.plan)
    except (OSError, PlanFileError) as exc:
        print(f"FAIL: {exc}")
        return 2
    v = Vehicle(args.connect, source_system=253)
    try:
        v.connect(timeout=30)
    except NoHeartbeat:
        print("FAIL: no heartbeat")
        return 1
    try:
        for t, items in sorted(plans.items()):
            if t != 0 and not items:
                continue
            dt = v.upload_mission(items, t)
            back = v.download_mission(t)
            n_ok = len(back) == len(items) and all(
                b.command == a.command and b.x == a.x and b.y == a.y for a, b in
                zip(items[1:] if t == 0 else items, back[1:] if t == 0 else back))
            print(f"uploaded {len(items)} {TYPE_NAMES[t]} items in {dt * 1000:.0f} ms; "
                  f"download {'matches' if n_ok else 'DIFFERS'}")
            if not n_ok:
                raise Fail("downloaded plan differs from the file")
        if args.no_fly:
            return 0
        # GUIDED before the pre-arm checks: after a landing the vehicle is in LAND, where they
        # fail ("Mode not armable"); the wait has a simulated-time limit (issue #17)
        v.prepare_guided(sim_s=120)
        if v.command_ack(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result != M.MAV_RESULT_ACCEPTED:
            raise Fail("arming refused")
        if v.command_ack(M.MAV_CMD_MISSION_START, 0, 0).result != M.MAV_RESULT_ACCEPTED:
            raise Fail("MISSION_START refused")
        last_item = plans[0][-1].command if plans.get(0) else None
        seq, armed = -1, True
        elapsed = v.clock.stopwatch()
        v.echo_texts = True                       # "  vehicle: ..." from here on
        t_wall = time.monotonic()
        while True:
            msg = v.recv(["MISSION_CURRENT", "MISSION_ITEM_REACHED", "HEARTBEAT", "STATUSTEXT",
                          "SYSTEM_TIME"], timeout=1)
            if msg is None:
                if time.monotonic() - t_wall > 60:
                    raise Fail("link silent")
                continue
            t_wall = time.monotonic()
            typ = msg.get_type()
            if elapsed() > args.timeout:
                raise Fail("mission did not finish in time")
            if typ == "MISSION_CURRENT" and msg.seq != seq:
                seq = msg.seq
                print(f"  current item {seq} of {msg.total}")
            elif typ == "MISSION_ITEM_REACHED":
                print(f"  reached item {msg.seq}")
            elif typ == "HEARTBEAT" and msg.get_srcComponent() == 1:
                armed = v.armed()
            state = getattr(msg, "mission_state", 0) if typ == "MISSION_CURRENT" else 0
            ends_landed = last_item in (M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_RETURN_TO_LAUNCH)
            if state == M.MISSION_STATE_COMPLETE and (not ends_landed or not armed):
                print("PASS: mission complete" + ("" if armed else ", landed and disarmed"))
                return 0
            if not armed and ends_landed and seq >= len(plans[0]) - 1:
                print("PASS: mission complete, landed and disarmed")
                return 0
    except (ClientError, CommandError) as exc:
        print(f"FAIL: {exc}")
        return 1


if __name__ == "__main__":
    sys.exit(main())
