"""What every console script shares: `--version`, `--log-level` and the stderr log format.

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
