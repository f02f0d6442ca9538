#!/usr/bin/env python3
"""Seed 000 Sec. V-B: the "8" of eq. (29) at level attitude, over MAVLink only, with figures.

    sitl --airframe biotetra_ideal &                 # the seed's ideal actuators
    python gcs_scripts/figure8.py --estimator truth --plot figure8.png
    sitl --airframe biotetra_rtk &                   # real actuators, EKF on 1 cm GNSS
    python gcs_scripts/figure8.py

Eq. (29) in the seed's z-up frame: x = 0.5 sin(0.135 t), y = 0.7 sin(0.27 t), z = 1 m, level
(omega_d = 0), from the initial state of eq. (30) (at the origin, level: on the ground at home).
In NED: north = x, east = -y (the seed's y points left), down = -(1 m) above home.
Steps: GUIDED, arm, take off to 1 m (eq. 30 -> 29's z), then for --periods periods of the 8
(one is 2 pi / 0.135 = 46.5 s) stream position + velocity + acceleration targets
(SET_POSITION_TARGET_LOCAL_NED, stamped with the vehicle time they are for) and a level
attitude (SET_ATTITUDE_TARGET, rates and thrust ignored), then land.
Prints the maximum and RMS position error after --skip seconds (the initial transient: the 8
starts with a velocity step), as the vehicle reports it (LOCAL_POSITION_NED: the estimate; with
the truth estimator that is the true position). Exits 0 when the maximum is within --max-error.
"""
from __future__ import annotations

import math
import sys
import time

from gcs_scripts import script_parser
from gcs_scripts import omni_link as omni
from gcs_scripts.omni_link import Fail, add_common_args, connect, plt_or_none, save_figure

WX, WY, AX, AY, Z = 0.135, 0.27, 0.5, 0.7, 1.0


def eight(t: float):
    """Eq. (29) and its derivatives, NED (north = x, east = -y)."""
    x, vx, ax = AX * math.sin(WX * t), AX * WX * math.cos(WX * t), -AX * WX ** 2 * math.sin(WX * t)
    y, vy, ay = AY * math.sin(WY * t), AY * WY * math.cos(WY * t), -AY * WY ** 2 * math.sin(WY * t)
    return (x, -y), (vx, -vy), (ax, -ay)


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    add_common_args(ap)
    ap.add_argument("--periods", type=float, default=1.0,
                    help="periods of the 8 to fly (one is 46.5 s)")
    ap.add_argument("--skip", type=float, default=10.0, help="initial transient excluded, s")
    ap.add_argument("--max-error", type=float, default=None,
                    help="pass limit on the max, m (default: 0.02 with the truth estimator or "
                         "RTK-class GNSS; 0.5 x EKF_GPS_P_NOISE with a coarser GPS)")
    args = ap.parse_args(argv)
    v = connect(args, "figure8")
    if v is None:
        return 1
    wall0 = time.time()
    rec = []                       # (t, pos, desired)
    try:
        home, start = omni.start(v, args.estimator, Z)
        args.max_error = omni.pass_limit(v, args.max_error, 0.02, 0.5, "the max error")
        omni.hold(v, 3.0, start)
        t0 = v.t_sim
        duration = args.periods * 2 * math.pi / WX
        level = (1.0, 0.0, 0.0, 0.0)

        def on_pos(t, pos):
            s = t - t0
            if s < 0 or s > duration:
                return
            (n, e), (vn, ve), (an, ae) = eight(s)
            desired = (start[0] + n, start[1] + e, start[2])
            rec.append((s, pos, desired))
            v.send_position_target(desired, (vn, ve, 0.0), (an, ae, 0.0), t_sim=t)
            v.send_attitude_target(level, t_sim=t)
        listener = omni.on_position(on_pos)
        v.listeners.append(listener)
        print(f"  flying {args.periods:g} period(s) of the 8 ({duration:.1f} s)")
        v.send_position_target(start, (AX * WX, -AY * WY, 0.0), (0.0, 0.0, 0.0), t_sim=t0)
        v.wait(lambda: v.t_sim - t0 > duration, "the 8", sim_s=duration + 30)
        v.listeners.remove(listener)
        omni.hold(v, 2.0, start)
        print(f"  landed and disarmed {v.land():.1f} s after LAND")
    except Fail as exc:
        print(f"FAIL: {exc}")
        omni.save_video(args, v, wall0)
        return 1
    omni.save_video(args, v, wall0)
    err = [(s, math.dist(p, d)) for s, p, d in rec if s >= args.skip]
    if not err:
        print("FAIL: no samples after the transient")
        return 1
    emax = max(e for _, e in err)
    rms = math.sqrt(sum(e * e for _, e in err) / len(err))
    print(f"  position error after {args.skip:g} s: max {emax * 1000:.3f} mm, "
          f"RMS {rms * 1000:.3f} mm over {len(err)} samples")
    save_plot(args.plot, rec, args.skip)
    ok = emax <= args.max_error
    print(f"{'PASS' if ok else 'FAIL'}: max error {emax * 1000:.3f} mm "
          f"({'<=' if ok else '>'} {args.max_error * 1000:g} mm)")
    return 0 if ok else 1


def save_plot(path, rec, skip) -> None:
    plt = plt_or_none() if path else None
    if plt is None or not rec:
        return
    t = [r[0] for r in rec]
    fig, ax = plt.subplots(2, 2, figsize=(11, 7))
    for k, name in enumerate(("north (x)", "east (-y)")):
        ax[0][k].plot(t, [r[1][k] - rec[0][2][k] + 0 for r in rec], label="vehicle")
        ax[0][k].plot(t, [r[2][k] - rec[0][2][k] for r in rec], "--", label="eq. 29")
        ax[0][k].set_title(name)
        ax[0][k].set_xlabel("t [s]")
        ax[0][k].set_ylabel("m")
        ax[0][k].legend()
    ax[1][0].plot([r[2][1] for r in rec], [r[2][0] for r in rec], "--", label="eq. 29")
    ax[1][0].plot([r[1][1] for r in rec], [r[1][0] for r in rec], label="vehicle")
    ax[1][0].set_xlabel("east [m]")
    ax[1][0].set_ylabel("north [m]")
    ax[1][0].set_aspect("equal")
    ax[1][0].legend()
    ax[1][1].semilogy(t, [max(1e-7, math.dist(r[1], r[2])) * 1000 for r in rec])
    ax[1][1].axvline(skip, ls=":", color="gray", label="transient excluded before")
    ax[1][1].set_xlabel("t [s]")
    ax[1][1].set_ylabel("position error [mm]")
    ax[1][1].legend()
    save_figure(fig, path, "figure8.py: seed 000 eq. 29 at level attitude")


if __name__ == "__main__":
    sys.exit(main())
