"""Per-link telemetry scheduling.

Streams run in SIM time (`status.time_s`) so telemetry density per simulated second is the same
at any speed-up; HEARTBEAT runs in WALL time (1 Hz floor, QGC drops the link after 3.5 s) and is
also sent at once when armed state or mode changes. Every link starts with PX4-style defaults
(MAVSDK requests nothing) and is re-rated by SET_MESSAGE_INTERVAL or legacy REQUEST_DATA_STREAM.
"""
from __future__ import annotations

import math

from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.telemetry import BUILDERS
from autopilot.vehicle_api import MavResult

HEARTBEAT_ID = M.MAVLINK_MSG_ID_HEARTBEAT
MIN_INTERVAL_S = 0.001          # sim seconds; a stream can't go faster than the service calls
MAX_RATE_DATA_STREAM_HZ = 50.0

DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 2.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 5.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 5.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 10.0,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 10.0,
    M.MAVLINK_MSG_ID_VFR_HUD: 4.0,
    M.MAVLINK_MSG_ID_AOA_SSA: 4.0,            # airframes with wings only (None otherwise)
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1.0,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 1.0,
    M.MAVLINK_MSG_ID_SYSTEM_TIME: 1.0,
    M.MAVLINK_MSG_ID_RC_CHANNELS: 1.0,
    M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW: 1.0,
    M.MAVLINK_MSG_ID_SCALED_PRESSURE: 1.0,
    M.MAVLINK_MSG_ID_CURRENT_MODE: 0.5,       # and on every mode change
    M.MAVLINK_MSG_ID_EKF_STATUS_REPORT: 1.0,
    M.MAVLINK_MSG_ID_ATTITUDE_TARGET: 2.0,            # PX4's rates; armed only
    M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 1.5,
}

# ArduPilot's REQUEST_DATA_STREAM groups, restricted to what we can build (MAVLINK_COMPAT §4.3).
DATA_STREAM_GROUPS: dict[int, tuple[int, ...]] = {
    M.MAV_DATA_STREAM_RAW_SENSORS: (M.MAVLINK_MSG_ID_SCALED_PRESSURE,),
    M.MAV_DATA_STREAM_EXTENDED_STATUS: (M.MAVLINK_MSG_ID_SYS_STATUS, M.MAVLINK_MSG_ID_MISSION_CURRENT,
                                        M.MAVLINK_MSG_ID_GPS_RAW_INT),
    M.MAV_DATA_STREAM_RC_CHANNELS: (M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, M.MAVLINK_MSG_ID_RC_CHANNELS),
    M.MAV_DATA_STREAM_POSITION: (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
                                 M.MAVLINK_MSG_ID_LOCAL_POSITION_NED),
    M.MAV_DATA_STREAM_EXTRA1: (M.MAVLINK_MSG_ID_ATTITUDE, M.MAVLINK_MSG_ID_AOA_SSA),
    M.MAV_DATA_STREAM_EXTRA2: (M.MAVLINK_MSG_ID_VFR_HUD,),
    M.MAV_DATA_STREAM_EXTRA3: (M.MAVLINK_MSG_ID_SYSTEM_TIME, M.MAVLINK_MSG_ID_BATTERY_STATUS,
                               M.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
                               M.MAVLINK_MSG_ID_SIMSTATE, M.MAVLINK_MSG_ID_SIM_STATE),
}
DATA_STREAM_GROUPS[M.MAV_DATA_STREAM_ALL] = tuple(
    m for g in list(DATA_STREAM_GROUPS.values()) for m in g)

# Messages a client may stream (not one-shot replies).
STREAMABLE = frozenset(BUILDERS) - {M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, HEARTBEAT_ID}


class LinkStreams:
    """Rates and due times of one link. Intervals in seconds (sim; heartbeat: wall)."""

    def __init__(self, heartbeat_interval_s: float = 1.0, defaults: dict | None = None,
                 streamable: frozenset | None = None):
        """`defaults` (id -> Hz) and `streamable` (ids a client may rate): the vehicle's
        (DEFAULT_RATES_HZ, STREAMABLE) unless another component's (the arm's) are given."""
        self.defaults = DEFAULT_RATES_HZ if defaults is None else defaults
        self.streamable = STREAMABLE if streamable is None else streamable
        self.intervals: dict[int, float] = {m: 1.0 / hz for m, hz in self.defaults.items()}
        self.next_due: dict[int, float] = {}
        self.next_min = -math.inf            # earliest due time of any stream (fast idle path)
        self.last_t: float | None = None
        self.hb_interval_s = heartbeat_interval_s
        self.next_heartbeat_wall = -math.inf

    # -- configuration ---------------------------------------------------------------------
    def _reschedule(self, msg_id: int) -> None:
        self.next_due.pop(msg_id, None)
        self.next_min = -math.inf            # recomputed at the next due() call

    def set_interval_us(self, msg_id: int, interval_us: float) -> MavResult:
        """SET_MESSAGE_INTERVAL semantics: -1 stop, 0 default, >0 interval in microseconds."""
        if not math.isfinite(msg_id) or not math.isfinite(interval_us) or msg_id != int(msg_id):
            return MavResult.DENIED
        msg_id = int(msg_id)
        if msg_id == HEARTBEAT_ID:
            if interval_us == 0:
                self.hb_interval_s = 1.0
            elif 0 < interval_us <= 1e6:
                self.hb_interval_s = max(0.05, interval_us * 1e-6)
            else:
                return MavResult.DENIED       # a slower/stopped heartbeat would drop the link
            self.next_heartbeat_wall = -math.inf
            return MavResult.ACCEPTED
        if msg_id not in self.streamable:
            return MavResult.UNSUPPORTED
        if interval_us == -1:
            self.intervals.pop(msg_id, None)
        elif interval_us == 0:
            hz = self.defaults.get(msg_id)
            if hz:
                self.intervals[msg_id] = 1.0 / hz
            else:
                self.intervals.pop(msg_id, None)
        elif interval_us > 0:
            self.intervals[msg_id] = max(MIN_INTERVAL_S, interval_us * 1e-6)
        else:
            return MavResult.DENIED
        self._reschedule(msg_id)
        return MavResult.ACCEPTED

    def interval_us(self, msg_id: int) -> int:
        """MESSAGE_INTERVAL.interval_us: -1 disabled, 0 not available, else microseconds."""
        if msg_id == HEARTBEAT_ID:
            return int(round(self.hb_interval_s * 1e6))
        if msg_id not in self.streamable:
            return 0
        iv = self.intervals.get(msg_id)
        return -1 if iv is None else int(round(iv * 1e6))

    def request_data_stream(self, stream_id: int, rate_hz: float, start: bool) -> None:
        """Legacy REQUEST_DATA_STREAM (no ACK): rate 0 or start=0 stops the group."""
        group = DATA_STREAM_GROUPS.get(int(stream_id))
        if group is None:
            return
        if not start or not (rate_hz > 0):
            for m in group:
                self.intervals.pop(m, None)
                self._reschedule(m)
            return
        iv = 1.0 / min(float(rate_hz), MAX_RATE_DATA_STREAM_HZ)
        for m in group:
            self.intervals[m] = iv
            self._reschedule(m)

    # -- scheduling ------------------------------------------------------------------------
    def due(self, t: float) -> list[int]:
        """Ids due at sim time `t`; advances their schedule (no catch-up bursts)."""
        last = self.last_t
        self.last_t = t
        if last is not None and t < last - 1e-6:      # sim reset: start over
            self.next_due.clear()
            self.next_min = -math.inf
        if t < self.next_min:
            return []
        out = []
        nd = self.next_due
        nmin = math.inf
        for i, (m, iv) in enumerate(self.intervals.items()):
            due = nd.get(m)
            if due is None:
                # stagger first sends so streams don't all land in one frame
                due = nd[m] = t + iv * ((i * 0.6180339887) % 1.0)
            if due <= t:
                out.append(m)
                due += iv
                if due <= t:
                    due = t + iv
                nd[m] = due
            if due < nmin:
                nmin = due
        self.next_min = nmin
        return out

    def heartbeat_due(self, now_wall: float) -> bool:
        if now_wall >= self.next_heartbeat_wall:
            self.next_heartbeat_wall = now_wall + self.hb_interval_s
            return True
        return False

    def force_heartbeat(self) -> None:
        self.next_heartbeat_wall = -math.inf
