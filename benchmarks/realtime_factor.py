#!/usr/bin/env python3
"""Real-time factor of a 60 s hover at --speedup 0 with the full stack, and where a step's time goes.

Starts `simbridge` and `autopilot` as two processes (exactly what `sitl` does, but with the
autopilot's per-stage profile switched on), flies GUIDED take-off to 10 m over MAVLink with
pymavlink, then measures simulated seconds per wall second over a 60 s hover. Prints:
  - the real-time factor (target >= 20x on the 2-core reference machine),
  - the autopilot's microseconds per frame per stage (physics = waiting for simbridge's answer,
    which includes simbridge's own step, its JSON encoding and both UDP hops).

    python benchmarks/realtime_factor.py [--hover 60] [--airframe os4] [--estimator ekf|truth|both]

`--estimator both` flies truth then the EKF back to back (the machine is shared: compare within
one run) and prints both factors and the EKF's cost per step (the 'estimator' stage).
`--tree OLD --tree NEW [--repeat N]` flies the same with each source tree on PYTHONPATH,
alternating (e.g. a `git worktree` of an older commit against this checkout), and prints the
factors side by side.
"""
from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run(args, estimator: str, tree: str | None = None) -> dict:
    gcs_port = free_udp_port()
    phys_port = 9002 + 10 * args.instance
    tmp = Path(tempfile.mkdtemp(prefix="rtf-"))
    prof = tmp / "profile.json"
    py = sys.executable
    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = str(Path(tree).resolve())
    sim_log = open(tmp / "simbridge.log", "w")
    sim = subprocess.Popen([py, "-m", "simbridge.cli", "--airframe", args.airframe,
                            "--port", str(phys_port)], stderr=sim_log, env=env)
    autop = subprocess.Popen([py, "-m", "autopilot.cli", "--airframe", args.airframe,
                              "--speedup", "0", "--physics", f"127.0.0.1:{phys_port}",
                              "--mavlink", f"udpout:127.0.0.1:{gcs_port}",
                              "--state-dir", str(tmp / "state"), "--profile-out", str(prof)],
                             env=env)
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=254)
    try:
        m.wait_heartbeat(timeout=30)

        def wait(cond, timeout=60.0):
            t0 = time.monotonic()
            while time.monotonic() - t0 < timeout:
                msg = m.recv_match(blocking=True, timeout=0.2)
                if msg is not None and cond(msg):
                    return msg
            raise RuntimeError("timeout")

        est = {"truth": 10, "ekf": 3, "complementary": 0}[estimator]
        for _ in range(5):
            m.mav.param_set_send(m.target_system, 1, b"AHRS_EKF_TYPE", est, 2)
            pv = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=1,
                              condition='PARAM_VALUE.param_id=="AHRS_EKF_TYPE"')
            if pv is not None and int(pv.param_value) == est:
                break
        time.sleep(0.5)
        wait(lambda x: x.get_type() == "SYS_STATUS" and
             x.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK)
        m.set_mode("GUIDED")
        wait(lambda x: x.get_type() == "HEARTBEAT" and x.custom_mode == 4)
        m.mav.command_long_send(m.target_system, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        wait(lambda x: x.get_type() == "COMMAND_ACK" and x.command == 400)
        m.mav.command_long_send(m.target_system, 1, 22, 0, 0, 0, 0, 0, 0, 0, 10.0)
        wait(lambda x: x.get_type() == "COMMAND_ACK" and x.command == 22)
        msg = wait(lambda x: x.get_type() == "GLOBAL_POSITION_INT" and x.relative_alt > 9900)
        t_sim0, t_wall0 = msg.time_boot_ms / 1000.0, time.perf_counter()
        msg = wait(lambda x: x.get_type() == "GLOBAL_POSITION_INT"
                   and x.time_boot_ms / 1000.0 - t_sim0 >= args.hover, timeout=args.hover * 10)
        t_sim1, t_wall1 = msg.time_boot_ms / 1000.0, time.perf_counter()
        alt = msg.relative_alt / 1000.0
    finally:
        autop.terminate()
        try:
            autop.wait(10)
        except subprocess.TimeoutExpired:
            autop.kill()
        sim.terminate()
        sim.wait(5)
        m.close()
    rtf = (t_sim1 - t_sim0) / (t_wall1 - t_wall0)
    print(f"[{estimator}] hover {t_sim1 - t_sim0:.1f} s simulated in {t_wall1 - t_wall0:.2f} s wall "
          f"(altitude at end {alt:.2f} m)")
    print(f"[{estimator}] real-time factor: {rtf:.1f}x  (target >= 20x)")
    out = {"rtf": rtf, "estimator_us": float("nan"), "loop_us": float("nan"),
           "stages_us": float("nan")}
    if prof.exists():
        p = json.loads(prof.read_text())
        per = p["stage_us_per_frame"]
        wall = p["wall_us_per_frame"]
        idle = per.get("est_idle", 0.0)
        out["estimator_us"] = per.get("estimator", float("nan")) + idle
        out["loop_us"] = wall
        out["stages_us"] = sum(per.get(k, 0.0) for k in ("estimator", "commander", "controller",
                                                           "allocator"))
        print(f"[{estimator}] estimator: {out['estimator_us']:.1f} us per step (AHRS_EKF_TYPE {est}, "
              f"mean over the run) = update() {per.get('estimator', float('nan')):.1f} us + "
              f"{idle:.1f} us deferred (covariance prediction, fusions) done in the overlap (est_idle)")
        print(f"[{estimator}] autopilot loop over the whole run (boot, take-off, hover): "
              f"{p['frames']} frames at {p['frame_rate_hz']} Hz, {wall:.1f} us wall per frame = "
              f"{1e6 / wall / p['frame_rate_hz']:.1f}x real time")
        print("  stage        us/frame  (physics = waiting for simbridge's answer; overlap = MAVLink"
              " links and log writing, done while simbridge steps)")
        for k, v in sorted(per.items(), key=lambda kv: -kv[1]):
            print(f"  {k:11s} {v:8.1f}")
    sim_log.close()
    for line in (tmp / "simbridge.log").read_text().splitlines():
        if "stopped at" in line:
            own = [p for p in line.replace(";", ",").split(", ") if "us per stepped frame" in p]
            print("  simbridge's own work: " + (own[0] if own else line))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--hover", type=float, default=60.0, help="simulated hover seconds")
    ap.add_argument("--airframe", default="os4")
    ap.add_argument("--instance", type=int, default=37)
    ap.add_argument("--estimator", choices=("ekf", "truth", "complementary", "both"),
                    default="ekf", help="AHRS_EKF_TYPE for the run (set over MAVLink before "
                    "arming); both = truth then ekf (default ekf, the vehicle's default)")
    ap.add_argument("--tree", action="append", default=[],
                    help="source tree to run (PYTHONPATH); give two or more to compare them")
    ap.add_argument("--repeat", type=int, default=1, help="rounds over the --tree list")
    args = ap.parse_args()
    if args.tree:
        est = "ekf" if args.estimator == "both" else args.estimator
        res: dict[str, list[dict]] = {t: [] for t in args.tree}
        for _ in range(args.repeat):
            for t in args.tree:
                print(f"--- tree {t}")
                res[t].append(run(args, est, t))
        for t, rs in res.items():
            f = [r["rtf"] for r in rs]
            loop = ", ".join(f"{r['loop_us']:.1f}" for r in rs)
            stages = ", ".join(f"{r['stages_us']:.1f}" for r in rs)
            print(f"tree {t}: real-time factor {', '.join(f'{x:.1f}x' for x in f)} "
                  f"(mean {sum(f) / len(f):.1f}x); loop {loop} us/frame; autopilot stages "
                  f"(estimator+commander+controller+allocator) {stages} us/frame")
        return 0
    if args.estimator != "both":
        run(args, args.estimator)
        return 0
    a = run(args, "truth")
    b = run(args, "ekf")
    print(f"one run: truth {a['rtf']:.1f}x, ekf {b['rtf']:.1f}x (ratio {b['rtf'] / a['rtf']:.2f}); "
          f"estimator stage truth {a['estimator_us']:.1f} us, ekf {b['estimator_us']:.1f} us per step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
