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
