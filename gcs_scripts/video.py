"""`--video FILE` for the experiment scripts: the video of this run, rendered from the vehicle's
own flight log after the run (sitl-render, simbridge/render; docs/render.md).

The scripts speak MAVLink only, and MAVLink FTP here serves parameters, not logs; so the log is
read from the state directory the `sitl` next to the script writes (`--state-dir`, default
./sitl-state: the launcher's default parent, where the vehicle of system id S has
`<airframe>-<S-1>/`). The log chosen is the newest `.flight` whose wall-clock records cover the
run; the video shows exactly the run's span of it (the records' wall_time_s)."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

FLUSH_WAIT_S = 5.0          # the flight log reaches the disk about once a second


def add_video_args(ap) -> None:
    ap.add_argument("--video", default=None, metavar="FILE",
                    help="save a video of the run (.mp4 or .gif) from the vehicle's flight log")
    ap.add_argument("--state-dir", default="sitl-state", metavar="DIR",
                    help="sitl's state directory, or its parent (default ./sitl-state): where "
                         "--video finds the log")
    ap.add_argument("--video-speed", type=float, default=1.0, metavar="X",
                    help="playback speed of --video (default 1: real time)")


def _log_dirs(state_dir: Path, sysid: int | None) -> list[Path]:
    if (state_dir / "logs").is_dir():
        return [state_dir / "logs"]
    mine = sorted(state_dir.glob(f"*-{sysid - 1}/logs")) if sysid else []
    return mine or sorted(state_dir.glob("*/logs"))


def _wall_span(path: Path):
    """(header, wall times, sim times) of a .flight, or None if unreadable."""
    try:
        from autopilot.logs.flight_log import read_flight_log
        h, rec = read_flight_log(path)
    except (OSError, ValueError):
        return None
    if len(rec) == 0:
        return None
    return h, rec["wall_time_s"], rec["time_s"]


def find_run(state_dir, sysid: int | None, wall0: float, wall1: float):
    """(log path, sim start, sim end) of the run between wall0 and wall1, or None."""
    cands = [p for d in _log_dirs(Path(state_dir), sysid) for p in d.glob("*.flight")]
    for p in sorted(cands, key=lambda p: p.stat().st_mtime, reverse=True):
        span = _wall_span(p)
        if span is None:
            continue
        _, wall, sim = span
        if wall[0] <= wall0 + 1.0 and wall[-1] >= wall0:
            i0 = int((wall < wall0).sum())
            i1 = max(i0, int((wall <= wall1).sum()) - 1)
            return p, float(sim[min(i0, len(sim) - 1)]), float(sim[i1])
    return None


def save_video(args, v, wall0: float) -> bool:
    """Render this run (from wall time wall0 to now) to args.video; prints what it did."""
    if not getattr(args, "video", None):
        return True
    wall1 = time.time()
    deadline = wall1 + FLUSH_WAIT_S
    found = None
    while time.time() < deadline:
        found = find_run(args.state_dir, getattr(v, "sysid", None), wall0, wall1)
        if found is not None:
            span = _wall_span(found[0])
            if span is not None and span[1][-1] >= wall1 - 0.05:
                break                                     # flushed past the end of the run
        time.sleep(0.25)
    if found is None:
        print(f"  --video: no flight log of this run under {args.state_dir} (pass the sitl "
              f"--state-dir with --state-dir)")
        return False
    log, t0, t1 = found
    cmd = [sys.executable, "-m", "simbridge.render.cli", str(log), "-o", str(args.video),
           "--start", repr(t0), "--end", repr(t1), "--speed", repr(args.video_speed)]
    print(f"  rendering {log} {t0:.1f}..{t1:.1f} s to {args.video}")
    ok = subprocess.call(cmd) == 0
    print(f"  video {'saved: ' + str(args.video) if ok else 'FAILED'}")
    return ok
