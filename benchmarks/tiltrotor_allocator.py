#!/usr/bin/env python3
"""Microseconds per `TiltrotorAllocator.allocate` call in hover, transition and 14 m/s cruise
(and per `TiltrotorController.update`, the stage before it), in CPU time of the process
(time.process_time: less disturbed by the other processes of a shared machine).

    python benchmarks/tiltrotor_allocator.py [--rounds 3] [--repeat 5]
    python benchmarks/tiltrotor_allocator.py --compare /path/to/other/checkout

The allocator's inputs (wrench, actuator feedback) and the controller's (estimate, setpoint,
allocator status) are recorded once from the in-process closed loop (tests/unit/tiltrotor_sim.py:
climb to 20 m, hover, forward transition to 14 m/s, cruise; about 9 s of wall time), then
replayed into a fresh allocator and controller: each window (hover 10-13 s,
transition 17-20 s, cruise 30-36 s of flight) is run from the stage's state at its start,
`--repeat` times, and the best is printed (µs per call). `--compare TREE` replays the same
recorded inputs through another checkout's stages (e.g. a `git worktree` of an older commit)
alternately with this one, several rounds, in one run on the same machine, and prints both
(best of the rounds; the machine is shared: compare within one run).
"""
from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

WINDOWS = {"hover": (10.0, 13.0), "transition": (17.0, 20.0), "cruise 14 m/s": (30.0, 36.0)}


def record(t_end: float) -> dict:
    """Per frame of the closed loop: the allocator's inputs (wrench fields, feedback fields,
    phase and motor state values) and the controller's (estimate, setpoint, allocator
    status)."""
    from tests.unit.tiltrotor_sim import Profile, TiltrotorLoop, profile_setpoint
    lp = TiltrotorLoop()
    pr = Profile()
    rows: list[tuple] = []
    ctl_rows: list[tuple] = []
    alloc_inner, ctl_inner = lp.alloc.allocate, lp.ctl.update

    def spy(w, phase, fb, motors):
        rows.append((tuple(getattr(w, f.name) for f in dataclasses.fields(w)), tuple(fb),
                     int(phase), int(motors)))
        return alloc_inner(w, phase, fb, motors)

    def spy_ctl(est, sp, status):
        ctl_rows.append((est, sp, status))
        return ctl_inner(est, sp, status)
    lp.alloc.allocate, lp.ctl.update = spy, spy_ctl
    t, x_stop = 0.0, [0.0, 0.0]
    while t < t_end:
        fr, _ = lp.step(profile_setpoint(pr, t, x_stop))
        t = fr.time_s
    return {"allocate": rows, "controller": ctl_rows}


def _windows(obj, step, calls: list[tuple], time_of, repeat: int) -> dict:
    """µs per call of step(obj_copy, *call) in each window, from obj's state at its start."""
    out = {}
    k = 0
    for name, (t0, t1) in sorted(WINDOWS.items(), key=lambda kv: kv[1]):
        while k < len(calls) and time_of(calls[k]) < t0:
            step(obj, *calls[k])
            k += 1
        j = k
        while j < len(calls) and time_of(calls[j]) < t1:
            j += 1
        win = calls[k:j]
        best = float("inf")
        for _ in range(repeat):
            a = copy.deepcopy(obj)
            c0 = time.process_time()
            for c in win:
                step(a, *c)
            best = min(best, time.process_time() - c0)
        out[name] = 1e6 * best / max(1, len(win))
    return out


def measure(rec: dict, repeat: int) -> dict:
    from autopilot.allocation.tiltrotor_allocator import TiltrotorAllocator
    from autopilot.control.tiltrotor.controller import (TiltrotorController,
                                                        tiltrotor_config_from_params)
    from autopilot.params.store import ParamStore, load_schema
    from autopilot.types import ActuatorFeedback, FlightPhase, MotorState, Wrench
    from sitl.airframe import load_airframe
    af = load_airframe("tiltrotor")
    params = ParamStore(load_schema(), af.parameters, None)
    al = TiltrotorAllocator(af)
    al.configure(params)
    calls = [(Wrench(*w), FlightPhase(ph), ActuatorFeedback(*fb), MotorState(m))
             for w, fb, ph, m in rec["allocate"]]
    out = {"TiltrotorAllocator.allocate": _windows(
        al, TiltrotorAllocator.allocate, calls, lambda c: c[0].time_s, repeat)}
    ctl = TiltrotorController(af, tiltrotor_config_from_params(params))
    out["TiltrotorController.update"] = _windows(
        ctl, TiltrotorController.update, rec["controller"], lambda c: c[0].time_s, repeat)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--compare", help="another checkout to measure alternately")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--replay", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.replay:
        with open(a.replay, "rb") as fh:
            print(json.dumps(measure(pickle.load(fh), a.repeat)))
        return 0
    here = str(Path(__file__).resolve().parents[1])
    sys.path.insert(0, here)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; recording the "
          f"closed-loop inputs ...", flush=True)
    rows = record(max(t1 for _, t1 in WINDOWS.values()))
    trees = {"this": here}
    if a.compare:
        trees["other"] = str(Path(a.compare).resolve())
    runs: dict[str, list[dict]] = {k: [] for k in trees}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rows.pkl"
        with open(path, "wb") as fh:
            pickle.dump(rows, fh)
        for _ in range(a.rounds):
            for label, tree in trees.items():
                env = dict(os.environ, PYTHONPATH=tree)
                r = subprocess.run([sys.executable, __file__, "--replay", str(path),
                                    "--repeat", str(a.repeat)], env=env, capture_output=True,
                                   text=True, cwd=tree, check=True)
                runs[label].append(json.loads(r.stdout.strip().splitlines()[-1]))
    for stage in runs[next(iter(trees))][0]:
        print(f"{stage:28s} " + " ".join(f"{k + ' [us]':>12s}" for k in trees))
        for name in WINDOWS:
            vals = [min(r[stage][name] for r in runs[k]) for k in trees]
            print(f"  {name:26s} " + " ".join(f"{v:12.1f}" for v in vals))
    return 0


if __name__ == "__main__":
    sys.exit(main())
