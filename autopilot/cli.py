"""`autopilot` console script: the flight stack process (talks to simbridge and ground stations).

Start it by hand next to a `simbridge` (or any ArduPilot-JSON physics) with e.g.
    simbridge --airframe os4 &
    autopilot --airframe os4 --mavlink udpout:127.0.0.1:14550
"""
from __future__ import annotations

import argparse
import logging
import os
import sys
from pathlib import Path

from sitl.airframe import AirframeError, load_airframe
from sitl.cli_common import add_common_arguments, add_log_arguments, setup_logging
from sitl.geo import DEFAULT_HOME, parse_home
from sitl.ports import default_mavlink_urls, physics_port, sysid_for

log = logging.getLogger(__name__)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="autopilot", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--airframe", default="os4", help="airframe NAME (searched in $SITL_PARAMS_DIR, then the shipped "
                         "airframes) or PATH.yaml (default os4)")
    ap.add_argument("--instance", type=int, default=0, help="instance number N: sysid 1+N, shifted ports")
    ap.add_argument("--sysid", type=int, default=None, help="MAVLink system id (default 1+instance)")
    ap.add_argument("--mavlink", action="append", default=None, metavar="URL",
                    help="ground-station link in pymavlink syntax (udpout:, udpin:, tcpin:), repeatable")
    ap.add_argument("--speedup", type=float, default=1.0,
                    help="1 real time (default), 0 as fast as possible, S: S times real time")
    ap.add_argument("--home", default=None, help="LAT,LON,ALT of the origin (default CMAC, Canberra)")
    ap.add_argument("--physics", default=None, metavar="HOST:PORT",
                    help="physics link address (default 127.0.0.1:9002+10*instance)")
    ap.add_argument("--state-dir", default=None, help="where parameters and logs persist")
    ap.add_argument("--exit-after", type=float, default=None, metavar="SIM_S",
                    help="stop after this much simulated time (benchmarks)")
    ap.add_argument("--profile-out", default=None, help="write per-stage timing JSON here at exit")
    ap.add_argument("--physics-timeout", type=float, default=None,
                    help="exit non-zero if the physics does not answer for this many wall seconds")
    add_log_arguments(ap)
    ap.add_argument("--ready-fd", type=int, default=None, help=argparse.SUPPRESS)  # sitl's
    add_common_arguments(ap)
    return ap


def _ready_writer(fd: int | None):
    """Tell the launcher (a pipe's write end) that the first physics frame was handled."""
    if fd is None:
        return None

    def ready():
        try:
            os.write(fd, b"1")
            os.close(fd)
        except OSError:
            pass
    return ready


def _without_ready_fd(argv: list[str]) -> list[str]:
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--ready-fd":
            skip = True
        elif not a.startswith("--ready-fd="):
            out.append(a)
    return out


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging("autopilot", args.log_level)
    try:
        airframe = load_airframe(args.airframe)
        home = parse_home(args.home) if args.home else DEFAULT_HOME
        if args.speedup < 0:
            raise ValueError("--speedup must be >= 0")
        if args.instance < 0 or args.instance > 200:
            raise ValueError("--instance must be 0..200")
        if args.physics:
            host, _, port = args.physics.rpartition(":")
            phys = (host or "127.0.0.1", int(port))
        else:
            phys = ("127.0.0.1", physics_port(args.instance))
    except (AirframeError, ValueError) as exc:
        log.error("%s", exc)
        return 2
    from autopilot.app.loop import Autopilot, AutopilotOptions, install_signal_handlers
    state_dir = Path(args.state_dir) if args.state_dir else \
        Path("sitl-state") / f"{airframe.name}-{args.instance}"
    state_dir.mkdir(parents=True, exist_ok=True)
    opts = AutopilotOptions(
        physics_host=phys[0], physics_port=phys[1], speedup=args.speedup,
        mavlink_urls=tuple(args.mavlink if args.mavlink is not None
                           else default_mavlink_urls(args.instance)),
        sysid=args.sysid or sysid_for(args.instance), state_dir=state_dir,
        exit_after_s=args.exit_after,
        profile_out=Path(args.profile_out) if args.profile_out else None,
        physics_timeout_s=args.physics_timeout, on_ready=_ready_writer(args.ready_fd),
        log_mode=args.logs, log_keep=args.log_keep,
        log_max_mb=args.log_max_mb if args.log_max_mb > 0 else None)
    try:
        ap = Autopilot(airframe, home, opts)
    except (OSError, ValueError) as exc:
        log.error("cannot start: %s", exc)
        return 2
    install_signal_handlers(ap)
    code = ap.run()
    if ap.reboot:
        # PREFLIGHT_REBOOT_SHUTDOWN: a fresh process (same pid, so `sitl` keeps watching it);
        # simbridge keeps simulating and takes frame 0 as "autopilot restarted"
        log.info("rebooting")
        logging.shutdown()
        os.execv(sys.executable, [sys.executable, "-m", "autopilot.cli",
                                  *_without_ready_fd(argv if argv is not None else sys.argv[1:])])
    return code


if __name__ == "__main__":
    sys.exit(main())
