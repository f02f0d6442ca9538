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
