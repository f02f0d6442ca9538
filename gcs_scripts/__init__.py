"""Ground-station scripts over MAVLink only (pymavlink): the acceptance flight, missions,
parameters, the seed experiments, the flight-log plots, and the one client they share
(`gcs_scripts.client.Vehicle`). Each script is a module with `main(argv=None) -> int`, run as
`python -m gcs_scripts.NAME`, as its console entry point (`sitl-takeoff-land`, ...) or as
`python gcs_scripts/NAME.py`."""

import argparse
from importlib.metadata import PackageNotFoundError, version


def script_parser(description: str) -> argparse.ArgumentParser:
    """The argument parser every script starts from: its description and `--version` (the
    installed pysitl's version)."""
    try:
        ver = version("pysitl")
    except PackageNotFoundError:
        ver = "unknown"
    ap = argparse.ArgumentParser(description=description)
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
