"""What the console scripts share: `--version`, `--log-level`, the stderr log format, and the
autopilot's and sitl's log options.

Diagnostics go through `logging` (one logger per module, `logging.getLogger(__name__)`); the
console scripts call `setup_logging(prog, level)` once, which prints each record to stderr as
`prog: message` (the form the scripts always used, so the one-line failure reasons read the
same). The level applies to this distribution's own loggers; other libraries' records show
from WARNING up.
"""
from __future__ import annotations

import argparse
import logging
import sys
from importlib.metadata import PackageNotFoundError, version

DISTRIBUTION = "pysitl"
OWN_LOGGERS = ("autopilot", "simbridge", "sitl")
LOG_LEVELS = ("debug", "info", "warning", "error")


def package_version() -> str:
    """The installed distribution's version (importlib.metadata); "unknown" when run from a
    checkout that was never installed."""
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "unknown"


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    """`--version` and `--log-level LEVEL` on `parser`."""
    parser.add_argument("--version", action="version",
                        version=f"{parser.prog} ({DISTRIBUTION}) {package_version()}")
    parser.add_argument("--log-level", default="info", type=str.lower, choices=LOG_LEVELS,
                        metavar="LEVEL",
                        help=f"diagnostics on stderr from this level up: {', '.join(LOG_LEVELS)} "
                             "(default info)")


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    """`--logs`, `--log-keep` and `--log-max-mb`: what each run writes to <state dir>/logs
    (the sitl launcher passes them on to the autopilot unchanged)."""
    parser.add_argument("--logs", choices=("full", "tlog", "none"), default="full",
                        help="what each run writes to <state dir>/logs: full (.tlog, .flight, "
                             ".sensors.jsonl: ~1.1 GB per hour at 1x, docs/logs.md), tlog (the "
                             "MAVLink log only, ~10 MB per hour; no plot_log.py, no replay), "
                             "none (default full)")
    parser.add_argument("--log-keep", type=int, default=10, metavar="N",
                        help="keep the last N runs' logs (older ones deleted at start); 0 keeps "
                             "all (default 10)")
    parser.add_argument("--log-max-mb", type=float, default=256.0, metavar="MB",
                        help=".flight and .sensors.jsonl each stop at this size per run (~27 min "
                             "at 1x); 0: no cap (default 256)")


def setup_logging(prog: str, level: str = "info") -> None:
    """Send log records to stderr as `prog: message` (`prog: LEVEL logger: message` at debug)."""
    lvl = logging.getLevelName(level.upper())
    fmt = f"{prog}: %(levelname)s %(name)s: %(message)s" if lvl <= logging.DEBUG \
        else f"{prog}: %(message)s"
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter(fmt))
    root = logging.getLogger()
    for h in list(root.handlers):
        root.removeHandler(h)
    root.addHandler(handler)
    root.setLevel(logging.WARNING)
    for name in OWN_LOGGERS:
        logging.getLogger(name).setLevel(lvl)
