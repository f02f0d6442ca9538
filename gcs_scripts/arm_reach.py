#!/usr/bin/env python3
"""Seed 001 Fig. 2-3: the hexarm's reaching manoeuvre over MAVLink, with Prop. 2 and the baseline.

    sitl --airframe hexarm_ideal --speedup 0 &          # truth state, ideal motors, unsaturated arm
    sitl-arm-reach --plot reach                         # reach_states.png, reach_inputs.png, reach_V.png
    sitl-arm-reach --video reach.mp4                    # and the video of the flight (docs/render.md)

The manoeuvre (HEXARM_NOTES 1.9, sized to Fig. 3's axes): from a hover with the tip hanging
slightly forward, d0 = tip - CoM = (0.1, 0, 0.40) m NED (a tip target from the hanging arm: the
IK takes the elbow branch r2 < 0 of Fig. 3, ARM_IK_ELBOW = -1), the CoM moves by (1.8, 0.9, 0) m
and the tip to d1 = (0, 0.35, 0.25) m from the CoM (0.40 m sideways from the base centre, beyond
the 0.27 m propeller disk, 0.52 m from it; the 90 deg change of reach direction turns the
vehicle), both as 7th-order rest-to-rest references over ARM_MOVE_T = 2 s made by the vehicle's
controller. The notes' d1 = (0, 0.45, 0.05) cannot be held on this Y6 at the end: it puts the
system CoM 0.086 m ahead of the base centre, past the front rotors (x = 0.0855 m), so no set of
positive rotor thrusts balances the pitch moment about the CoM (the rear rotors hit MOT_SPIN_MIN
and the vehicle is lost right after the move); d1 here leaves the CoM 0.051 m forward (rear
rotors at ~0.8 N each in the final hover). Over MAVLink only: the CoM target is a GUIDED
SET_POSITION_TARGET_LOCAL_NED (a step within ARM_STEP_MAX reaches the controller as a step), the
tip target the same message addressed to the arm component (compid 140, MAV_FRAME_LOCAL_NED).
Run once with ARM_COUPLING = 1 (Prop. 2) and once with ARM_COUPLING = 0 (the baseline), in one
flight: after the first run the vehicle flies back, switches the law and settles.

Measured from the telemetry (docs/mavlink.md "Arm"), each sample pairing what the vehicle reports
at one time stamp: CoM error = LOCAL_POSITION_NED (the CoM) - POSITION_TARGET_LOCAL_NED (the CoM
reference x_d(t)); tip error = TIP_* - TIP_SP_* (NAMED_VALUE_FLOAT from 140), max and RMS over the
move and 1 s after it; final errors against the commanded end points; the final tip distance from
the base centre (TIP_DIST); the input ranges (THRUST, TAU_*, ARM_T1/2); V (LYAP_V). Exits 0 only
when the Prop. 2 run meets issue #10's bounds: CoM error <= 2 mm, tip error <= 3 mm, tip >= 0.45 m
from the base centre at the end, inputs inside Fig. 3's ranges.
"""
from __future__ import annotations

import math
import sys
import time

from gcs_scripts import script_parser
from gcs_scripts.client import M, ClientError, NoHeartbeat, Vehicle
from gcs_scripts.video import add_video_args, save_video

ARM = 140                                   # MAV_COMP_ID_SERVO1: the arm component
D0 = (0.1, 0.0, 0.40)                       # tip - CoM at the start, m NED (hanging, forward)
D1 = (0.0, 0.35, 0.25)                      # ... at the end (reaching sideways, hoverable)
MOVE = (1.8, 0.9, 0.0)                      # CoM displacement, m NED
FIG3 = {"THRUST": (11.0, 13.0), "TAU_X": (-2.0, 2.0), "TAU_Y": (-2.0, 2.0), "TAU_Z": (-2.0, 2.0),
        "ARM_T1": (-2.0, 2.0), "ARM_T2": (-1.0, 0.0)}      # Fig. 3's input axes
BOUNDS = {"com_max": 0.002, "tip_max": 0.003, "tip_dist": 0.45}
FAST_HZ = 200.0                             # above the vehicle's service rate: every tick
NAMES = ("ARM_R1", "ARM_R2", "ARM_R1_SP", "ARM_R2_SP", "TIP_X", "TIP_Y", "TIP_Z", "TIP_SP_X",
         "TIP_SP_Y", "TIP_SP_Z", "TIP_DIST", "LYAP_V", "THRUST", "TAU_X", "TAU_Y", "TAU_Z",
         "ARM_T1", "ARM_T2")


def septic(tau: float) -> float:
    """Rest-to-rest 7th-order profile s(tau), tau in [0, 1] (the vehicle's reference shape)."""
    t = min(1.0, max(0.0, tau))
    return t ** 4 * (35.0 - 84.0 * t + 70.0 * t * t - 20.0 * t ** 3)


class Recorder:
    """Everything the vehicle streams, by time stamp (ms): LOCAL_POSITION_NED, the CoM
    reference, ATTITUDE, the arm's NAMED_VALUE_FLOATs."""

    def __init__(self):
        self.on = False
        self.by_t: dict[int, dict] = {}

    def __call__(self, msg) -> None:
        if not self.on:
            return
        t = msg.get_type()
        if t == "LOCAL_POSITION_NED":
            self._at(msg)["pos"] = (msg.x, msg.y, msg.z)
            self._at(msg)["vel"] = (msg.vx, msg.vy, msg.vz)
        elif t == "POSITION_TARGET_LOCAL_NED":
            self._at(msg)["ref"] = (msg.x, msg.y, msg.z)
        elif t == "ATTITUDE":
            self._at(msg)["att"] = (msg.roll, msg.pitch, msg.yaw)
        elif t == "NAMED_VALUE_FLOAT" and msg.get_srcComponent() == ARM:
            name = msg.name if isinstance(msg.name, str) else msg.name.decode()
            self._at(msg)[name.rstrip("\0")] = msg.value

    def _at(self, msg) -> dict:
        return self.by_t.setdefault(int(msg.time_boot_ms), {})

    def samples(self, t0: float, t1: float) -> list[tuple[float, dict]]:
        return [(ms / 1000.0 - t0, d) for ms, d in sorted(self.by_t.items())
                if t0 <= ms / 1000.0 <= t1]


def _vec(d: dict, prefix: str):
    try:
        return (d[prefix + "X"], d[prefix + "Y"], d[prefix + "Z"])
    except KeyError:
        return None


def _add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def _stats(errs):
    if not errs:
        return math.nan, math.nan
    return max(errs), math.sqrt(sum(e * e for e in errs) / len(errs))


def fly_start(v: Vehicle, alt: float):
    """Streams, GUIDED, arm, take off; returns the hover CoM target."""
    for mid in (M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
                M.MAVLINK_MSG_ID_ATTITUDE):
        v.set_rate(mid, FAST_HZ)
    v.set_rate(M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, FAST_HZ, component=ARM)
    v.set_param("ARM_MOVE_T", 2.0)
    return v.guided_takeoff(alt, tol=0.02)[1]


def settle(v: Vehicle, com, tip, seconds: float) -> None:
    v.send_position_target(com)
    v.send_position_target(tip, component=ARM)
    v.sleep_sim(seconds)


def pose_joints(v: Vehicle, r, seconds: float) -> None:
    """DO_SET_ACTUATOR to the arm: joints at r [rad], normalized over ARM_Jj_MIN..MAX."""
    lo1, hi1 = v.read_param("ARM_J1_MIN"), v.read_param("ARM_J1_MAX")
    lo2, hi2 = v.read_param("ARM_J2_MIN"), v.read_param("ARM_J2_MAX")
    n1 = (2.0 * r[0] - (lo1 + hi1)) / (hi1 - lo1)
    n2 = (2.0 * r[1] - (lo2 + hi2)) / (hi2 - lo2)
    v.command(M.MAV_CMD_DO_SET_ACTUATOR, n1, n2, math.nan, math.nan, math.nan, math.nan, 0,
              component=ARM)
    v.sleep_sim(seconds)


def run(v: Vehicle, rec: Recorder, coupling: int, start, settle_s: float) -> dict:
    """One manoeuvre with ARM_COUPLING = coupling from a hover at `start`; its figures. The arm
    is first hung (joints 0) and then given the tip target d0: from the straight elbow the IK
    takes the ARM_IK_ELBOW branch (-1: r2 < 0, Fig. 3's) and keeps it along the manoeuvre."""
    name = "Prop. 2" if coupling else "baseline"
    v.set_param("ARM_COUPLING", coupling, M.MAV_PARAM_TYPE_INT8)
    v.send_position_target(start)
    pose_joints(v, (0.0, 0.0), 3.0)
    settle(v, start, _add(start, D0), settle_s)
    end = _add(start, MOVE)
    tip_end = _add(end, D1)
    print(f"  {name}: CoM {start[0]:.2f}, {start[1]:.2f}, {start[2]:.2f} -> "
          f"{end[0]:.2f}, {end[1]:.2f}, {end[2]:.2f} m, tip to {D1} m from the CoM, 2 s")
    rec.on = True
    t0 = v.t_sim
    v.send_position_target(end)                     # the CoM target (a step, ARM_STEP_MAX)
    v.send_position_target(tip_end, component=ARM)  # the tip target (LOCAL_NED)
    v.sleep_sim(3.0)
    rec.on = False
    s = rec.samples(t0, t0 + 3.0)
    return figures(name, s, start, end, tip_end)


def figures(name, s, start, end, tip_end) -> dict:
    com_e, tip_e, ref_dev = [], [], []
    ranges: dict[str, list[float]] = {k: [math.inf, -math.inf] for k in FIG3}
    last: dict = {}
    t_move = None
    for t, d in s:
        if "pos" in d and "ref" in d:
            com_e.append(math.dist(d["pos"], d["ref"]))
            if t_move is None and math.dist(d["ref"], start) > 1e-4:
                t_move = t
        tip, tsp = _vec(d, "TIP_"), _vec(d, "TIP_SP_")
        if tip is not None and tsp is not None:
            tip_e.append(math.dist(tip, tsp))
        for k, r in ranges.items():
            if k in d:
                r[0], r[1] = min(r[0], d[k]), max(r[1], d[k])
        for k in ("pos", "ref", "TIP_DIST", "LYAP_V"):
            if k in d:
                last[k] = d[k]
        tip = _vec(d, "TIP_")
        if tip is not None:
            last["tip"] = tip
    # the reported reference against a 2 s septic, its start time fitted (0.5 ms grid)
    refs = [(t, d["ref"]) for t, d in s if "ref" in d]
    if t_move is not None and refs:
        def dev(t_start):
            return max(math.dist(r, tuple(a + (b - a) * septic((t - t_start) / 2.0)
                                          for a, b in zip(start, end))) for t, r in refs)
        ref_dev.append(min(dev(t_move - 0.0005 * k) for k in range(0, 300)))
    cmax, crms = _stats(com_e)
    tmax, trms = _stats(tip_e)
    move_c = [math.dist(d["pos"], d["ref"]) for t, d in s if t <= 2.0 and "pos" in d
              and "ref" in d]
    move_t = [math.dist(_vec(d, "TIP_"), _vec(d, "TIP_SP_")) for t, d in s if t <= 2.0
              and _vec(d, "TIP_") and _vec(d, "TIP_SP_")]
    V = [d["LYAP_V"] for _, d in s if "LYAP_V" in d]
    f = {"name": name, "samples": s, "com_max": cmax, "com_rms": crms, "tip_max": tmax,
         "tip_rms": trms, "ranges": ranges,
         "com_final": math.dist(last.get("pos", (math.nan,) * 3), end),
         "tip_final": math.dist(last.get("tip", (math.nan,) * 3), tip_end),
         "tip_dist": last.get("TIP_DIST", math.nan), "V_max": max(V) if V else math.nan,
         "V_end": V[-1] if V else math.nan, "ref_dev": max(ref_dev) if ref_dev else math.nan,
         "n": len(com_e)}
    print(f"    CoM error  max {cmax * 1000:8.3f} mm  RMS {crms * 1000:8.3f} mm  "
          f"final {f['com_final'] * 1000:.3f} mm  ({len(com_e)} samples)")
    print(f"    tip error  max {tmax * 1000:8.3f} mm  RMS {trms * 1000:8.3f} mm  "
          f"final {f['tip_final'] * 1000:.3f} mm  ({len(tip_e)} samples)")
    print(f"    during the move (0-2 s): CoM max {_stats(move_c)[0] * 1000:.3f} mm, tip max "
          f"{_stats(move_t)[0] * 1000:.3f} mm")
    print(f"    tip {f['tip_dist']:.3f} m from the base centre at the end; reference vs a 2 s "
          f"septic: {f['ref_dev'] * 1000:.2f} mm")
    print("    inputs: " + ", ".join(f"{k} {lo:.3f}..{hi:.3f}" for k, (lo, hi) in ranges.items()))
    if V:
        print(f"    V: max {f['V_max']:.3g}, end {f['V_end']:.3g}")
    return f


def check(f) -> list[str]:
    """What the Prop. 2 run misses of issue #10's bounds (empty: all met)."""
    bad = []
    if not f["com_max"] <= BOUNDS["com_max"]:
        bad.append(f"CoM error {f['com_max'] * 1000:.3f} mm > {BOUNDS['com_max'] * 1000:g} mm")
    if not f["tip_max"] <= BOUNDS["tip_max"]:
        bad.append(f"tip error {f['tip_max'] * 1000:.3f} mm > {BOUNDS['tip_max'] * 1000:g} mm")
    if not f["tip_dist"] >= BOUNDS["tip_dist"]:
        bad.append(f"tip {f['tip_dist']:.3f} m from the base centre < {BOUNDS['tip_dist']} m")
    for k, (lo, hi) in f["ranges"].items():
        a, b = FIG3[k]
        if lo < a or hi > b:
            bad.append(f"{k} {lo:.3f}..{hi:.3f} outside Fig. 3's {a:g}..{b:g}")
    return bad


def main(argv=None) -> int:
    ap = script_parser(__doc__.split("\n")[0])
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--alt", type=float, default=3.0, help="hover height of the CoM, m")
    ap.add_argument("--settle", type=float, default=5.0, help="hover before each run, s (sim)")
    ap.add_argument("--plot", default=None, metavar="PREFIX",
                    help="save PREFIX_states.png, PREFIX_inputs.png, PREFIX_V.png")
    ap.add_argument("--wall-timeout", type=float, default=60.0, help="dead-link timeout, s")
    add_video_args(ap)                  # --video, --state-dir, --video-speed (gcs_scripts/video.py)
    args = ap.parse_args(argv)
    v = Vehicle(args.connect, wall_timeout=args.wall_timeout, echo_texts=True)
    print(f"arm_reach: waiting for a vehicle on {args.connect}")
    try:
        v.connect(timeout=args.wall_timeout)
    except NoHeartbeat:
        print("FAIL: no heartbeat")
        return 1
    wall0 = time.time()
    rec = Recorder()
    v.listeners.append(rec)
    try:
        start = fly_start(v, args.alt)
        seed = run(v, rec, 1, start, args.settle)
        base = run(v, rec, 0, start, args.settle + 3.0)
        v.set_param("ARM_COUPLING", 1, M.MAV_PARAM_TYPE_INT8)
        settle(v, start, _add(start, D0), 3.0)
        pose_joints(v, (0.0, 0.0), 3.0)                # hang the arm for the landing
    except ClientError as exc:
        print(f"FAIL: {exc}")
        save_video(args, v, wall0)
        return 1
    finally:
        v.listeners.remove(rec)
    ratio = base["tip_max"] / seed["tip_max"] if seed["tip_max"] > 0 else math.inf
    print(f"  baseline / Prop. 2, tip error max: {ratio:.1f}x "
          f"({base['tip_max'] * 1000:.2f} vs {seed['tip_max'] * 1000:.3f} mm; issue: >= 20x, "
          f">= 30 mm)")
    try:
        print(f"  landed and disarmed {v.land(sim_s=60):.1f} s after LAND")
    except ClientError as exc:
        print(f"  WARNING: landing: {exc}")
    save_video(args, v, wall0)
    if args.plot:
        save_plots(args.plot, seed, base)
    bad = check(seed)
    print("PASS: Prop. 2 within issue #10's bounds" if not bad else "FAIL: " + "; ".join(bad))
    return 0 if not bad else 1


def save_plots(prefix: str, *runs) -> None:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("  (matplotlib not installed: no plots)")
        return
    styles = ("-", "--")

    def series(f, key, i=None):
        t, y = [], []
        for s, d in f["samples"]:
            if key in d:
                t.append(s)
                y.append(d[key] if i is None else d[key][i])
        return t, y
    # states: x, y, z (CoM and x_d), their rates, r1, r2 (and r_d), tip error
    fig, ax = plt.subplots(3, 3, figsize=(13, 9))
    for f, ls in zip(runs, styles):
        for i, lab in enumerate("xyz"):
            t, y = series(f, "pos", i)
            ax[0][i].plot(t, y, ls, label=f"{lab} {f['name']}")
            t, y = series(f, "ref", i)
            ax[0][i].plot(t, y, ":", color="gray")
            ax[0][i].set_title(f"{lab} (CoM, NED) [m]; dotted: {lab}_d")
            t, y = series(f, "vel", i)
            ax[1][i].plot(t, y, ls, label=f["name"])
            ax[1][i].set_title(f"{lab}dot [m/s]")
        for j, key in enumerate(("ARM_R1", "ARM_R2")):
            t, y = series(f, key)
            ax[2][j].plot(t, y, ls, label=f["name"])
            t, y = series(f, key + "_SP")
            ax[2][j].plot(t, y, ":", color="gray")
            ax[2][j].set_title(f"r{j + 1} [rad]; dotted: r{j + 1}_d")
        t = [s for s, d in f["samples"] if _vec(d, "TIP_") and _vec(d, "TIP_SP_")]
        e = [max(1e-7, math.dist(_vec(d, "TIP_"), _vec(d, "TIP_SP_"))) * 1000
             for s, d in f["samples"] if _vec(d, "TIP_") and _vec(d, "TIP_SP_")]
        ax[2][2].semilogy(t, e, ls, label=f["name"])
        ax[2][2].set_title("tip error [mm]")
    for a in ax.flat:
        a.set_xlabel("t [s]")
        a.legend(fontsize=7)
    _save(plt, fig, f"{prefix}_states.png", "arm_reach.py: seed 001 Fig. 3, states")
    # inputs: u, tau_x, tau_y, tau_z, tau_r1, tau_r2
    fig, ax = plt.subplots(2, 3, figsize=(13, 6))
    for f, ls in zip(runs, styles):
        for a, key, unit in zip(ax.flat, ("THRUST", "TAU_X", "TAU_Y", "TAU_Z", "ARM_T1",
                                          "ARM_T2"),
                                ("u [N]", "tau_x [N m]", "tau_y [N m]", "tau_z [N m]",
                                 "tau_r1 [N m]", "tau_r2 [N m]")):
            t, y = series(f, key)
            a.plot(t, y, ls, label=f["name"])
            a.set_title(unit)
            a.axhspan(*FIG3[key], color="green", alpha=0.05)
    for a in ax.flat:
        a.set_xlabel("t [s]")
        a.legend(fontsize=7)
    _save(plt, fig, f"{prefix}_inputs.png", "arm_reach.py: seed 001 Fig. 3, inputs "
          "(shaded: Fig. 3's axis ranges)")
    fig, a = plt.subplots(1, 1, figsize=(7, 4))
    t, y = series(runs[0], "LYAP_V")
    a.semilogy(t, [max(1e-9, x) for x in y], label=runs[0]["name"])
    a.set_xlabel("t [s]")
    a.set_ylabel("V")
    a.legend()
    _save(plt, fig, f"{prefix}_V.png", "arm_reach.py: Lyapunov function V (Prop. 2)")


def _save(plt, fig, path, title) -> None:
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"  plot saved to {path}")


if __name__ == "__main__":
    sys.exit(main())
