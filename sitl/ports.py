"""Default ports per instance, in one place (launcher, autopilot, simbridge and docs agree).

instance N: system id 1+N; physics link UDP 9002+10N (ArduPilot JSON convention);
ground-station links udpout 127.0.0.1:14550 (QGroundControl's autoconnect port, shared: QGC tells
vehicles apart by system id, as with PX4 multi-vehicle SITL) and udpout 127.0.0.1:14540+N (the
API/offboard port MAVSDK listens on, one per vehicle as in PX4).
"""
from __future__ import annotations

from sitl.jsonlink import physics_port


def sysid_for(instance: int) -> int:
    return 1 + int(instance)


def default_mavlink_urls(instance: int) -> list[str]:
    return ["udpout:127.0.0.1:14550", f"udpout:127.0.0.1:{14540 + int(instance)}"]


__all__ = ["sysid_for", "default_mavlink_urls", "physics_port"]
