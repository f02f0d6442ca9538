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
RTF_CPROFILE=DIR in the environment runs both processes under cProfile (DIR/autopilot.prof,
DIR/simbridge.prof).
`--tree OLD --tree NEW [--repeat N]` flies the same with each source tree on PYTHONPATH,
alternating (e.g. a `git worktree` of an older commit against this checkout), and prints the
factors side by side.

`--table [--airframes os4,biotetra,...] [--offline]` flies every airframe (default: all the
tree's multicopter airframes) with every --tree (default: this checkout) and prints one table
(issue #13): real-time factor, CPU seconds per simulated second of each process (what a
campaign pays; less disturbed by a shared machine than the factor), peak RSS of each process,
start-up (both processes spawned -> first HEARTBEAT at the ground station), the autopilot's and
simbridge's microseconds per frame per stage. `--offline` adds the one-process `OfflineLoop`
factor (no sockets, no MAVLink, no logs) per airframe and tree. A tree that lacks an airframe
shows "-".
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


def _cpu_s(pid: int) -> float:
    """utime + stime of a live process [s] (/proc/PID/stat)."""
    try:
        f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def _peak_rss_mb(pid: int) -> float:
    """VmHWM of a live process [MB]."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0
    except (OSError, ValueError):
        pass
    return float("nan")


def _sim_stages(log_text: str) -> dict:
    """simbridge's own figures from its 'stopped at' line: 'N us per stepped frame' and, from
    trees that print it, '(step A, encode B, recv+send C us)'."""
    out = {}
    for line in log_text.splitlines():
        if "stopped at" not in line:
            continue
        for part in line.replace(";", ",").replace("(", ",").replace(")", ",").split(","):
            w = part.split()
            if "us per stepped frame" in part and w:
                out["total"] = float(w[0])
            elif len(w) >= 2 and w[0] in ("step", "encode", "io", "unpack"):
                try:
                    out[w[0]] = float(w[1])
                except ValueError:
                    pass
    return out


def run(args, estimator: str, tree: str | None = None, airframe: str | None = None) -> dict:
    airframe = airframe or args.airframe
    gcs_port = free_udp_port()
    phys_port = 9002 + 10 * args.instance
    tmp = Path(tempfile.mkdtemp(prefix="rtf-"))
    prof = tmp / "profile.json"
    py = sys.executable
    env = dict(os.environ)
    if tree:
        env["PYTHONPATH"] = str(Path(tree).resolve())
    sim_log = open(tmp / "simbridge.log", "w")
    t_spawn = time.perf_counter()
    # cwd: `python -m` puts the working directory before PYTHONPATH on sys.path, so without it
    # every --tree would run the checkout the benchmark is started from
    cwd = str(Path(tree).resolve()) if tree else None
    cprof = os.environ.get("RTF_CPROFILE")     # a directory: both processes under cProfile
    wrap = (lambda name: ["-m", "cProfile", "-o", str(Path(cprof) / f"{name}.prof")]) if cprof \
        else (lambda name: [])
    sim = subprocess.Popen([py, *wrap("simbridge"), "-m", "simbridge.cli", "--airframe", airframe,
                            "--port", str(phys_port)], stderr=sim_log, env=env, cwd=cwd)
    autop = subprocess.Popen([py, *wrap("autopilot"), "-m", "autopilot.cli", "--airframe", airframe,
                              "--speedup", "0", "--physics", f"127.0.0.1:{phys_port}",
                              "--mavlink", f"udpout:127.0.0.1:{gcs_port}",
                              "--state-dir", str(tmp / "state"), "--profile-out", str(prof)],
                             env=env, cwd=cwd)
    m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{gcs_port}", source_system=254)
    cpu0 = cpu1 = (float("nan"), float("nan"))
    rss = (float("nan"), float("nan"))
    try:
        m.wait_heartbeat(timeout=30)
        startup = time.perf_counter() - t_spawn
        # a ground station's 4 Hz streams (the scenario of issue #13)
        m.mav.request_data_stream_send(m.target_system, 1, mavutil.mavlink.MAV_DATA_STREAM_ALL,
                                       4, 1)

        def wait(cond, timeout=240.0):      # wall s: a shared machine can be slow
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

        def until(send, cond, timeout=240.0):
            """send() every 3 s of wall time until a message satisfies cond (a refused mode or
            arming, e.g. before the EKF has a position, is asked again)."""
            t0 = time.monotonic()
            while time.monotonic() - t0 < timeout:
                send()
                try:
                    return wait(cond, 3.0)
                except RuntimeError:
                    pass
            raise RuntimeError("timeout")
        until(lambda: m.set_mode("GUIDED"),
              lambda x: x.get_type() == "HEARTBEAT" and x.custom_mode == 4)
        until(lambda: m.mav.command_long_send(m.target_system, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0),
              lambda x: x.get_type() == "COMMAND_ACK" and x.command == 400 and x.result == 0)
        until(lambda: m.mav.command_long_send(m.target_system, 1, 22, 0, 0, 0, 0, 0, 0, 0, 10.0),
              lambda x: x.get_type() == "COMMAND_ACK" and x.command == 22 and x.result == 0)
        msg = wait(lambda x: x.get_type() == "GLOBAL_POSITION_INT" and x.relative_alt > 9900)
        t_sim0, t_wall0 = msg.time_boot_ms / 1000.0, time.perf_counter()
        cpu0 = (_cpu_s(autop.pid), _cpu_s(sim.pid))
        msg = wait(lambda x: x.get_type() == "GLOBAL_POSITION_INT"
                   and x.time_boot_ms / 1000.0 - t_sim0 >= args.hover, timeout=args.hover * 10)
        t_sim1, t_wall1 = msg.time_boot_ms / 1000.0, time.perf_counter()
        cpu1 = (_cpu_s(autop.pid), _cpu_s(sim.pid))
        rss = (_peak_rss_mb(autop.pid), _peak_rss_mb(sim.pid))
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
    sim_s = t_sim1 - t_sim0
    out = {"rtf": rtf, "estimator_us": float("nan"), "loop_us": float("nan"),
           "stages_us": float("nan"), "startup_s": startup,
           "cpu_ap": (cpu1[0] - cpu0[0]) / sim_s, "cpu_sim": (cpu1[1] - cpu0[1]) / sim_s,
           "rss_ap": rss[0], "rss_sim": rss[1], "ap": {}, "sim": {}}
    if prof.exists():
        p = json.loads(prof.read_text())
        per = p["stage_us_per_frame"]
        out["ap"] = per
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
    text = (tmp / "simbridge.log").read_text()
    out["sim"] = _sim_stages(text)
    for line in text.splitlines():
        if "stopped at" in line:
            own = [p for p in line.replace(";", ",").split(", ") if "us per stepped frame" in p]
            print("  simbridge's own work: " + (own[0] if own else line))
    print(f"[{estimator}] start-up {startup:.2f} s; CPU s per simulated s: autopilot "
          f"{out['cpu_ap']:.3f}, simbridge {out['cpu_sim']:.3f}; peak RSS autopilot "
          f"{rss[0]:.0f} MB, simbridge {rss[1]:.0f} MB")
    return out


OFFLINE = """
import sys, time
from sitl.airframe import load_airframe
from autopilot.app.offline import OfflineLoop
L = OfflineLoop(load_airframe(sys.argv[1]))
L.run_for(3.0)
L.guided_takeoff(10.0, 8.0)
c0, w0, t0 = time.process_time(), time.perf_counter(), L.frame.time_s
L.run_for(float(sys.argv[2]))
print(L.frame.time_s - t0, time.perf_counter() - w0, time.process_time() - c0)
"""


def run_offline(airframe: str, hover: float, tree: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(Path(tree).resolve()))
    r = subprocess.run([sys.executable, "-c", OFFLINE, airframe, str(hover)], env=env, cwd=tree,
                       capture_output=True, text=True, timeout=hover * 20 + 120)
    if r.returncode != 0:
        print(f"  offline {airframe} in {tree}: failed: {r.stderr.strip().splitlines()[-1:]}")
        return {"rtf": float("nan"), "cpu": float("nan")}
    sim, wall, cpu = (float(x) for x in r.stdout.split()[-3:])
    return {"rtf": sim / wall, "cpu": cpu / sim}


def _tree_airframes(tree: str) -> set[str]:
    root = Path(tree)
    for d in (root / "sitl" / "params" / "airframes", root / "params" / "airframes"):
        if d.is_dir():
            return {p.stem for p in d.glob("*.yaml")}
    return set()


AP_STAGES = ("parse", "estimator", "est_idle", "commander", "controller", "allocator", "overlap",
             "physics")
SIM_STAGES = ("step", "encode", "io", "total")


def table(args) -> int:
    trees = args.tree or [str(Path(__file__).resolve().parents[1])]
    names = args.airframes.split(",") if args.airframes else \
        ["os4", "os4x", "biotetra", "biotetra_ideal", "hexa", "hexarm", "octox", "tiltrotor", "tri"]
    rows = []
    for name in names:
        for _ in range(args.repeat):
            for t in trees:
                if name not in _tree_airframes(t):
                    rows.append((name, t, None, None))
                    continue
                print(f"--- {name} tree {t}", flush=True)
                try:
                    r = run(args, "ekf" if args.estimator == "both" else args.estimator, t, name)
                except Exception as exc:            # one airframe failing keeps the table
                    print(f"  {name} failed: {exc!r}")
                    r = None
                off = run_offline(name, args.hover, t) if args.offline else None
                rows.append((name, t, r, off))
    nan = float("nan")

    def f(x, fmt):
        return "-" if x is None or x != x else format(x, fmt)
    print("\nOne run, same machine; estimator "
          f"{args.estimator}; hover {args.hover:.0f} s at --speedup 0, GCS with 4 Hz streams, logs on")
    hdr = (f"{'airframe':15s} {'tree':24s} {'RTF':>6s} {'1-proc':>6s} {'start':>5s} "
           f"{'cpuAP':>6s} {'cpuSB':>6s} {'rssAP':>5s} {'rssSB':>5s} | autopilot us/frame: "
           + " ".join(f"{k[:8]:>8s}" for k in AP_STAGES)
           + " | simbridge us/frame: " + " ".join(f"{k:>6s}" for k in SIM_STAGES))
    print(hdr)
    for name, t, r, off in rows:
        tn = Path(t).name[-24:]
        if r is None:
            print(f"{name:15s} {tn:24s} {'-':>6s}")
            continue
        print(f"{name:15s} {tn:24s} {f(r['rtf'], '6.1f')} "
              f"{f(off['rtf'] if off else None, '6.1f')} {f(r['startup_s'], '5.2f')} "
              f"{f(r['cpu_ap'], '6.3f')} {f(r['cpu_sim'], '6.3f')} {f(r['rss_ap'], '5.0f')} "
              f"{f(r['rss_sim'], '5.0f')} | autopilot us/frame: "
              + " ".join(f"{f(r['ap'].get(k, nan), '8.1f')}" for k in AP_STAGES)
              + " | simbridge us/frame: "
              + " ".join(f"{f(r['sim'].get(k, nan), '6.1f')}" for k in SIM_STAGES))
    print("RTF: simulated s per wall s over the hover (two processes); 1-proc: OfflineLoop; start: "
          "spawn -> first HEARTBEAT [s]; cpuAP/cpuSB: CPU s per simulated s; rss: peak RSS [MB]; "
          "physics = the autopilot waiting for simbridge's answer")
    return 0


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
    ap.add_argument("--table", action="store_true",
                    help="every airframe (--airframes) x every --tree: one table (issue #13)")
    ap.add_argument("--airframes", default=None, help="comma-separated list for --table")
    ap.add_argument("--offline", action="store_true",
                    help="--table: add the one-process OfflineLoop factor")
    args = ap.parse_args()
    if args.table:
        return table(args)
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
