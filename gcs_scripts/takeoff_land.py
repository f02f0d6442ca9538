#!/usr/bin/env python3
"""Take off, hover, fly to a point and land, over MAVLink only (pymavlink), and report.

    sitl &                                   # sends to udp 14550 by default
    python gcs_scripts/takeoff_land.py       # listens on udpin:127.0.0.1:14550

Steps: wait for the vehicle and its pre-arm checks, GUIDED, arm, NAV_TAKEOFF to --alt, hold for
--hold seconds of simulated time (measuring the position error from the take-off point the
vehicle reports in POSITION_TARGET_LOCAL_NED, --alt above it), fly --distance metres north
(SET_POSITION_TARGET_LOCAL_NED), land (NAV_LAND) and wait for the auto-disarm. Prints what it
measured; exits 0 when every step worked and the hover error stayed within --tolerance.
With --json-out FILE the same figures go to FILE as JSON (keys: climb_s, hover_max_error_m,
hover_samples, flight_s, arrival_error_m, land_s, land_offset_m, landed, pass, error, error_kind).
Times are simulated time (from the vehicle's time_boot_ms), so it behaves the same at any
--speedup; the wall-clock timeouts only catch a dead link.
"""
from __future__ import annotations

import math
import sys

from gcs_scripts import add_json_out, script_parser, write_json_out
from gcs_scripts.client import M, ClientError, NoHeartbeat, Vehicle

ESTIMATORS = {"truth": 10, "ekf": 3, "complementary": 0}


def save_plot(path, track, target) -> None:
    """Altitude and north position against simulated time (matplotlib, if installed)."""
    if not path or not track:
        return
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("  (matplotlib not installed: no plot)")
        return
    t = [s[0] for s in track]
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    a1.plot(t, [-s[3] for s in track], label="altitude above origin")
    a2.plot(t, [s[1] for s in track], label="north", color="tab:orange")
    if target:
        a1.axhline(-target[0][2], ls="--", color="gray", label="take-off target")
    a1.set_ylabel("m")
    a2.set_ylabel("m")
    a2.set_xlabel("simulated time [s]")
    a1.legend()
    a2.legend()
    a1.set_title("takeoff_land.py: GUIDED take-off, hover, 50 m north, LAND")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    print(f"  plot saved to {path}")


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--alt", type=float, default=10.0, help="take-off altitude above home, m")
    ap.add_argument("--hold", type=float, default=10.0, help="hover time, simulated s")
    ap.add_argument("--distance", type=float, default=50.0, help="flight north, m")
    ap.add_argument("--tolerance", type=float, default=0.2, help="hover error limit, m")
    ap.add_argument("--wall-timeout", type=float, default=60.0, help="dead-link timeout, s")
    ap.add_argument("--plot", default=None, metavar="PNG", help="save altitude/north-position plot")
    ap.add_argument("--estimator", choices=("vehicle", "truth", "ekf", "complementary"),
                    default="vehicle", help="set AHRS_EKF_TYPE before arming (default: leave it)")
    ap.add_argument("--no-target", dest="use_target", action="store_false",
                    help="take the take-off point from the last LOCAL_POSITION_NED before "
                         "NAV_TAKEOFF, not from the vehicle's POSITION_TARGET_LOCAL_NED")
    add_json_out(ap)
    args = ap.parse_args(argv)
    figures: dict = {"alt_m": args.alt, "hold_s": args.hold, "distance_m": args.distance,
                     "tolerance_m": args.tolerance, "landed": False, "pass": False,
                     "error": None, "error_kind": None}
    try:
        return _fly(args, figures)
    finally:
        write_json_out(args.json_out, figures)


def _fly(args, figures: dict) -> int:
    v = Vehicle(args.connect, wall_timeout=args.wall_timeout, echo_texts=True, track=True)
    print(f"takeoff_land: waiting for a vehicle on {args.connect}")
    try:
        v.connect(timeout=args.wall_timeout)
    except NoHeartbeat as exc:
        print("FAIL: no heartbeat")
        figures.update(error=str(exc), error_kind="NoHeartbeat")
        return 1
    print(f"  vehicle sysid {v.sysid}, mode {v.m.flightmode}")
    pos_target = []                # (t_sim, n, e, d): the vehicle's POSITION_TARGET_LOCAL_NED

    def on_target(msg):
        if msg.get_type() == "POSITION_TARGET_LOCAL_NED" and not msg.type_mask & 0b111:
            pos_target[:] = [(msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.z)]
    v.listeners.append(on_target)
    try:
        v.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        v.set_rate(M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, 5)
        if args.estimator != "vehicle":
            r = v.param_set("AHRS_EKF_TYPE", ESTIMATORS[args.estimator],
                            M.MAV_PARAM_TYPE_INT8, retries=5)
            if not r.accepted:
                raise ClientError(f"could not select the {args.estimator} estimator")
            print(f"  estimator: {args.estimator}")
            v.forget("SYS_STATUS")
        # GUIDED before the pre-arm checks: after a landing the vehicle is in LAND, where they
        # fail ("Mode not armable"), so waiting for them first would never end (issue #17)
        v.prepare_guided(sim_s=120)
        v.arm()
        t_arm = v.t_sim
        v.pump()
        home = v.pos()
        t_cmd = v.t_sim
        v.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, args.alt)
        # the take-off point: NAV_TAKEOFF climbs from the vehicle's estimate at the command,
        # which early after boot (EKF still converging) can be a decimetre from the last
        # LOCAL_POSITION_NED we saw; the vehicle reports it in POSITION_TARGET_LOCAL_NED
        if args.use_target:
            fresh = lambda: bool(pos_target) and pos_target[0][0] >= t_cmd  # noqa: E731
            while v.t_sim - t_cmd < 2.0 and not fresh():
                v.pump()
            if fresh():
                home = (pos_target[0][1], pos_target[0][2], home[2])
            else:
                print("  (no POSITION_TARGET_LOCAL_NED: take-off point from LOCAL_POSITION_NED)")
        target = (home[0], home[1], home[2] - args.alt)
        v.wait(lambda: abs(v.pos()[2] - target[2]) < 0.1 and abs(v.vel()[2]) < 0.1,
               "take-off altitude", sim_s=60)
        t_climb = v.t_sim - t_arm
        print(f"  reached {args.alt:g} m in {t_climb:.1f} s after arming")
        figures["climb_s"] = t_climb
        # hold: measure the 3-D error from the target for args.hold simulated seconds
        elapsed = v.clock.stopwatch()
        max_err, n = 0.0, 0
        while elapsed() < args.hold:
            v.pump()
            err = math.dist(v.pos(), target)
            max_err = max(max_err, err)
            n += 1
        print(f"  hover {args.hold:g} s: max position error {max_err:.3f} m over {n} samples")
        figures.update(hover_max_error_m=max_err, hover_samples=n)
        # fly north
        goal = (target[0] + args.distance, target[1], target[2])
        elapsed = v.clock.stopwatch()
        v.send_position_target(goal, t_sim=0.0)
        v.wait(lambda: math.dist(v.pos(), goal) < 0.5 and math.hypot(*v.vel()[:2]) < 0.2,
               f"{args.distance:g} m north", sim_s=120)
        print(f"  flew {args.distance:g} m in {elapsed():.1f} s, "
              f"arrival error {math.dist(v.pos(), goal):.2f} m")
        figures.update(flight_s=elapsed(), arrival_error_m=math.dist(v.pos(), goal))
        t_land = v.land(sim_s=120)
        print(f"  landed and disarmed {t_land:.1f} s after LAND, "
              f"{math.dist(v.pos()[:2], goal[:2]):.2f} m from the point")
        figures.update(land_s=t_land, land_offset_m=math.dist(v.pos()[:2], goal[:2]),
                       landed=True)
    except ClientError as exc:
        print(f"FAIL: {exc}")
        figures.update(error=str(exc), error_kind=type(exc).__name__)
        save_plot(args.plot, v.track, None)
        return 1
    save_plot(args.plot, v.track, (target, args.hold))
    ok = max_err <= args.tolerance
    figures["pass"] = ok
    print(f"{'PASS' if ok else 'FAIL'}: hover error {max_err:.3f} m "
          f"({'<=' if ok else '>'} {args.tolerance:g} m)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
