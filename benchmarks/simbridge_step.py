#!/usr/bin/env python3
"""Microseconds per simbridge `Simulator.step_frame` (250 frames/s, 1 kHz physics: 4 substeps),
in the air (rotors near hover, servos moving) and on the ground, per airframe, in CPU time of
the process (time.process_time: less disturbed by the other processes of a shared machine).

    python benchmarks/simbridge_step.py [--airframes os4,biotetra] [--frames 2000]
    python benchmarks/simbridge_step.py --compare /path/to/other/checkout

`--compare TREE` runs the same measurement on another checkout (e.g. a `git worktree` of an
older commit) alternately with this one, several rounds, in one run on the same machine, and
prints both (each figure: the least-disturbed block of 100 frames, best of the rounds; the
machine is shared: compare within one run).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path


def measure(airframes: list[str], frames: int) -> dict:
    from sitl.airframe import load_airframe
    from simbridge.simulator import Simulator
    out = {}
    for name in airframes:
        af = load_airframe(name)
        sim = Simulator(af)
        w = af.hover_speed_rad_s()
        n = af.n_rotors
        servo_ch = [s.axis.channel for s in af.servos] if hasattr(af, "servos") else \
            list(range(n, n + 8)) if name.startswith("biotetra") else []
        res = {}
        for where in ("air", "ground"):
            sim.reset()
            if where == "air":
                sim.set_state(pos_ned=[0, 0, -50.0])
            t, blocks = 0.0, []
            for k in range(frames):
                pwm = [0.0] * 16
                for i in range(n):
                    pwm[i] = 1000.0 + 1000.0 * w / 1000.0 if name.startswith("biotetra") \
                        else 1000.0 + 1000.0 * w / 600.0 if where == "air" else 1000.0
                for j, ch in enumerate(servo_ch):
                    pwm[ch] = 1500.0 + 100.0 * math.sin(0.01 * k + j)
                t0 = time.process_time()
                sim.step_frame(pwm, 250)
                t += time.process_time() - t0
                if (k + 1) % 100 == 0:
                    blocks.append(t / 100)
                    t = 0.0
            res[where] = 1e6 * min(blocks)      # least-disturbed block of 100 frames
        out[name] = res
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--airframes", default="os4,biotetra,biotetra_ideal")
    ap.add_argument("--frames", type=int, default=2000)
    ap.add_argument("--compare", help="another checkout to measure alternately")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--json", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()
    names = a.airframes.split(",")
    if a.json:
        print(json.dumps(measure(names, a.frames)))
        return 0
    trees = {"this": str(Path(__file__).resolve().parents[1])}
    if a.compare:
        trees["other"] = str(Path(a.compare).resolve())
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    for _ in range(a.rounds):
        for label, tree in trees.items():
            env = dict(os.environ, PYTHONPATH=tree)
            r = subprocess.run([sys.executable, str(Path(tree) / "benchmarks" / "simbridge_step.py")
                                if (Path(tree) / "benchmarks" / "simbridge_step.py").exists()
                                else __file__, "--json", "--airframes", a.airframes,
                                "--frames", str(a.frames)], env=env, capture_output=True,
                               text=True, cwd=tree, check=True)
            runs[label].append(json.loads(r.stdout.strip().splitlines()[-1]))
    print(f"{'airframe':16s} {'where':7s} " + " ".join(f"{k + ' [us]':>12s}" for k in trees))
    for name in names:
        for where in ("air", "ground"):
            vals = [min(r[name][where] for r in runs[k]) for k in trees]
            print(f"{name:16s} {where:7s} " + " ".join(f"{v:12.1f}" for v in vals))
    return 0


if __name__ == "__main__":
    sys.exit(main())
