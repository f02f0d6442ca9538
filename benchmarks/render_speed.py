#!/usr/bin/env python3
"""Render speed of sitl-render (frames per second at 640x480) on a BioTetra 360 deg turn.

    python benchmarks/render_speed.py [--seconds 4] [--png docs/images/biotetra_turn.png]

Flies the turn in one process (OfflineLoop, tests/unit/render_flights.py), then renders
--seconds of it at 640x480, 30 fps, chase camera, with --quality fast and good, and prints the
frames per second of each (the whole pipeline: posing, MuJoCo's offscreen render, read-back,
overlay, H.264 encoding). The machine's load average is printed with it: the render is
CPU-bound (EGL on Mesa's software rasteriser here). --png saves one frame of the turn (good
quality) as a picture, the one the README shows.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from simbridge.render import gl  # noqa: E402

gl.choose_backend()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--png", default=None, help="save one frame of the turn here")
    ap.add_argument("--at", type=float, default=7.6, help="log time of that frame, s")
    a = ap.parse_args(argv)
    from simbridge.render.video import RenderOptions, render_log
    from tests.unit.render_flights import TURN_START_S, biotetra_turn
    with tempfile.TemporaryDirectory() as tmp:
        log = biotetra_turn(tmp)
        print(f"log: {log.name}, backend MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r}, "
              f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
        for q in ("fast", "good"):
            r = render_log(log, Path(tmp) / f"{q}.mp4",
                           RenderOptions(start_s=TURN_START_S, end_s=TURN_START_S + a.seconds,
                                         quality=q, quiet=True))
            print(f"640x480 {q:4s}: {r.frames} frames in {r.seconds:.1f} s = {r.fps:.1f} fps")
        if a.png:
            import imageio.v2 as iio
            out = Path(tmp) / "one.mp4"
            render_log(log, out, RenderOptions(start_s=a.at, end_s=a.at + 0.1, quality="good",
                                               quiet=True))
            with iio.get_reader(out) as rd:
                frame = next(iter(rd))
            Path(a.png).parent.mkdir(parents=True, exist_ok=True)
            iio.imwrite(a.png, frame)
            print(f"wrote {a.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
