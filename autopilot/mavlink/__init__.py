"""MAVLink ground-station layer: links, telemetry, streams, commands, params, FTP, missions.

`GcsService` (gcs.py) is the entry point; everything else is a part it wires together.
"""
from autopilot.mavlink.dialect import mavlink  # noqa: F401  (sets MAVLINK20 before any import)


def __getattr__(name):
    if name == "GcsService":
        from autopilot.mavlink.gcs import GcsService
        return GcsService
    raise AttributeError(name)
