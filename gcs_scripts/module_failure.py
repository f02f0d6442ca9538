#!/usr/bin/env python3
"""Seed 000's claim and future work: one rotor module fails in hover; the allocation
redistributes over the other three, the vehicle keeps station and lands. Over MAVLink only.

    sitl --airframe biotetra_rtk &          # or biotetra (0.3 m GPS): both pass
    python gcs_scripts/module_failure.py --module 2 --plot module_failure.png

Steps: SIM_FAULT_ENABLE = 1 (MAV_CMD_INJECT_FAILURE is refused otherwise), GUIDED, arm, take off
to --alt, hover --before s, fail the motor of --module (MAV_CMD_INJECT_FAILURE:
FAILURE_UNIT_SYSTEM_MOTOR, FAILURE_TYPE_OFF, instance = module), keep station --after s, LAND.
Prints the largest deviation from the hover point after the failure and how the landing went;
exits 0 when the deviation stayed within --max-error and the vehicle landed and disarmed.
"""
from __future__ import annotations

import math
import sys
import time

from gcs_scripts import script_parser
from gcs_scripts import omni_link as omni
from gcs_scripts.omni_link import MAV, Fail, add_common_args, connect, plt_or_none, save_figure


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    add_common_args(ap)
    ap.add_argument("--module", type=int, default=1, choices=(1, 2, 3, 4),
                    help="the module whose motor fails")
    ap.add_argument("--alt", type=float, default=2.0, help="hover height above home, m")
    ap.add_argument("--before", type=float, default=5.0, help="hover before the failure, s")
    ap.add_argument("--after", type=float, default=10.0,
                    help="station keeping after the failure, s (then LAND)")
    ap.add_argument("--max-error", type=float, default=0.3,
                    help="pass limit on the deviation from the hover point after the failure, m")
    args = ap.parse_args(argv)
    v = connect(args, "module_failure")
    if v is None:
        return 1
    wall0 = time.time()
    try:
        home, hold = omni.start(v, args.estimator, args.alt,
                             {"SIM_FAULT_ENABLE": (1, MAV.MAV_PARAM_TYPE_INT8)})
        omni.hold(v, args.before, hold)
        t_fail = v.t_sim
        v.command(MAV.MAV_CMD_INJECT_FAILURE, MAV.FAILURE_UNIT_SYSTEM_MOTOR, MAV.FAILURE_TYPE_OFF,
                  args.module)
        print(f"  motor of module {args.module} failed at t = {t_fail:.1f} s")
        omni.hold(v, args.after, hold)
        after = [(t - t_fail, math.dist((n, e, d), hold)) for t, n, e, d in v.track
                 if t >= t_fail]
        dev = max(e for _, e in after)
        print(f"  kept station within {dev:.3f} m for {args.after:g} s after the failure")
        t_land = v.land()
        touchdown = math.dist(v.pos()[:2], hold[:2])
        print(f"  landed and disarmed {t_land:.1f} s after LAND, {touchdown:.2f} m from the point")
    except Fail as exc:
        print(f"FAIL: {exc}")
        omni.save_video(args, v, wall0)
        return 1
    omni.save_video(args, v, wall0)
    save_plot(args.plot, v.track, t_fail, hold)
    ok = dev <= args.max_error
    print(f"{'PASS' if ok else 'FAIL'}: deviation {dev:.3f} m "
          f"({'<=' if ok else '>'} {args.max_error:g} m), landed")
    return 0 if ok else 1


def save_plot(path, track, t_fail, hold) -> None:
    plt = plt_or_none() if path else None
    if plt is None or not track:
        return
    t = [s[0] - t_fail for s in track]
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for k, name in enumerate(("north", "east")):
        ax[0].plot(t, [s[1 + k] - hold[k] for s in track], label=name)
    ax[0].set_ylabel("deviation from hover point [m]")
    ax[0].legend()
    ax[1].plot(t, [-s[3] for s in track])
    ax[1].set_ylabel("altitude above origin [m]")
    ax[1].set_xlabel("time since the failure [s]")
    for a in ax:
        a.axvline(0.0, color="red", ls=":")
    save_figure(fig, path, "module_failure.py: one module's motor off in hover, then LAND")


if __name__ == "__main__":
    sys.exit(main())
