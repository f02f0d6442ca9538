"""`sitl-render`: a flight log (.flight) to a video (MP4 or GIF). docs/render.md.

    sitl-render sitl-state/os4-0/logs/001.flight -o flight.mp4 [--start S] [--end S]
                [--speed X] [--fps F] [--size WxH] [--camera chase|fixed|top]
                [--side-by-side] [--quality fast|good] [--airframe NAME|PATH.yaml]
A log path may also be a state directory or its logs/ folder: its last log (LASTLOG.TXT).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

from simbridge.render import gl
from sitl.cli_common import package_version

PROG = "sitl-render"


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT, got {text!r}") from None
    if w < 64 or h < 64 or w % 2 or h % 2:
        raise argparse.ArgumentTypeError(f"{text}: width and height must be even and >= 64")
    return w, h


def _positive(text: str) -> float:
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Headless: MUJOCO_GL=egl is used when there is no display "
                                       "(OSMesa if EGL fails); set MUJOCO_GL to choose.")
    p.add_argument("log", help="NNN.flight, or a state directory / logs folder (its last log)")
    p.add_argument("-o", "--out", default=None,
                   help="video file, .mp4 or .gif (default: the log's name with .mp4)")
    p.add_argument("--start", type=float, default=None, metavar="S",
                   help="first second of the log to show (log time, default its start)")
    p.add_argument("--end", type=float, default=None, metavar="S", help="last second (default: end)")
    p.add_argument("--speed", type=_positive, default=1.0,
                   help="playback speed: 2 plays twice as fast as real time (default 1)")
    p.add_argument("--fps", type=_positive, default=30.0, help="video frame rate (default 30)")
    p.add_argument("--size", type=_size, default=(640, 480), metavar="WxH",
                   help="frame size in pixels (default 640x480)")
    p.add_argument("--camera", choices=("chase", "fixed", "top"), default="chase",
                   help="chase (behind, following; default), fixed (a tower view), top")
    p.add_argument("--side-by-side", action="store_true",
                   help="truth (left) and the autopilot's estimate (right)")
    p.add_argument("--trail", type=float, default=60.0, metavar="S",
                   help="seconds of path drawn behind the vehicle (default 60)")
    p.add_argument("--airframe", default=None,
                   help="NAME or PATH.yaml (default: the one the log names)")
    p.add_argument("--quality", choices=("fast", "good"), default="fast",
                   help="fast (default): no shadows, no anti-aliasing; good: both, ~3x slower")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    p.add_argument("--version", action="version", version=f"{PROG} (pysitl) {package_version()}")
    return p


def resolve_log(path) -> Path:
    """A .flight file, or the last log of a state directory / its logs folder."""
    p = Path(path)
    if p.is_dir():
        logs = p / "logs" if (p / "logs").is_dir() else p
        try:
            n = int((logs / "LASTLOG.TXT").read_text().strip())
            cand = logs / f"{n:03d}.flight"
        except (OSError, ValueError):
            found = sorted(logs.glob("*.flight"))
            cand = found[-1] if found else logs / "none.flight"
        if not cand.is_file():
            raise FileNotFoundError(f"no flight log in {logs}")
        return cand
    if not p.is_file():
        raise FileNotFoundError(f"no such log: {p}")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    gl.choose_backend()
    try:
        log = resolve_log(args.log)
    except FileNotFoundError as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else log.with_suffix(".mp4")
    from simbridge.render.video import GLUnavailable, RenderOptions, render_log
    from sitl.airframe import AirframeError
    opts = RenderOptions(args.start, args.end, args.speed, args.fps, args.size[0], args.size[1],
                         args.camera, args.side_by_side, args.trail, args.airframe, args.quiet,
                         args.quality)
    try:
        render_log(log, out, opts)
    except GLUnavailable as exc:
        env = gl.fallback_env()
        if env is None:
            print(f"{PROG}: error: {exc}", file=sys.stderr)
            return 1
        print(f"{PROG}: EGL failed ({exc}); trying MUJOCO_GL=osmesa", file=sys.stderr)
        argv = sys.argv[1:] if argv is None else list(argv)
        return subprocess.call([sys.executable, "-m", "simbridge.render.cli", *argv], env=env)
    except (AirframeError, ValueError, OSError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
