"""Minimal mission protocol: enough for QGC/MAVSDK/MAVProxy connects not to stall.

Download: mission (type 0) = just the ArduPilot home item at seq 0 once home is known; fence and
rally are empty. Uploads and clears are refused with MISSION_ACK(UNSUPPORTED) until the real
mission manager exists. Replies carry the request's mission_type.
"""
from __future__ import annotations

from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.telemetry import mission_count_for

MISSION = M.MAV_MISSION_TYPE_MISSION


def _count(status, mission_type: int) -> int:
    return mission_count_for(status) if mission_type == MISSION else 0


def _home_item(status, req, as_int: bool):
    h = status.home
    args = (req.get_srcSystem(), req.get_srcComponent(), 0, M.MAV_FRAME_GLOBAL,
            M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0)
    if as_int:
        return M.MAVLink_mission_item_int_message(*args, int(round(h.lat_deg * 1e7)),
                                                  int(round(h.lon_deg * 1e7)),
                                                  float(h.alt_amsl_m), MISSION)
    return M.MAVLink_mission_item_message(*args, float(h.lat_deg), float(h.lon_deg),
                                          float(h.alt_amsl_m), MISSION)


def _ack(req, result: int):
    return M.MAVLink_mission_ack_message(req.get_srcSystem(), req.get_srcComponent(), result,
                                         getattr(req, "mission_type", 0))


def handle(msg, status, sysid: int) -> list:
    """One MISSION_* message -> replies (possibly none)."""
    if msg.target_system not in (0, sysid) or msg.target_component not in (0, 1):
        return []
    t = msg.get_type()
    mtype = getattr(msg, "mission_type", 0)
    if t == "MISSION_REQUEST_LIST":
        return [M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(),
                                                _count(status, mtype), mtype)]
    if t in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
        if msg.seq < _count(status, mtype):
            return [_home_item(status, msg, t == "MISSION_REQUEST_INT")]
        return [_ack(msg, M.MAV_MISSION_INVALID_SEQUENCE)]
    if t in ("MISSION_COUNT", "MISSION_CLEAR_ALL"):
        return [_ack(msg, M.MAV_MISSION_UNSUPPORTED)]
    return []        # MISSION_ACK from a finished download, stray items: nothing to say
