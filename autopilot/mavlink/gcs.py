"""GcsService: the MAVLink ground-station layer in one object the autopilot loop calls.

    gcs = GcsService(["udpout:127.0.0.1:14550", "udpin:0.0.0.0:14551"], sysid=1,
                     airframe=airframe, params=store, vehicle=commander)
    ...every frame (or every few):  gcs.service(status)

`service()` polls every link without blocking, turns messages into VehicleApi calls, then sends
whatever is due (heartbeat in wall time, streams in sim time, paced param dumps, STATUSTEXT).
Nothing raised by a handler escapes; `errors` / `last_error` count and keep what went wrong.
"""
from __future__ import annotations

import time

from autopilot.commander.arm import ArmConfig, joint_limits
from autopilot.commander.mode_table import ModeTable
from autopilot.commander.vehicles import mode_table_for
from autopilot.mavlink import signing
from autopilot.mavlink.arm_component import ArmComponent
from autopilot.mavlink.commands import (SEV_WARNING, CommandDispatcher, Outcome, cmd_from_int,
                                        cmd_from_long)
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.frames import (FrameError, attitude_body_rates, attitude_thrust_body,
                                      global_target, local_target, sample_time_s)
from autopilot.mavlink.links import open_links
from autopilot.mavlink.mission import MissionService
from autopilot.mavlink.params import ParamService
from autopilot.mavlink.streams import LinkStreams
from autopilot.mavlink.telemetry import BUILDERS, Identity, heartbeat, statustext_chunks
from autopilot.mavlink.textlimit import TextLimiter
from autopilot.mission.store import MissionStore
from autopilot.vehicle_api import VehicleCapabilities

_MISSION_TYPES = MissionService.MESSAGE_TYPES
_OURS = (1, 140)                  # our components' compids (the vehicle, the arm)


class GcsService:
    def __init__(self, urls: list[str], sysid: int, airframe, params, vehicle,
                 wall_clock=time.monotonic, unix_clock=time.time,
                 missions: MissionStore | None = None, state_dir=None, tlog=None,
                 capabilities: VehicleCapabilities | None = None,
                 modes: ModeTable | None = None):
        """`tlog`: an object with `tap(raw_packet, outgoing)` (autopilot.logs.TlogWriter) that
        every link hands each raw packet sent and received; None: no telemetry log.
        `capabilities` (default: from the airframe) and `modes` (default: the mode table of
        `airframe.vehicle`) must be the vehicle's own: pass the Commander's `caps` / `modes`."""
        if not 1 <= int(sysid) <= 254:
            raise ValueError(f"sysid {sysid} must be 1..254")
        self.sysid = int(sysid)
        self.vehicle = vehicle
        # full attitude: full-pose SET_ATTITUDE_TARGET and mission attitudes; motors: INJECT_FAILURE
        self.capabilities = capabilities if capabilities is not None \
            else VehicleCapabilities.from_airframe(airframe)
        self.modes = modes if modes is not None else mode_table_for(airframe.vehicle)
        self.wall = wall_clock
        self.ident = Identity(self.sysid, int(airframe.mav_type_id), name=str(airframe.name),
                              wall_time=unix_clock, modes=self.modes)
        self.links = open_links(list(urls), self.sysid, wall_clock)
        self.tlog = tlog
        for ln in self.links:
            ln.streams = LinkStreams()
            ln.tap = tlog.tap if tlog is not None else None
        self.commands = CommandDispatcher(vehicle, self)
        self.params = ParamService(params, self)
        # the arm (airframes with one): its own component, compid 140 (arm_component.py)
        self._arm_cfg: ArmConfig | None = None
        self._arm_params = params
        self.arm = None
        self._arm_limits = joint_limits(airframe)
        if self.capabilities.n_arm_joints:
            self._arm_cfg = ArmConfig.from_params(params, self.capabilities.n_arm_joints,
                                                  self._arm_limits)
            params.on_change(self._arm_param_changed)
            self.arm = ArmComponent(self)
        self.ident.arm_config = self.arm_config
        self.status = None
        self._hb_state = None
        self._home_sent = None           # the home last pushed (ArduPilot sends MSG_HOME on set)
        self._texts: list = []          # (message, link or None = all)
        self._text_id = 0
        self.text_limiter = TextLimiter()   # every STATUSTEXT, whoever asks (textlimit.py)
        self.errors = 0
        self.rejected_targets = 0
        self.last_error: str = ""
        self.gcs_unix_time_us: int | None = None     # last SYSTEM_TIME from a GCS
        self._handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": self._on_command,
            "COMMAND_INT": self._on_command,
            "SET_MODE": self._on_set_mode,
            "REQUEST_DATA_STREAM": self._on_request_data_stream,
            "PARAM_REQUEST_LIST": self._on_param_list,
            "PARAM_REQUEST_READ": self._on_param_read,
            "PARAM_SET": self._on_param_set,
            "FILE_TRANSFER_PROTOCOL": self._on_ftp,
            "SET_POSITION_TARGET_LOCAL_NED": self._on_target,
            "SET_POSITION_TARGET_GLOBAL_INT": self._on_target,
            "MANUAL_CONTROL": self._on_manual_control,
            "SETUP_SIGNING": self._on_setup_signing,
            "SET_ATTITUDE_TARGET": self._on_attitude_target,
            "SYSTEM_TIME": self._on_system_time,
            "TIMESYNC": self._on_timesync,
            "PING": self._on_ping,
        }
        self.signing_store = signing.SigningStore(state_dir)
        for i, ln in enumerate(self.links):          # keys set earlier survive a restart
            key = self.signing_store.get(ln.url)
            if key is not None:
                ln.set_signing(key, signing.now_timestamp(), i)
        self._signing_check_wall = 0.0
        self.missions = missions if missions is not None else MissionStore()
        self.mission_protocol = MissionService(self.missions, self)
        self.ident.missions = self.mission_protocol      # MISSION_CURRENT builder
        for t in _MISSION_TYPES:
            self._handlers[t] = self._on_mission

    # -- public --------------------------------------------------------------------------------
    def service(self, status) -> None:
        """Poll, dispatch, send what is due. Cheap when idle; never raises."""
        self.status = status
        now = self.wall()
        handlers = self._handlers
        for ln in self.links:
            msgs = ln.poll()
            if msgs:
                for m in msgs:
                    h = handlers.get(m.get_type())
                    if h is None:
                        continue
                    if m.get_srcSystem() == self.sysid and m.get_srcComponent() in _OURS:
                        continue                               # our own echo
                    try:
                        h(ln, m, status, now)
                    except Exception as exc:
                        self._fail(exc, m)
        if now - self._signing_check_wall > 1.0:
            self._signing_check_wall = now
            for ln in self.links:
                signing.keep_timestamp_current(ln.mav)
                for enc in ln.component_encoders.values():
                    signing.keep_timestamp_current(enc)
        try:
            self.mission_protocol.service(status, now)
        except Exception as exc:
            self._fail(exc, None)
        try:
            self._send_due(status, now)
        except Exception as exc:
            self._fail(exc, None)

    def statustext(self, severity: int, text: str, link=None) -> bool:
        """Queue STATUSTEXT to all links (or one); text > 50 chars goes out in chunks. Every
        text passes the shared rate limiter (repeats and floods are suppressed and counted):
        False when this one was suppressed."""
        try:
            text = str(text)
            n_chunks = 1 + max(0, len(text) - 1) // 50
            if not self.text_limiter.allow(int(severity), text, n_chunks, self.wall()):
                return False
            self._text_id = self._text_id % 65535 + 1
            for msg in statustext_chunks(severity, text, self._text_id):
                self._texts.append((msg, link))
            return True
        except Exception as exc:
            self._fail(exc, None)
            return False

    def last_gcs_heartbeat_wall(self) -> float | None:
        """Wall-clock time of the latest GCS HEARTBEAT on any link (None: never)."""
        ts = [ln.last_gcs_heartbeat_wall for ln in self.links
              if ln.last_gcs_heartbeat_wall is not None]
        return max(ts) if ts else None

    def close(self) -> None:
        for ln in self.links:
            ln.close()

    def arm_config(self) -> ArmConfig | None:
        """The arm's joint ranges and PWM maps (commander/arm.py); None without an arm."""
        return self._arm_cfg

    def _arm_param_changed(self, name: str, value: float) -> None:
        if name.startswith(("ARM_J", "SERVO")):
            self._arm_cfg = ArmConfig.from_params(self._arm_params,
                                                  self.capabilities.n_arm_joints,
                                                  self._arm_limits)

    # -- sending -------------------------------------------------------------------------------
    def _send_due(self, status, now: float) -> None:
        note = self.text_limiter.report(now)
        if note is not None:
            for msg in statustext_chunks(M.MAV_SEVERITY_INFO, note, 0):
                self._texts.append((msg, None))
        if self._texts:          # first: the text saying why goes before the HEARTBEAT showing it
            texts, self._texts = self._texts, []
            for msg, link in texts:
                for ln in ([link] if link is not None else self.links):
                    ln.send(msg)
        hb_state = (status.armed, status.custom_mode, status.guided_active)
        if hb_state != self._hb_state:
            mode_changed = self._hb_state is not None and hb_state[1] != self._hb_state[1]
            self._hb_state = hb_state
            for ln in self.links:
                ln.streams.force_heartbeat()
                if mode_changed and ln.has_peer:
                    ln.send(BUILDERS[M.MAVLINK_MSG_ID_CURRENT_MODE](status, self.ident))
        home = status.home
        if home is not self._home_sent:
            self._home_sent = home
            if home is not None:
                msgs = (BUILDERS[M.MAVLINK_MSG_ID_HOME_POSITION](status, self.ident),
                        BUILDERS[M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN](status, self.ident))
                for ln in self.links:
                    if ln.has_peer:
                        for msg in msgs:
                            ln.send(msg)
        t = status.time_s
        built: dict | None = None
        for ln in self.links:
            if not ln.has_peer:
                continue
            st = ln.streams
            if now >= st.next_heartbeat_wall and st.heartbeat_due(now):
                ln.send(heartbeat(status, self.ident))
            if t >= st.next_min:
                due = st.due(t)
                if due:
                    if built is None:
                        built = {}
                    for mid in due:
                        msg = built.get(mid, False)
                        if msg is False:
                            try:
                                msg = BUILDERS[mid](status, self.ident)
                            except Exception as exc:
                                self._fail(exc, None)
                                msg = None
                            built[mid] = msg
                        if msg is not None:
                            ln.send(msg)
        if self.arm is not None:
            self.arm.send_due(status, now)
        p = self.params
        if p.active_dumps or p._changed:
            p.service(now)

    def _fail(self, exc: Exception, msg) -> None:
        self.errors += 1
        self.last_error = f"{type(exc).__name__}: {exc} (while handling {msg and msg.get_type()})"

    def _for_us(self, m, comp_ok=(0, 1)) -> bool:
        return m.target_system in (0, self.sysid) and m.target_component in comp_ok

    # -- inbound handlers ------------------------------------------------------------------------
    def _on_heartbeat(self, ln, m, status, now) -> None:
        if m.type == M.MAV_TYPE_GCS:
            ln.last_gcs_heartbeat_wall = now

    def _on_command(self, ln, m, status, now) -> None:
        if self.arm is not None and m.target_system in (0, self.sysid) \
                and self.arm.addressed(m):
            self.arm.on_command(ln, m, status, now)
            return
        if not self._for_us(m):
            return
        cmd = cmd_from_long(m) if m.get_type() == "COMMAND_LONG" else cmd_from_int(m)
        out: Outcome = self.commands.handle(cmd, status, ln, now)
        ln.send(M.MAVLink_command_ack_message(cmd.command & 0xFFFF, int(out.result), 0, 0,
                                              cmd.src_sys, cmd.src_comp))
        for msg in out.send:
            for target in (self.links if out.broadcast else [ln]):
                target.send(msg)
        if out.reason:
            self.statustext(out.severity, out.reason)

    def _on_set_mode(self, ln, m, status, now) -> None:
        if m.target_system != self.sysid:
            return
        if not m.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            self.statustext(SEV_WARNING, "Mode: only custom modes are supported")
            return
        r = self.vehicle.set_mode(int(m.custom_mode))
        if r.reason:
            self.statustext(SEV_WARNING, r.reason)

    def _on_request_data_stream(self, ln, m, status, now) -> None:
        if not self._for_us(m):
            return
        ln.streams.request_data_stream(m.req_stream_id, float(m.req_message_rate),
                                       bool(m.start_stop))

    def _on_param_list(self, ln, m, status, now) -> None:
        if self._for_us(m):
            self.params.handle_request_list(ln, m, now)

    def _on_param_read(self, ln, m, status, now) -> None:
        if self._for_us(m):
            self.params.handle_request_read(ln, m)

    def _on_param_set(self, ln, m, status, now) -> None:
        if self._for_us(m):
            self.params.handle_set(ln, m)

    def _on_ftp(self, ln, m, status, now) -> None:
        self.params.on_ftp(ln, m)

    def _on_mission(self, ln, m, status, now) -> None:
        self.mission_protocol.handle(ln, m, status, now)

    def dispatch(self, ln, msgs, status, now) -> None:
        """Handle messages polled outside service() (mission transfer bursts)."""
        for m in msgs:
            h = self._handlers.get(m.get_type())
            if h is None or (m.get_srcSystem() == self.sysid and m.get_srcComponent() in _OURS):
                continue
            try:
                h(ln, m, status, now)
            except Exception as exc:
                self._fail(exc, m)

    def _on_target(self, ln, m, status, now) -> None:
        if self.arm is not None and m.get_type() == "SET_POSITION_TARGET_LOCAL_NED" \
                and m.target_system in (0, self.sysid) and self.arm.addressed(m):
            self.arm.on_target(ln, m, status, now)
            return
        if not self._for_us(m):
            return
        try:
            if m.get_type() == "SET_POSITION_TARGET_LOCAL_NED":
                pos, vel, acc, yaw, yaw_rate = local_target(status, m)
            else:
                pos, vel, acc, yaw, yaw_rate = global_target(status, m)
        except FrameError:
            self.rejected_targets += 1
            return
        if pos is None and vel is None and acc is None and yaw is None and yaw_rate is None:
            return
        self.vehicle.set_guided_target(pos, vel, acc, yaw, yaw_rate,
                                       sample_time_s=sample_time_s(status, m.time_boot_ms))

    def _on_attitude_target(self, ln, m, status, now) -> None:
        """SET_ATTITUDE_TARGET: attitude + ArduCopter thrust (climb-rate meaning) in GUIDED.
        type_mask 128 (attitude ignored, body rates only) is not supported: ignored.
        Omnidirectional airframes also take the body rates (feed-forward) and the upstream
        thrust_body extension (type_mask 32, frames.attitude_thrust_body)."""
        if not self._for_us(m):
            return
        mask = int(m.type_mask)
        if mask & 128:
            self.rejected_targets += 1
            return
        thrust = None if mask & 64 else float(m.thrust)
        q = tuple(float(v) for v in m.q)
        if self.capabilities.full_attitude:
            try:
                rates, thrust_body = attitude_body_rates(m), attitude_thrust_body(m)
            except FrameError:
                self.rejected_targets += 1
                return
            r = self.vehicle.set_attitude_target(
                q, thrust, body_rates_frd_rad_s=rates, thrust_body=thrust_body,
                sample_time_s=sample_time_s(status, m.time_boot_ms))
        else:
            r = self.vehicle.set_attitude_target(q, thrust)
        if r.result != 0:
            self.rejected_targets += 1

    def _on_setup_signing(self, ln, m, status, now) -> None:
        """SETUP_SIGNING on this link: enable (key, timestamp) or disable (all zero)."""
        if m.target_system != self.sysid:
            return
        key = bytes(bytearray(m.secret_key))
        if len(key) != 32:
            return
        link_id = self.links.index(ln)
        ts = int(m.initial_timestamp)
        if not any(key) and ts == 0:
            ln.set_signing(None, 0, link_id)
            self.signing_store.set(ln.url, None)
            self.statustext(M.MAV_SEVERITY_INFO, f"Signing disabled on link {link_id}", ln)
            return
        why = signing.setup_problem(key, ts)
        if why:                                   # SETUP_SIGNING has no ACK: say why, once
            self.statustext(M.MAV_SEVERITY_WARNING, f"Signing: {why}", ln)
            return
        ln.set_signing(key, max(ts, signing.now_timestamp()), link_id)
        self.signing_store.set(ln.url, key)
        self.statustext(M.MAV_SEVERITY_INFO, f"Signing enabled on link {link_id}", ln)

    def _on_manual_control(self, ln, m, status, now) -> None:
        if m.target != self.sysid:
            return

        def axis(v, lo):
            v = float(v)
            return max(lo, min(1000.0, v)) / 1000.0
        self.vehicle.manual_control(axis(m.x, -1000.0), axis(m.y, -1000.0), axis(m.z, 0.0),
                                    axis(m.r, -1000.0))

    def _on_system_time(self, ln, m, status, now) -> None:
        if m.time_unix_usec > 0:
            self.gcs_unix_time_us = int(m.time_unix_usec)

    def _on_timesync(self, ln, m, status, now) -> None:
        if m.tc1 == 0:
            ln.send(M.MAVLink_timesync_message(int(status.time_s * 1e9), m.ts1))

    def _on_ping(self, ln, m, status, now) -> None:
        if m.target_system == 0 and m.target_component == 0:
            ln.send(M.MAVLink_ping_message(m.time_usec, m.seq, m.get_srcSystem(),
                                           m.get_srcComponent()))


__all__ = ["GcsService"]
