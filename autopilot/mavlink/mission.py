"""Mission protocol (MAVLink `en/services/mission.md`) for the mission, fence and rally plans.

The plans live in `autopilot.mission.store.MissionStore`; this module only moves them over the
wire (MAVLINK_COMPAT §1.7, §2.6, §3.3, §3.4, §4.4; details in docs/mavlink.md "Missions"):

- Upload (we are the requester): MISSION_COUNT -> MISSION_REQUEST_INT seq 0..n-1 -> items
  (MISSION_ITEM_INT, or legacy MISSION_ITEM with float degrees) -> one atomic `store.replace()` ->
  MISSION_ACK(ACCEPTED, opaque_id = new plan id). Every item is validated on arrival; the first bad
  one ends the upload with the specific MAV_MISSION_* error and the old plan stays. A request goes
  out again every `ITEM_TIMEOUT_S` without its item; the upload is judged by progress, as
  ArduPilot's MissionItemProtocol::update() judges it: it is given up with
  MISSION_ACK(OPERATION_CANCELLED) only after `UPLOAD_TIMEOUT_S` without a new item, however many
  re-requests that took (a link losing a quarter of its packets needs many). One upload per plan
  type at a time.
- Download is stateless: MISSION_REQUEST_LIST -> MISSION_COUNT(opaque_id); MISSION_REQUEST_INT ->
  MISSION_ITEM_INT, legacy MISSION_REQUEST -> MISSION_ITEM. ArduPilot identity: item 0 of the
  mission plan is always the current home.
- MISSION_CLEAR_ALL, MISSION_SET_CURRENT, MISSION_WRITE_PARTIAL_LIST, and (through commands.py)
  MAV_CMD_DO_SET_MISSION_CURRENT / MAV_CMD_MISSION_START.
- MISSION_CURRENT (streamed + at once on change) and MISSION_ITEM_REACHED.

pymavlink 2.4.50 lacks the `opaque_id` extension of MISSION_COUNT/MISSION_ACK and the
`mission_id`/`fence_id`/`rally_points_id` extensions of MISSION_CURRENT; the `_Ext` classes below
send them anyway (extensions do not change CRC_EXTRA; older parsers truncate them).
Nothing here raises on bad input.
"""
from __future__ import annotations

import math
import struct
import time
from dataclasses import dataclass, field

from autopilot.mavlink.dialect import mavlink as M
from autopilot.mission.items import (FRAME_GLOBAL, POSITION_FRAMES, SUPPORTED_FRAMES,
                                     MissionItem, MissionType)
from autopilot.mission.store import MAX_ITEMS, MissionStore
from autopilot.vehicle_api import CommandResult, MavResult
from sitl.geometry import finite as _finite

ITEM_TIMEOUT_S = 0.25          # wall clock; re-request an item not received within this
UPLOAD_TIMEOUT_S = 8.0         # give the upload up after this long without a new item (ArduPilot)
DONE_MEMORY_S = 10.0           # a re-sent last item after the final ACK gets that ACK again:
                               # longer than a GCS's whole retry budget (QGC: 5 tries, ~1.5 s)
SET_CURRENT_GRACE_S = 1.0      # report a just-set seq until the vehicle's status shows it
# A transfer is one round trip per item; the loop services MAVLink at ~60 Hz, so without help
# 100 items take 1.7 s. While a transfer is active, service() keeps exchanging items with the
# peer for up to BURST_BUDGET_S of wall time, stopping early after BURST_QUIET_S of silence.
BURST_BUDGET_S = 0.005
BURST_QUIET_S = 0.002
TRANSFER_LINGER_S = 0.1        # a download counts as active this long after its last request
TYPE_ALL = M.MAV_MISSION_TYPE_ALL
MISSION, FENCE, RALLY = int(MissionType.MISSION), int(MissionType.FENCE), int(MissionType.RALLY)
PLAN_TYPES = (MISSION, FENCE, RALLY)

ACCEPTED = M.MAV_MISSION_ACCEPTED
ERROR = M.MAV_MISSION_ERROR
UNSUPPORTED_FRAME = M.MAV_MISSION_UNSUPPORTED_FRAME
UNSUPPORTED = M.MAV_MISSION_UNSUPPORTED
NO_SPACE = M.MAV_MISSION_NO_SPACE
INVALID_PARAMS = (M.MAV_MISSION_INVALID_PARAM1, M.MAV_MISSION_INVALID_PARAM2,
                  M.MAV_MISSION_INVALID_PARAM3, M.MAV_MISSION_INVALID_PARAM4,
                  M.MAV_MISSION_INVALID_PARAM5_X, M.MAV_MISSION_INVALID_PARAM6_Y,
                  M.MAV_MISSION_INVALID_PARAM7)
INVALID_SEQUENCE = M.MAV_MISSION_INVALID_SEQUENCE
DENIED = M.MAV_MISSION_DENIED
CANCELLED = M.MAV_MISSION_OPERATION_CANCELLED

# Commands each plan accepts (what the executor / fence / rally code understands).
MISSION_COMMANDS = frozenset((
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TURNS,
    M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_NAV_LAND,
    M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_DELAY, M.MAV_CMD_DO_JUMP, M.MAV_CMD_DO_CHANGE_SPEED,
    M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_DO_SET_ROI, M.MAV_CMD_DO_SET_ROI_LOCATION,
    M.MAV_CMD_DO_SET_ROI_NONE, M.MAV_CMD_CONDITION_YAW, M.MAV_CMD_CONDITION_DELAY))
FENCE_VERTICES = frozenset((M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                            M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION))
FENCE_CIRCLES = frozenset((M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                           M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION))
FENCE_COMMANDS = FENCE_VERTICES | FENCE_CIRCLES | {M.MAV_CMD_NAV_FENCE_RETURN_POINT}
RALLY_COMMANDS = frozenset((M.MAV_CMD_NAV_RALLY_POINT,))
COMMANDS = {MISSION: MISSION_COMMANDS, FENCE: FENCE_COMMANDS, RALLY: RALLY_COMMANDS}
# Mission commands only omnidirectional airframes accept: DO_MOUNT_CONTROL = the body attitude
# (commander/mission_exec.py); for other airframes (no mount either) they are UNSUPPORTED.
OMNI_MISSION_COMMANDS = frozenset((M.MAV_CMD_DO_MOUNT_CONTROL,))
# Mission commands only airframes with an arm accept: DO_SET_SERVO on a joint's channel moves the
# joint when the mission reaches the item (commander/arm.py maps the PWM); UNSUPPORTED otherwise.
ARM_MISSION_COMMANDS = frozenset((M.MAV_CMD_DO_SET_SERVO,))
ATTITUDE_LIMIT_DEG = 360.0
# Mission commands whose x/y/z are a location (validated as lat/lon/alt in global frames).
POSITIONAL = frozenset((
    M.MAV_CMD_NAV_WAYPOINT, M.MAV_CMD_NAV_LOITER_UNLIM, M.MAV_CMD_NAV_LOITER_TURNS,
    M.MAV_CMD_NAV_LOITER_TIME, M.MAV_CMD_NAV_LAND, M.MAV_CMD_NAV_TAKEOFF,
    M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_DO_SET_ROI, M.MAV_CMD_DO_SET_ROI_LOCATION)) \
    | FENCE_COMMANDS | RALLY_COMMANDS
# z of these is not used (fence polygons/circles are 2-D): NaN allowed.
Z_UNUSED = FENCE_VERTICES | FENCE_CIRCLES
LAT_E7, LON_E7 = 900_000_000, 1_800_000_000
INT32 = 2 ** 31 - 1

REQ_INT, REQ_LEGACY = "MISSION_REQUEST_INT", "MISSION_REQUEST"


# -- messages with the extension fields pymavlink 2.4.50 does not know -------------------------
class MissionAckExt(M.MAVLink_mission_ack_message):
    fieldnames = M.MAVLink_mission_ack_message.fieldnames + ["opaque_id"]
    unpacker = struct.Struct("<BBBBI")

    def __init__(self, target_system, target_component, type, mission_type=0, opaque_id=0):
        super().__init__(target_system, target_component, type, mission_type)
        self._fieldnames = self.fieldnames
        self.opaque_id = opaque_id

    def pack(self, mav, force_mavlink1=False):
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.target_system, self.target_component, self.type, self.mission_type,
            self.opaque_id), force_mavlink1=force_mavlink1)


class MissionCountExt(M.MAVLink_mission_count_message):
    fieldnames = M.MAVLink_mission_count_message.fieldnames + ["opaque_id"]
    unpacker = struct.Struct("<HBBBI")

    def __init__(self, target_system, target_component, count, mission_type=0, opaque_id=0):
        super().__init__(target_system, target_component, count, mission_type)
        self._fieldnames = self.fieldnames
        self.opaque_id = opaque_id

    def pack(self, mav, force_mavlink1=False):
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.count, self.target_system, self.target_component, self.mission_type,
            self.opaque_id), force_mavlink1=force_mavlink1)


class MissionCurrentExt(M.MAVLink_mission_current_message):
    fieldnames = M.MAVLink_mission_current_message.fieldnames + [
        "mission_id", "fence_id", "rally_points_id"]
    unpacker = struct.Struct("<HHBBIII")

    def __init__(self, seq, total, mission_state, mission_mode, mission_id=0, fence_id=0,
                 rally_points_id=0):
        super().__init__(seq, total, mission_state, mission_mode)
        self._fieldnames = self.fieldnames
        self.mission_id = mission_id
        self.fence_id = fence_id
        self.rally_points_id = rally_points_id

    def pack(self, mav, force_mavlink1=False):
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.seq, self.total, self.mission_state, self.mission_mode, self.mission_id,
            self.fence_id, self.rally_points_id), force_mavlink1=force_mavlink1)


def _u(v, hi: int) -> int:
    """Clamp to an unsigned wire field (bad values -> 0)."""
    try:
        v = int(v)
    except (TypeError, ValueError, OverflowError):
        return 0
    return 0 if v < 0 else hi if v > hi else v



# -- validation / conversion -------------------------------------------------------------------
def item_from_msg(m, mtype: int, count: int, legacy: bool,
                  omni: bool = False, arm=None) -> tuple[int, MissionItem | None]:
    """MISSION_ITEM(_INT) -> (MAV_MISSION_RESULT, MissionItem or None). NaN params 1-4 are
    allowed ("default"); everything else must make sense for the plan type. `omni`: the
    airframe is omnidirectional (OMNI_MISSION_COMMANDS allowed); `arm`: its ArmConfig
    (commander/arm.py) if it has an arm (ARM_MISSION_COMMANDS allowed, checked against it)."""
    frame, cmd = int(m.frame), int(m.command)
    if frame not in SUPPORTED_FRAMES or (mtype != MISSION and frame not in POSITION_FRAMES):
        return UNSUPPORTED_FRAME, None
    if cmd not in COMMANDS[mtype] and not (
            omni and mtype == MISSION and cmd in OMNI_MISSION_COMMANDS) and not (
            arm is not None and mtype == MISSION and cmd in ARM_MISSION_COMMANDS):
        return UNSUPPORTED, None
    p = [float(m.param1), float(m.param2), float(m.param3), float(m.param4)]
    for i, v in enumerate(p):
        if math.isinf(v):
            return INVALID_PARAMS[i], None
    if cmd == M.MAV_CMD_DO_SET_SERVO:                    # p1 channel (a joint's), p2 PWM
        j = arm.joint_of_servo(int(p[0])) if _finite(p[0]) and p[0] == int(p[0]) else None
        if j is None:
            return INVALID_PARAMS[0], None
        try:
            arm.joints[j].pwm_to_rad(p[1])
        except ValueError:
            return INVALID_PARAMS[1], None
    if cmd == M.MAV_CMD_DO_MOUNT_CONTROL:                # pitch, roll, yaw [deg]; NaN = default
        for i in range(3):
            if math.isfinite(p[i]) and abs(p[i]) > ATTITUDE_LIMIT_DEG:
                return INVALID_PARAMS[i], None
    p1 = p[0]
    if cmd == M.MAV_CMD_DO_JUMP and not (_finite(p1) and p1 == int(p1) and 0 <= p1 < count):
        return INVALID_PARAMS[0], None
    if cmd in FENCE_VERTICES and not (_finite(p1) and p1 >= 3):
        return INVALID_PARAMS[0], None
    if cmd in FENCE_CIRCLES and not (_finite(p1) and p1 > 0):
        return INVALID_PARAMS[0], None
    positional = frame in POSITION_FRAMES and cmd in POSITIONAL
    z = float(m.z)
    if legacy:
        lat, lon = float(m.x), float(m.y)
        if positional or frame in POSITION_FRAMES:
            if positional and not (math.isfinite(lat) and abs(lat) <= 90.0):
                return INVALID_PARAMS[4], None
            if positional and not (math.isfinite(lon) and abs(lon) <= 180.0):
                return INVALID_PARAMS[5], None
            x = int(round(lat * 1e7)) if math.isfinite(lat) and abs(lat) <= 90.0 else 0
            y = int(round(lon * 1e7)) if math.isfinite(lon) and abs(lon) <= 180.0 else 0
        else:                                   # raw param5/6 (frame MISSION)
            x = int(round(lat)) if math.isfinite(lat) and abs(lat) <= INT32 else 0
            y = int(round(lon)) if math.isfinite(lon) and abs(lon) <= INT32 else 0
    else:
        x, y = int(m.x), int(m.y)
        if positional and abs(x) > LAT_E7:
            return INVALID_PARAMS[4], None
        if positional and abs(y) > LON_E7:
            return INVALID_PARAMS[5], None
    if math.isinf(z) or (positional and cmd not in Z_UNUSED and not math.isfinite(z)):
        return INVALID_PARAMS[6], None              # NaN z only where z is not used
    return ACCEPTED, MissionItem(int(m.seq), frame, cmd, _u(m.current, 255),
                                 _u(m.autocontinue, 255), p[0], p[1], p[2], p[3], x, y, z, mtype)


def home_item(status) -> MissionItem | None:
    h = status.home
    if h is None:
        return None
    return MissionItem(0, FRAME_GLOBAL, M.MAV_CMD_NAV_WAYPOINT, 0, 1, 0.0, 0.0, 0.0, 0.0,
                       max(-LAT_E7, min(LAT_E7, int(round(h.lat_deg * 1e7)))),
                       max(-LON_E7, min(LON_E7, int(round(h.lon_deg * 1e7)))),
                       float(h.alt_amsl_m), MISSION)


def item_message(it: MissionItem, dst: tuple[int, int], mtype: int, legacy: bool):
    args = (dst[0], dst[1], it.seq, it.frame, it.command, it.current, it.autocontinue,
            it.param1, it.param2, it.param3, it.param4)
    if legacy:
        if it.frame in POSITION_FRAMES:
            x, y = it.x / 1e7, it.y / 1e7
        else:
            x, y = float(it.x), float(it.y)
        return M.MAVLink_mission_item_message(*args, x, y, float(it.z), mtype)
    return M.MAVLink_mission_item_int_message(*args, int(it.x), int(it.y), float(it.z), mtype)


# -- transactions --------------------------------------------------------------------------------
@dataclass(slots=True)
class _Upload:
    link: object
    src: tuple[int, int]
    mtype: int
    first: int                     # first seq requested (0, or a partial write's start)
    last: int                      # last seq requested
    count: int                     # items of the resulting plan (DO_JUMP target check)
    base: tuple | None             # partial write: the plan the items are spliced into
    kind: str                      # request type for a new seq (mirrors the peer's items)
    last_kind: str = REQ_INT       # type of the last request sent (retries alternate)
    next_seq: int = 0
    sent_wall: float = 0.0
    progress_wall: float = 0.0     # start, or the last item that moved the upload on
    retries: int = 0               # re-requests since the last progress (statistics)
    items: list = field(default_factory=list)


@dataclass(slots=True)
class _Done:
    link: object
    src: tuple[int, int]
    last_seq: int
    result: int
    opaque: int
    wall: float


class MissionService:
    """Owned by GcsService (`ctx`: sysid, vehicle, links, statustext)."""

    def __init__(self, store: MissionStore, ctx):
        self.store = store
        self.ctx = ctx
        self.sysid = ctx.sysid
        self.vehicle = ctx.vehicle
        self._uploads: dict[int, _Upload] = {}
        self._done: dict[int, _Done] = {}
        self._peer_kind: dict[tuple, str] = {}        # (link id, src) -> request kind that worked
        self._plan_version = 0
        self._current_key = None
        self._seq_override = None        # (seq, old seq, wall): set-current not yet in status
        self._xfer_link = None                        # link of the transfer in progress
        self._xfer_until = 0.0                        # perf_counter() end of a download's burst
        self.bursts = 0
        self.uploads_completed = 0
        self.uploads_failed = 0
        self.rerequests = 0               # item requests repeated on a timeout (statistics)
        store.on_change(self._on_store_change)
        self._handlers = {
            "MISSION_COUNT": self._on_count,
            "MISSION_ITEM_INT": self._on_item,
            "MISSION_ITEM": self._on_item,
            "MISSION_REQUEST_LIST": self._on_request_list,
            "MISSION_REQUEST_INT": self._on_request,
            "MISSION_REQUEST": self._on_request,
            "MISSION_ACK": self._on_ack,
            "MISSION_CLEAR_ALL": self._on_clear_all,
            "MISSION_SET_CURRENT": self._on_set_current,
            "MISSION_WRITE_PARTIAL_LIST": self._on_write_partial,
            "MISSION_REQUEST_PARTIAL_LIST": self._on_request_partial,
        }

    MESSAGE_TYPES = frozenset(("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM",
                               "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                               "MISSION_ACK", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
                               "MISSION_WRITE_PARTIAL_LIST", "MISSION_REQUEST_PARTIAL_LIST"))

    # -- entry points ----------------------------------------------------------------------
    def handle(self, ln, m, status, now: float) -> None:
        """One inbound MISSION_* message (already known not to be our own echo)."""
        if m.target_system not in (0, self.sysid) or m.target_component not in (0, 1):
            return
        h = self._handlers.get(m.get_type())
        if h is not None:
            h(ln, m, status, now, (m.get_srcSystem(), m.get_srcComponent()))

    def service(self, status, now: float) -> None:
        """Every GcsService.service(): retries/timeouts, ITEM_REACHED, MISSION_CURRENT on change."""
        if self._uploads:
            for mtype, up in list(self._uploads.items()):
                if now - up.progress_wall > UPLOAD_TIMEOUT_S:     # first: re-sent old items
                    del self._uploads[mtype]                      # (which re-request at once)
                    self.uploads_failed += 1                      # must not keep it alive
                    self._ack(up.link, up.src, CANCELLED, mtype)
                    continue
                if now - up.sent_wall < ITEM_TIMEOUT_S:
                    continue
                up.retries += 1
                self.rerequests += 1
                # alternate: legacy-only scripts ignore REQUEST_INT, strict ones the legacy one
                self._request(up, now, REQ_LEGACY if up.last_kind == REQ_INT else REQ_INT)
        if self._xfer_link is not None:
            self._burst(status)
        if self.vehicle is not None:
            for seq in self.vehicle.drain_mission_reached():
                self._broadcast(M.MAVLink_mission_item_reached_message(_u(seq, 0xFFFF)))
        if status is None:
            return
        seq = self._reported_seq(status, now)
        key = (seq, status.mission_state, status.custom_mode == self.ctx.modes.roles.auto,
               self._plan_version, status.home is None)
        if key != self._current_key:
            self._current_key = key
            self._broadcast(self.mission_current(status, seq))

    def _burst(self, status) -> None:
        ln = self._xfer_link
        t = time.perf_counter()
        dispatch = self.ctx.dispatch
        if not self._uploads and t >= self._xfer_until:
            self._xfer_link = None
            return
        self.bursts += 1
        end, quiet = t + BURST_BUDGET_S, t + BURST_QUIET_S
        while t < end and t < quiet and self._xfer_link is ln:
            time.sleep(0)                             # let a same-process peer run
            msgs = ln.poll()
            t = time.perf_counter()
            if msgs:
                dispatch(ln, msgs, status, self.ctx.wall())
                quiet = t + BURST_QUIET_S

    def _reported_seq(self, status, now: float) -> int:
        """status.mission_seq, or the seq just set until the vehicle's status shows it."""
        ov = self._seq_override
        if ov is not None:
            seq, old, t = ov
            if status.mission_seq == old and now - t < SET_CURRENT_GRACE_S:
                return seq
            self._seq_override = None
        return status.mission_seq

    # -- telemetry -------------------------------------------------------------------------
    def total(self, status) -> int:
        return self.count_for(MISSION, status)

    def mission_current(self, status, seq: int | None = None):
        """MISSION_CURRENT (ArduPilot: total counts home, item 0)."""
        if seq is None:
            seq = self._reported_seq(status, self.ctx.wall())
        mode = 1 if status.custom_mode == self.ctx.modes.roles.auto else 2
        st = self.store
        return MissionCurrentExt(_u(seq, 0xFFFF), _u(self.total(status), 0xFFFF),
                                 _u(status.mission_state, 255), mode,
                                 _u(st.plan_id(MISSION), 0xFFFFFFFF),
                                 _u(st.plan_id(FENCE), 0xFFFFFFFF),
                                 _u(st.plan_id(RALLY), 0xFFFFFFFF))

    # -- commands (called by commands.CommandDispatcher) -----------------------------------
    def command(self, command: int, p: tuple, status) -> tuple[CommandResult, list]:
        """DO_SET_MISSION_CURRENT / MISSION_START -> (result, messages to broadcast)."""
        if command == M.MAV_CMD_DO_SET_MISSION_CURRENT:
            seq = p[0]
            if _finite(seq) and seq == -1:
                return CommandResult.ok(), [self.mission_current(status)]   # "no change"
            if not _finite(seq) or seq != int(seq) or not 0 <= seq <= 0xFFFF:
                return CommandResult(MavResult.DENIED, "Mission: bad item number"), []
            return self.set_current(int(seq), status)
        if command == M.MAV_CMD_MISSION_START:
            first, last = (0 if v != v else v for v in p[:2])       # NaN: default; inf: bad
            if not _finite(first, last) or first != int(first) or last != int(last) or not 0 <= first <= 0xFFFF \
                    or not 0 <= last <= 0xFFFF:
                return CommandResult(MavResult.DENIED, "Mission: bad start/end item"), []
            return self.vehicle.mission_start(int(first), int(last)), []
        return CommandResult(MavResult.UNSUPPORTED), []

    def set_current(self, seq: int, status) -> tuple[CommandResult, list]:
        r = self.vehicle.mission_set_current(seq)
        if r.result == MavResult.ACCEPTED:
            self._seq_override = (seq, status.mission_seq, self.ctx.wall())
            return r, [self.mission_current(status, seq)]
        return r, [self.mission_current(status)]

    # -- upload ----------------------------------------------------------------------------
    def _on_count(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        if mtype not in PLAN_TYPES:
            self._ack(ln, src, UNSUPPORTED, mtype)
            return
        if not self._may_write(ln, src, mtype):
            self._ack(ln, src, DENIED, mtype)
            return
        count = int(m.count)
        self._uploads.pop(mtype, None)               # same GCS: a new COUNT restarts
        self._done.pop(mtype, None)
        if count < 0 or count > MAX_ITEMS:
            self._ack(ln, src, NO_SPACE, mtype)
            return
        if count == 0:
            self._finish_replace(ln, src, mtype, (), -1, now)
            return
        self._start(ln, src, mtype, 0, count - 1, count, None, now)

    def _on_write_partial(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        if mtype not in PLAN_TYPES:
            self._ack(ln, src, UNSUPPORTED, mtype)
            return
        if not self._may_write(ln, src, mtype):
            self._ack(ln, src, DENIED, mtype)
            return
        base = self.plan_view(mtype, status)
        start, end = int(m.start_index), int(m.end_index)
        if end == -1:
            end = start
        if not 0 <= start <= end < len(base):
            self._ack(ln, src, INVALID_SEQUENCE, mtype)
            return
        self._uploads.pop(mtype, None)
        self._done.pop(mtype, None)
        self._start(ln, src, mtype, start, end, len(base), base, now)

    def _start(self, ln, src, mtype, first, last, count, base, now) -> None:
        kind = self._peer_kind.get((id(ln), src))
        up = _Upload(ln, src, mtype, first, last, count, base, kind or REQ_INT, next_seq=first,
                     progress_wall=now)
        self._uploads[mtype] = up
        self._request(up, now)

    def _may_write(self, ln, src, mtype) -> bool:
        up = self._uploads.get(mtype)
        return up is None or (up.link is ln and up.src == src)

    def _on_item(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        up = self._uploads.get(mtype)
        seq = int(m.seq)
        if up is None or up.link is not ln or up.src != src:
            d = self._done.get(mtype)
            if d is not None and d.link is ln and d.src == src and seq == d.last_seq \
                    and now - d.wall <= DONE_MEMORY_S:
                self._ack(ln, src, d.result, mtype, d.opaque)    # our final ACK was lost
            return
        legacy = m.get_type() == "MISSION_ITEM"
        if seq != up.next_seq:                                   # no progress (ArduPilot)
            if up.first <= seq < up.next_seq:                    # re-sent: idempotent
                if seq == up.next_seq - 1:
                    self._request(up, now)                       # it missed our request
                return
            self._ack(ln, src, INVALID_SEQUENCE, mtype)          # ArduPilot-style, not fatal
            self._request(up, now)
            return
        result, item = item_from_msg(m, mtype, up.count, legacy,
                                     omni=self.ctx.capabilities.full_attitude,
                                     arm=self.ctx.arm_config())
        if result != ACCEPTED:
            del self._uploads[mtype]
            self.uploads_failed += 1
            self._ack(ln, src, result, mtype)
            return
        kind = REQ_LEGACY if legacy else REQ_INT       # answer a peer in its own dialect
        if kind != up.kind or (id(ln), src) not in self._peer_kind:
            up.kind = kind
            self._peer_kind[(id(ln), src)] = kind
            if len(self._peer_kind) > 64:
                self._peer_kind.pop(next(iter(self._peer_kind)))
        up.items.append(item)
        up.next_seq += 1
        up.retries = 0
        up.progress_wall = now
        if up.next_seq <= up.last:
            self._request(up, now)
            return
        del self._uploads[mtype]
        items = up.items
        if up.base is not None:
            items = list(up.base[:up.first]) + items + list(up.base[up.last + 1:])
        self._finish_replace(ln, src, mtype, items, up.last, now)

    def _finish_replace(self, ln, src, mtype, items, last_seq, now) -> None:
        try:
            opaque = self.store.replace(mtype, items)
            result = ACCEPTED
            self.uploads_completed += 1
        except Exception:                      # store refused (ValueError) or could not save
            opaque, result = 0, ERROR
            self.uploads_failed += 1
        self._done[mtype] = _Done(ln, src, last_seq, result, opaque, now)
        self._ack(ln, src, result, mtype, opaque)

    def _request(self, up: _Upload, now: float, kind: str | None = None) -> None:
        kind = kind or up.kind
        cls = (M.MAVLink_mission_request_int_message if kind == REQ_INT
               else M.MAVLink_mission_request_message)
        up.link.send(cls(up.src[0], up.src[1], up.next_seq, up.mtype))
        up.last_kind = kind
        up.sent_wall = now
        self._xfer_link = up.link

    def _on_ack(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        up = self._uploads.get(mtype)
        if up is None or up.link is not ln or up.src != src or m.type == ACCEPTED:
            return                              # end of a download, or noise
        del self._uploads[mtype]                # the GCS cancelled / failed the upload
        self.uploads_failed += 1
        self._ack(ln, src, CANCELLED, mtype)

    def _on_clear_all(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        types = PLAN_TYPES if mtype == TYPE_ALL else (mtype,) if mtype in PLAN_TYPES else ()
        if not types:
            self._ack(ln, src, UNSUPPORTED, mtype)
            return
        if not all(self._may_write(ln, src, t) for t in types):
            self._ack(ln, src, DENIED, mtype)
            return
        try:
            for t in types:
                self._uploads.pop(t, None)
                self._done.pop(t, None)
                self.store.clear(t)
        except Exception:
            self._ack(ln, src, ERROR, mtype)
            return
        self._ack(ln, src, ACCEPTED, mtype)

    # -- download --------------------------------------------------------------------------
    def count_for(self, mtype: int, status) -> int:
        n = self.store.count(mtype)
        if mtype == MISSION and status is not None and status.home is not None:
            return max(1, n)
        return n

    def item_for(self, mtype: int, seq: int, status) -> MissionItem | None:
        if mtype == MISSION and seq == 0 and status is not None:
            h = home_item(status)
            if h is not None:
                return h
        items = self.store.items(mtype)
        return items[seq] if 0 <= seq < len(items) else None

    def plan_view(self, mtype: int, status) -> tuple:
        """The plan as a download shows it (mission: current home at item 0)."""
        return tuple(self.item_for(mtype, i, status) for i in range(self.count_for(mtype, status)))

    def _on_request_list(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        if mtype not in PLAN_TYPES:
            self._ack(ln, src, UNSUPPORTED, mtype)
            return
        ln.send(MissionCountExt(src[0], src[1], _u(self.count_for(mtype, status), 0xFFFF), mtype,
                                _u(self.store.plan_id(mtype), 0xFFFFFFFF)))

    def _on_request(self, ln, m, status, now, src) -> None:
        mtype = int(m.mission_type)
        if mtype not in PLAN_TYPES:
            self._ack(ln, src, UNSUPPORTED, mtype)
            return
        it = self.item_for(mtype, int(m.seq), status)
        if it is None:
            self._ack(ln, src, INVALID_SEQUENCE, mtype)
            return
        ln.send(item_message(it, src, mtype, m.get_type() == "MISSION_REQUEST"))
        self._xfer_link, self._xfer_until = ln, time.perf_counter() + TRANSFER_LINGER_S

    def _on_request_partial(self, ln, m, status, now, src) -> None:
        # MISSION_REQUEST_PARTIAL_LIST: not supported (no GCS we target uses it); full
        # downloads and per-item MISSION_REQUEST_INT work.
        self._ack(ln, src, UNSUPPORTED, int(m.mission_type))

    # -- set current -----------------------------------------------------------------------
    def _on_set_current(self, ln, m, status, now, src) -> None:
        r, msgs = self.set_current(int(m.seq), status)
        for msg in msgs:
            self._broadcast(msg)
        if r.reason:
            self.ctx.statustext(M.MAV_SEVERITY_WARNING, r.reason)

    # -- helpers ---------------------------------------------------------------------------
    def _ack(self, ln, dst, result: int, mtype: int, opaque: int = 0) -> None:
        ln.send(MissionAckExt(dst[0], dst[1], _u(result, 255), _u(mtype, 255),
                              _u(opaque, 0xFFFFFFFF)))

    def _broadcast(self, msg) -> None:
        for ln in self.ctx.links:
            if ln.has_peer:
                ln.send(msg)

    def _on_store_change(self, mtype: int) -> None:
        self._plan_version += 1


__all__ = ["MissionService", "MissionAckExt", "MissionCountExt", "MissionCurrentExt",
           "item_from_msg", "ITEM_TIMEOUT_S", "UPLOAD_TIMEOUT_S"]
