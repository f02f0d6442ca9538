"""Default ports per instance, in one place (launcher, autopilot, simbridge and docs agree).

instance N: system id 1+N; physics link UDP 9002+10N (ArduPilot JSON convention);
ground-station links udpout 127.0.0.1:14550 (QGroundControl's autoconnect port, shared: QGC tells
vehicles apart by system id, as with PX4 multi-vehicle SITL) and udpout 127.0.0.1:14540+N (the
API/offboard port MAVSDK listens on, one per vehicle as in PX4).
"""
from __future__ import annotations

import socket

from sitl.jsonlink import physics_port

MAX_INSTANCE = 200


def sysid_for(instance: int) -> int:
    return 1 + int(instance)


def default_mavlink_urls(instance: int) -> list[str]:
    return ["udpout:127.0.0.1:14550", f"udpout:127.0.0.1:{14540 + int(instance)}"]


def port_free(port: int, host: str = "127.0.0.1", kind: str = "udp") -> bool:
    """Whether `host:port` can be bound now (kind "udp" or "tcp"; a TCP port in TIME_WAIT is
    free, as for the servers that set SO_REUSEADDR)."""
    stype = socket.SOCK_STREAM if kind == "tcp" else socket.SOCK_DGRAM
    with socket.socket(socket.AF_INET, stype) as s:
        if kind == "tcp":
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def free_instance(start: int = 0) -> int | None:
    """The first instance from `start` whose physics port is free now (None: none is)."""
    for n in range(start, MAX_INSTANCE + 1):
        if port_free(physics_port(n)):
            return n
    return None


__all__ = ["MAX_INSTANCE", "default_mavlink_urls", "free_instance", "physics_port", "port_free",
           "sysid_for"]
