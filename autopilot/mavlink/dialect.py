"""The one place pymavlink is imported: MAVLink 2, the `all` dialect (ardupilotmega plus the
development messages AVAILABLE_MODES / CURRENT_MODE that the standard-modes protocol needs).

`MAVLINK20=1` must be set before pymavlink is first imported, otherwise mavutil loads the v1.0
dialect and extension fields silently vanish (MAVLINK_COMPAT "Measured here").
"""
from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"

from pymavlink.dialects.v20 import all as mavlink  # noqa: E402   (ardupilotmega + development)

__all__ = ["mavlink"]
