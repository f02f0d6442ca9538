"""Where the airframes and the parameter schema are.

Both ship inside the `sitl` package (`sitl/params/airframes/*.yaml`, `sitl/params/schema/*.yaml`)
and are found with importlib.resources, so a normal `pip install .` has them as well as a checkout.
`SITL_PARAMS_DIR` names directories (os.pathsep-separated) of the user's own airframe files; they
are searched before the shipped ones, so a user's `os4.yaml` there overrides the built-in one.
"""
from __future__ import annotations

import os
from importlib.resources import files
from pathlib import Path

USER_DIRS_ENV = "SITL_PARAMS_DIR"


def _package_params_dir() -> Path:
    res = files("sitl") / "params"
    if not isinstance(res, Path):          # a zip import: the loaders need real files
        raise RuntimeError(f"sitl's data files are not on a file system ({res!r}); "
                           "install pysitl unzipped (pip install does)")
    return res


PARAMS_DIR = _package_params_dir()
AIRFRAMES_DIR = PARAMS_DIR / "airframes"       # the shipped airframes
SCHEMA_DIR = PARAMS_DIR / "schema"             # the parameter schema (one definition each)


def user_airframe_dirs() -> list[Path]:
    """The directories listed in $SITL_PARAMS_DIR, in order (read at each call)."""
    return [Path(d).expanduser() for d in os.environ.get(USER_DIRS_ENV, "").split(os.pathsep)
            if d.strip()]


def airframe_dirs() -> list[Path]:
    """Where airframe names are looked up, first match wins: $SITL_PARAMS_DIR, then the shipped."""
    return [*user_airframe_dirs(), AIRFRAMES_DIR]
