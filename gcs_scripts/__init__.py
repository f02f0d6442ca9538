"""Ground-station scripts over MAVLink only (pymavlink): the acceptance flight, missions,
parameters, the seed experiments, the flight-log plots, and the one client they share
(`gcs_scripts.client.Vehicle`). Each script is a module with `main(argv=None) -> int`, run as
`python -m gcs_scripts.NAME`, as its console entry point (`sitl-takeoff-land`, ...) or as
`python gcs_scripts/NAME.py`."""

import argparse
from importlib.metadata import PackageNotFoundError, version


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Every option's help ends with its default, unless there is none to show (None, a flag)."""

    def _get_help_string(self, action):
        if action.default is None or action.default is False:
            return action.help
        return super()._get_help_string(action)


def script_parser(doc: str) -> argparse.ArgumentParser:
    """The argument parser every script starts from: its description (the first paragraph of
    the module docstring `doc`, whole sentences), `--version` (the installed pysitl's version),
    and `--help` showing every option's default."""
    try:
        ver = version("pysitl")
    except PackageNotFoundError:
        ver = "unknown"
    description = " ".join(doc.strip().split("\n\n")[0].split())
    ap = argparse.ArgumentParser(description=description,
                                 formatter_class=HelpFormatter)
    ap.add_argument("--version", action="version", version=f"%(prog)s (pysitl) {ver}")
    return ap


def add_json_out(ap: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """`--json-out FILE`: the script writes the figures it prints as one JSON object (for
    campaigns and CI); scripts that take it call `write_json_out` on every exit path."""
    ap.add_argument("--json-out", metavar="FILE", default=None,
                    help="also write the figures printed as a JSON object to FILE")
    return ap


def write_json_out(path, figures: dict) -> None:
    """Write `figures` to `path` (no-op if None) atomically; non-finite floats become null."""
    if not path:
        return
    import json
    import math
    import os

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {str(k): clean(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return [clean(x) for x in v]
        return v
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(clean(figures), f, indent=1, sort_keys=True, allow_nan=False)
        f.write("\n")
    os.replace(tmp, path)
