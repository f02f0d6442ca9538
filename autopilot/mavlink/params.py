"""Parameter protocol over ParamStore, ArduPilot C-cast encoding.

- PARAM_REQUEST_LIST: every parameter as PARAM_VALUE, index 0..N-1 and count N (the store's
  sorted order), paced by a wall-clock token bucket so loopback UDP never drops a burst.
- PARAM_REQUEST_READ by name (index -1) or index; unknown -> PARAM_ERROR.
- PARAM_SET -> ParamStore.set; ALWAYS answered with PARAM_VALUE (new or unchanged value), plus a
  STATUSTEXT with the reason on rejection. Changes are broadcast only to links whose first list
  request has been answered (QGC drops early index-65535 values). PARAM_SET's param_type is not
  checked (ArduPilot ignores it, and MAVProxy sends REAL32 after an FTP download); the value
  must fit the parameter's own type (integral for int types, in range, finite).
- MAV_CMD_PREFLIGHT_STORAGE p1: 0 reload params.parm, 1 save now, 2 reset to defaults
  (`storage_command`, called by the command dispatcher).
- MAVLink FTP `@PARAM/param.pck` through `self.ftp` (autopilot/mavlink/ftp.py).
"""
from __future__ import annotations

import math

from autopilot.mavlink import ftp as _ftp
from autopilot.mavlink.dialect import mavlink as M
from autopilot.vehicle_api import MavResult

RATE_PER_S = 5000.0          # PARAM_VALUE per second per link during a list dump
BURST = 100                  # at most this many per service call


class _DumpState:
    __slots__ = ("next_index", "allowance", "last_wall", "listed")

    def __init__(self):
        self.next_index: int | None = None
        self.allowance = 0.0
        self.last_wall = 0.0
        self.listed = False      # a full list has been sent on this link


class ParamService:
    def __init__(self, params, ctx, rate_per_s: float = RATE_PER_S, burst: int = BURST):
        self.params = params
        self.ctx = ctx               # GcsService: statustext(), links
        self.rate = rate_per_s
        self.burst = burst
        self._state: dict[int, _DumpState] = {}
        self._changed: dict[str, None] = {}     # changed by others (commander), to broadcast
        self._muted: set[str] = set()
        params.on_change(self._on_change)
        self.active_dumps = 0
        self.ftp = _ftp.FtpServer(params, getattr(ctx, "sysid", 1))
    def on_ftp(self, link, msg) -> None:
        """FILE_TRANSFER_PROTOCOL: the param.pck server's replies (a burst can be several)."""
        for reply in self.ftp.handle(link, msg):
            link.send(reply)

    def _st(self, link) -> _DumpState:
        st = self._state.get(id(link))
        if st is None:
            st = self._state[id(link)] = _DumpState()
        return st

    def _on_change(self, name: str, value: float) -> None:
        if name not in self._muted:
            self._changed[name] = None

    def value_msg(self, name: str, index: int | None = None):
        p = self.params
        meta = p.meta(name)
        v = float(p.get(name))
        if not math.isfinite(v):
            v = 0.0
        return M.MAVLink_param_value_message(
            name.encode("ascii", errors="replace")[:16], v, meta.mav_type, len(p),
            p.index_of(name) if index is None else index)

    def _error(self, link, msg, name: str, index: int, code: int) -> None:
        link.send(M.MAVLink_param_error_message(
            msg.get_srcSystem(), msg.get_srcComponent(),
            name.encode("ascii", errors="replace")[:16], index, code))

    # -- inbound -------------------------------------------------------------------------------
    def handle_request_list(self, link, msg, now_wall: float) -> None:
        st = self._st(link)
        if st.next_index is None:
            self.active_dumps += 1
        st.next_index = 0
        st.allowance = float(self.burst)
        st.last_wall = now_wall

    def handle_request_read(self, link, msg) -> None:
        p = self.params
        idx = msg.param_index
        if idx >= 0:
            name = p.name_at(idx)
            if name is None:
                self._error(link, msg, "", idx, M.MAV_PARAM_ERROR_DOES_NOT_EXIST)
                return
        else:
            name = _name(msg.param_id)
            if name not in p:
                self._error(link, msg, name, -1, M.MAV_PARAM_ERROR_DOES_NOT_EXIST)
                return
        link.send(self.value_msg(name))

    def handle_set(self, link, msg) -> None:
        p = self.params
        name = _name(msg.param_id)
        if name not in p:
            self._error(link, msg, name, -1, M.MAV_PARAM_ERROR_DOES_NOT_EXIST)
            self.ctx.statustext(M.MAV_SEVERITY_WARNING, f"Param: unknown parameter {name}", link)
            return
        before = p.get(name)
        self._muted.add(name)
        try:
            ok, why = p.set(name, float(msg.param_value))
        except Exception as exc:                      # storage failure etc.: report, don't die
            ok, why = False, f"{name}: {exc}"
        finally:
            self._muted.discard(name)
        reply = self.value_msg(name)
        link.send(reply)
        if not ok:
            self.ctx.statustext(M.MAV_SEVERITY_WARNING, f"Param: {why}", link)
        elif p.get(name) != before:
            for other in self.ctx.links:
                if other is not link and self._st(other).listed:
                    other.send(reply)

    def storage_command(self, action) -> tuple[int, str]:
        """MAV_CMD_PREFLIGHT_STORAGE param1 -> (MAV_RESULT, reason for a STATUSTEXT or "").

        0 read: values = defaults + params.parm again; 1 write: save now; 2 reset every value
        (but SYSID_THISMAV) to its airframe default and save. -1/NaN: nothing to do for
        parameters (QGC sends that when it means the mission store). Changed values go out as
        PARAM_VALUE to listed links like any other change."""
        p = self.params
        if action is None or action != action or action == -1:
            return int(MavResult.ACCEPTED), ""
        if not math.isfinite(action) or action != int(action):
            return int(MavResult.DENIED), "Params: storage action must be 0, 1 or 2"
        a = int(action)
        try:
            if a == 0:
                if p.storage_path is None:
                    return int(MavResult.FAILED), "Params: no storage (no state dir)"
                warnings = p.reload()
                if warnings:
                    return int(MavResult.ACCEPTED), f"Params: reloaded, {len(warnings)} bad lines"
                return int(MavResult.ACCEPTED), ""
            if a == 1:
                if p.storage_path is None:
                    return int(MavResult.FAILED), "Params: no storage (no state dir)"
                p.save()
                return int(MavResult.ACCEPTED), ""
            if a == 2:
                p.reset_to_defaults()
                return int(MavResult.ACCEPTED), ""
        except (OSError, UnicodeDecodeError) as exc:
            return int(MavResult.FAILED), f"Params: storage failed: {exc}"[:100]
        return int(MavResult.UNSUPPORTED), ""

    # -- outbound ------------------------------------------------------------------------------
    def service(self, now_wall: float) -> None:
        if self._changed:
            names, self._changed = list(self._changed), {}
            for ln in self.ctx.links:
                if self._st(ln).listed:
                    for n in names:
                        ln.send(self.value_msg(n))
        if not self.active_dumps:
            return
        names = self.params.names()
        n_total = len(names)
        for ln in self.ctx.links:
            st = self._state.get(id(ln))
            if st is None or st.next_index is None:
                continue
            st.allowance = min(float(self.burst),
                               st.allowance + (now_wall - st.last_wall) * self.rate)
            st.last_wall = now_wall
            n = int(st.allowance)
            if n <= 0:
                continue
            i0 = st.next_index
            i1 = min(n_total, i0 + n)
            for i in range(i0, i1):
                ln.send(self.value_msg(names[i], i))
            st.allowance -= i1 - i0
            st.next_index = i1
            if i1 >= n_total:
                st.next_index = None
                st.listed = True
                self.active_dumps -= 1


def _name(pid) -> str:
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return str(pid).split("\0", 1)[0].strip()
