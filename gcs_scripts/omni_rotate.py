#!/usr/bin/env python3
"""Seed 000 Sec. V-A (Fig. 5-6): a full 360 deg turn about the body Y axis while holding
position, in one continuous target path (the seed needed six sub-targets), over MAVLink only.

    sitl --airframe biotetra_rtk &          # EKF on 1 cm GNSS; biotetra: 0.3 m GPS
    python gcs_scripts/omni_rotate.py --plot omni_rotate.png

Steps: GUIDED, arm, take off to --alt, then stream a fixed position target and an attitude
target q(t) = q_yaw * R_Y(theta(t)) with theta a smooth 0 -> 360 deg profile over --duration s
(SET_ATTITUDE_TARGET with its body rates as feed-forward, thrust ignored), hold level for a
few seconds, land. Prints the maximum position deviation during the turn and the attitude
error (max, RMS) against the target; exits 0 when the position stayed within --max-pos-error.
"""
from __future__ import annotations

import math
import sys
import time

from gcs_scripts import script_parser
from gcs_scripts import omni_link as omni
from gcs_scripts.omni_link import (Fail, add_common_args, connect, plt_or_none, quat_angle,
                                   quat_mul, save_figure)


def profile(s: float, duration: float) -> tuple[float, float]:
    """Smoothstep 0 -> 2 pi over `duration`: (angle, rate)."""
    x = min(max(s / duration, 0.0), 1.0)
    return 2 * math.pi * (3 * x * x - 2 * x ** 3), 2 * math.pi * (6 * x - 6 * x * x) / duration


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    add_common_args(ap)
    ap.add_argument("--alt", type=float, default=1.5, help="hover height above home, m")
    ap.add_argument("--duration", type=float, default=20.0, help="time for the full turn, s")
    ap.add_argument("--max-pos-error", type=float, default=None,
                    help="pass limit on the position deviation, m (default: 0.05 with the truth "
                         "estimator or RTK-class GNSS; 0.5 x EKF_GPS_P_NOISE with a coarser GPS)")
    args = ap.parse_args(argv)
    v = connect(args, "omni_rotate")
    if v is None:
        return 1
    wall0 = time.time()
    rec = []                      # (s, pos, q_target)
    try:
        home, hold = omni.start(v, args.estimator, args.alt)
        args.max_pos_error = omni.pass_limit(v, args.max_pos_error, 0.05, 0.5,
                                             "the position deviation")
        omni.hold(v, 3.0, hold)
        q0 = v.attitude_q()
        yaw = math.atan2(2 * (q0[0] * q0[3] + q0[1] * q0[2]), 1 - 2 * (q0[2] ** 2 + q0[3] ** 2))
        q_yaw = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        t0 = v.t_sim
        end = args.duration + 3.0

        def on_pos(t, pos):
            s = t - t0
            if s < 0 or s > end:
                return
            ang, rate = profile(s, args.duration)
            q = quat_mul(q_yaw, (math.cos(ang / 2), 0.0, math.sin(ang / 2), 0.0))
            rec.append((s, pos, q))
            v.send_position_target(hold, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), t_sim=t)
            v.send_attitude_target(q, (0.0, rate, 0.0), t_sim=t)
        listener = omni.on_position(on_pos)
        v.listeners.append(listener)
        print(f"  turning 360 deg about body Y in {args.duration:g} s")
        v.wait(lambda: v.t_sim - t0 > end, "the turn", sim_s=end + 30)
        v.listeners.remove(listener)
        print(f"  landed and disarmed {v.land():.1f} s after LAND")
    except Fail as exc:
        print(f"FAIL: {exc}")
        omni.save_video(args, v, wall0)
        return 1
    omni.save_video(args, v, wall0)
    if not rec:
        print("FAIL: no samples")
        return 1
    pos_err = [(s, math.dist(p, hold)) for s, p, _ in rec]
    att = []
    qs = v.q_track
    j = 0
    for s, _, qt in rec:           # pair each target with the attitude report of the same time
        t = s + t0
        while j + 1 < len(qs) and qs[j + 1][0] <= t:
            j += 1
        if qs and abs(qs[j][0] - t) < 0.03:
            att.append((s, quat_angle(qs[j][1], qt)))
    pmax = max(e for _, e in pos_err)
    amax = max((a for _, a in att), default=math.nan)
    arms = math.sqrt(sum(a * a for _, a in att) / len(att)) if att else math.nan
    print(f"  position held within {pmax * 100:.2f} cm (max) during the turn")
    print(f"  attitude error: max {math.degrees(amax):.2f} deg, RMS {math.degrees(arms):.2f} deg "
          f"over {len(att)} samples")
    save_plot(args.plot, rec, pos_err, att, args.duration)
    ok = pmax <= args.max_pos_error
    print(f"{'PASS' if ok else 'FAIL'}: position within {pmax * 100:.2f} cm "
          f"({'<=' if ok else '>'} {args.max_pos_error * 100:g} cm)")
    return 0 if ok else 1


def save_plot(path, rec, pos_err, att, duration) -> None:
    plt = plt_or_none() if path else None
    if plt is None:
        return
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    ax[0].plot([r[0] for r in rec], [math.degrees(profile(r[0], duration)[0]) for r in rec])
    ax[0].set_ylabel("target turn about Y [deg]")
    ax[1].plot([s for s, _ in att], [math.degrees(a) for _, a in att])
    ax[1].set_ylabel("attitude error [deg]")
    ax[2].plot([s for s, _ in pos_err], [e * 100 for _, e in pos_err])
    ax[2].set_ylabel("position deviation [cm]")
    ax[2].set_xlabel("t [s]")
    save_figure(fig, path, "omni_rotate.py: 360 deg about body Y, holding position (seed 000 Fig. 5-6)")


if __name__ == "__main__":
    sys.exit(main())
