"""Where the repository's data folders are (params/ ships next to the packages)."""
from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
PARAMS_DIR = Path(os.environ.get("SITL_PARAMS_DIR", REPO_ROOT / "params"))
AIRFRAMES_DIR = PARAMS_DIR / "airframes"
SCHEMA_DIR = PARAMS_DIR / "schema"
