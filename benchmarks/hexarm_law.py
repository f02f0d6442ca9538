#!/usr/bin/env python3
"""Cost of the hexarm controller per control step (seed 001 Prop. 2 and the baseline).

    python benchmarks/hexarm_law.py [--seconds 2.0] [--rate 1000]

Runs the 3-D reaching manoeuvre in closed loop (in-process MuJoCo plant, tests/unit/hexarm_sim.py)
and times `HexarmController.update` around each call (whole controller: references, IK, model,
law, telemetry), then the model evaluation and the law alone with timeit. Prints min, median and
95th percentile in microseconds. Target: well under 1000 us per step. The machine's load shows in
the median; the minimum is the unloaded cost.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from autopilot.control.hexarm.controller import HexarmConfig, HexarmController  # noqa: E402
from autopilot.control.hexarm.model import ArmModel  # noqa: E402
from tests.unit.hexarm_sim import (D0, ArmModelParams, hanging_forward_joints,  # noqa: E402
                                   manoeuvre_setpoint, simulate)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    a = ap.parse_args()
    p = ArmModelParams()
    r0 = hanging_forward_joints(p, D0)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    for name, coupling in (("Prop. 2", True), ("baseline", False)):
        cfg = HexarmConfig(coupling=coupling, move_t_s=2.0)
        run = simulate(p, cfg, manoeuvre_setpoint(), a.seconds, r0, rate_hz=a.rate,
                       record_inputs=True)
        c = run.cost_us[10:]
        # replay the same inputs into a fresh controller: CPU time (insensitive to other load)
        ctl = HexarmController(None, cfg, model_params=p)
        ctl.max_thrust = 60.0
        inputs = run.extra["inputs"]
        c0 = time.process_time()
        for est, sp in inputs:
            ctl.update(est, sp)
        cpu = (time.process_time() - c0) / len(inputs) * 1e6
        print(f"{name:9s} HexarmController.update: CPU {cpu:6.0f} us per step; wall min "
              f"{c.min():6.0f}  median {np.median(c):6.0f}  p95 {np.percentile(c, 95):6.0f} us "
              f"({len(c)} steps at {a.rate:.0f} Hz)")
    model = ArmModel(p)
    r = np.array([0.3, -1.0])
    n = 2000
    best = min(timeit.repeat(lambda: model.evaluate_reduced(r), number=n, repeat=5,
                             timer=time.process_time)) / n * 1e6
    print(f"ArmModel.evaluate_reduced (M, dM/dr, C, M_vr): {best:6.0f} us CPU (best of 5)")
    best = min(timeit.repeat(lambda: model.evaluate(r), number=200, repeat=5,
                             timer=time.process_time)) / 200 * 1e6
    print(f"ArmModel.evaluate (with the 8x8 M0 of eq. 3):   {best:6.0f} us CPU (best of 5)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
