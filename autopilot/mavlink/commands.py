"""COMMAND_LONG / COMMAND_INT: one dispatcher, one COMMAND_ACK per command.

Both message kinds become a `Cmd` (params p1..p7; for COMMAND_INT p5/p6 are the raw x/y ints and
`frame` is set). Handlers return an `Outcome`: the MAV_RESULT, an optional reason (sent as
STATUSTEXT) and messages to send after the ACK. Retransmissions of a non-idempotent command
(same requester, command and params within `DUPLICATE_WINDOW_S`) get the first ACK again
without re-running it. NaN params mean "default / unchanged"; NaN/inf/absurd values that matter
are DENIED. Handlers never raise: a bug becomes FAILED.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

from autopilot.mavlink import frames, standard_modes
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.frames import FrameError, degE7
from autopilot.mavlink.telemetry import BUILDERS
from autopilot.vehicle_api import CommandResult, MavResult
from sitl.geo import GeoOrigin
from sitl.geometry import finite as _finite

DUPLICATE_WINDOW_S = 1.0
_UNSUPPORTED_FRAME = getattr(M, "MAV_RESULT_COMMAND_UNSUPPORTED_MAV_FRAME", MavResult.DENIED)
FORCE_ARM_MAGIC = 2989
FORCE_DISARM_MAGIC = 21196

SEV_CRITICAL = M.MAV_SEVERITY_CRITICAL
SEV_WARNING = M.MAV_SEVERITY_WARNING
SEV_INFO = M.MAV_SEVERITY_INFO

ID_AUTOPILOT_VERSION = M.MAVLINK_MSG_ID_AUTOPILOT_VERSION
ID_HOME_POSITION = M.MAVLINK_MSG_ID_HOME_POSITION
ID_MESSAGE_INTERVAL = M.MAVLINK_MSG_ID_MESSAGE_INTERVAL
UNSUPPORTED_REQUESTS = frozenset((300, 395, 397))   # PROTOCOL_VERSION, COMPONENT_INFO/METADATA


@dataclass(slots=True)
class Cmd:
    command: int
    p: tuple                 # p1..p7 (index 0..6)
    frame: int | None        # COMMAND_INT frame, None for COMMAND_LONG
    src_sys: int
    src_comp: int

    @property
    def is_int(self) -> bool:
        return self.frame is not None


@dataclass(slots=True)
class Outcome:
    result: int
    reason: str = ""
    severity: int = SEV_WARNING
    send: list = field(default_factory=list)     # messages after the ACK (requesting link)
    broadcast: bool = False                      # send `send` on every link instead


def _nan(v) -> bool:
    return v != v


def _from_result(r: CommandResult, severity: int = SEV_WARNING) -> Outcome:
    res = int(r.result)
    sev = SEV_INFO if res == MavResult.ACCEPTED else severity
    return Outcome(res, r.reason or "", sev)


def cmd_from_long(msg) -> Cmd:
    return Cmd(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5,
                             msg.param6, msg.param7), None, msg.get_srcSystem(),
               msg.get_srcComponent())


def cmd_from_int(msg) -> Cmd:
    return Cmd(msg.command, (msg.param1, msg.param2, msg.param3, msg.param4, msg.x, msg.y,
                             msg.z), msg.frame, msg.get_srcSystem(), msg.get_srcComponent())


class CommandDispatcher:
    """Maps MAV_CMDs onto VehicleApi; `ctx` (the GcsService) supplies status, streams, params,
    the vehicle type's mode table (`ctx.modes`) and the vehicle's capabilities (`ctx.capabilities`)."""

    NON_IDEMPOTENT = frozenset((
        M.MAV_CMD_COMPONENT_ARM_DISARM, M.MAV_CMD_NAV_TAKEOFF, M.MAV_CMD_NAV_LAND,
        M.MAV_CMD_NAV_RETURN_TO_LAUNCH, M.MAV_CMD_DO_SET_MODE, M.MAV_CMD_NAV_LOITER_UNLIM,
        M.MAV_CMD_DO_REPOSITION, M.MAV_CMD_DO_SET_HOME, M.MAV_CMD_CONDITION_YAW,
        M.MAV_CMD_DO_CHANGE_SPEED, M.MAV_CMD_MISSION_START, M.MAV_CMD_DO_FLIGHTTERMINATION,
        M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, M.MAV_CMD_DO_SET_STANDARD_MODE,
        M.MAV_CMD_INJECT_FAILURE))

    def __init__(self, vehicle, ctx):
        self.vehicle = vehicle
        self.ctx = ctx
        self._recent: dict[tuple, tuple] = {}     # (sys, comp, cmd) -> (key, wall, outcome)
        self.executed = 0
        self.handlers = {
            M.MAV_CMD_COMPONENT_ARM_DISARM: self._arm_disarm,
            M.MAV_CMD_DO_SET_MODE: self._do_set_mode,
            M.MAV_CMD_NAV_TAKEOFF: self._takeoff,
            M.MAV_CMD_NAV_LAND: lambda c, s, ln: _from_result(self.vehicle.land()),
            M.MAV_CMD_NAV_RETURN_TO_LAUNCH:
                lambda c, s, ln: _from_result(self.vehicle.return_to_launch()),
            M.MAV_CMD_NAV_LOITER_UNLIM:
                lambda c, s, ln: _from_result(self.vehicle.set_mode(self.ctx.modes.roles.loiter)),
            M.MAV_CMD_MISSION_START: self._mission_command,
            M.MAV_CMD_DO_SET_MISSION_CURRENT: self._mission_command,
            M.MAV_CMD_DO_REPOSITION: self._reposition,
            M.MAV_CMD_DO_CHANGE_SPEED: self._change_speed,
            M.MAV_CMD_CONDITION_YAW: self._condition_yaw,
            M.MAV_CMD_DO_SET_HOME: self._set_home,
            M.MAV_CMD_REQUEST_MESSAGE: self._request_message,
            M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: self._request_capabilities,
            M.MAV_CMD_GET_HOME_POSITION:
                lambda c, s, ln: self._send_message(ID_HOME_POSITION, s, ln, 0),
            M.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_message_interval,
            M.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_message_interval,
            M.MAV_CMD_RUN_PREARM_CHECKS: self._run_prearm_checks,
            M.MAV_CMD_PREFLIGHT_STORAGE: self._preflight_storage,
            M.MAV_CMD_DO_FLIGHTTERMINATION: self._flight_termination,
            M.MAV_CMD_DO_SET_STANDARD_MODE: self._set_standard_mode,
            M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN: self._reboot,
            M.MAV_CMD_INJECT_FAILURE: self._inject_failure,
            M.MAV_CMD_DO_SET_SERVO: self.do_set_servo,
            M.MAV_CMD_DO_SET_ACTUATOR: self.do_set_actuator,
        }

    # -- entry -------------------------------------------------------------------------------
    def handle(self, cmd: Cmd, status, link, now_wall: float) -> Outcome:
        """Execute (or recognise a retransmission of) one command; never raises."""
        dup_key = None
        if cmd.command in self.NON_IDEMPOTENT:
            key = tuple(None if _nan(v) else v for v in cmd.p) + (cmd.frame,)
            dup_key = (cmd.src_sys, cmd.src_comp, cmd.command)
            prev = self._recent.get(dup_key)
            if prev is not None and prev[0] == key and now_wall - prev[1] <= DUPLICATE_WINDOW_S:
                return Outcome(prev[2].result)         # same ACK, no re-run, no new text
        handler = self.handlers.get(cmd.command)
        if handler is None:
            out = Outcome(MavResult.UNSUPPORTED)
        else:
            try:
                out = handler(cmd, status, link)
                self.executed += 1
            except FrameError as exc:
                out = Outcome(MavResult.DENIED, f"Command {cmd.command}: {exc}")
            except Exception as exc:                   # never let a bug kill the link
                out = Outcome(MavResult.FAILED, f"Command {cmd.command} failed: {exc}"[:200])
        if dup_key is not None:
            self._recent[dup_key] = (key, now_wall, out)
            if len(self._recent) > 256:
                self._recent.pop(next(iter(self._recent)))
        return out

    # -- vehicle actions -----------------------------------------------------------------------
    def _arm_disarm(self, c: Cmd, status, link) -> Outcome:
        p1, p2 = c.p[0], c.p[1]
        if not _finite(p1) or p1 not in (0.0, 1.0):
            return Outcome(MavResult.DENIED, "Arm: param1 must be 0 or 1")
        force = _finite(p2) and int(p2) in (FORCE_ARM_MAGIC, FORCE_DISARM_MAGIC)
        if p1 == 1.0:
            return _from_result(self.vehicle.arm(force=force), SEV_CRITICAL)
        return _from_result(self.vehicle.disarm(force=force), SEV_CRITICAL)

    def _do_set_mode(self, c: Cmd, status, link) -> Outcome:
        p1, p2 = c.p[0], c.p[1]
        if not _finite(p1) or not int(p1) & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Outcome(MavResult.UNSUPPORTED, "Mode: only custom modes are supported")
        if not _finite(p2) or p2 != int(p2) or not 0 <= p2 <= 255:
            return Outcome(MavResult.DENIED, "Mode: bad mode number")
        return _from_result(self.vehicle.set_mode(int(p2)))

    def _takeoff(self, c: Cmd, status, link) -> Outcome:
        alt = c.p[6]
        if _nan(alt) or alt == 0:
            alt = math.nan                               # vehicle's default takeoff altitude
        elif not _finite(alt):
            return Outcome(MavResult.DENIED, "Takeoff: bad altitude")
        elif c.is_int and c.frame in frames.AMSL_FRAMES:
            alt = alt - frames.home_alt_amsl(status)
        if _finite(alt) and not 0.0 < alt <= 10_000.0:
            return Outcome(MavResult.DENIED, f"Takeoff: altitude {alt:g} m out of range")
        return _from_result(self.vehicle.takeoff(float(alt)))

    def _reposition(self, c: Cmd, status, link) -> Outcome:
        p = c.p
        if c.is_int:
            frame = c.frame
            lat, lon = degE7(p[4]), degE7(p[5])
            if p[4] == 0 and p[5] == 0:                  # "unset" from some senders
                lat = lon = math.nan
        else:
            frame = M.MAV_FRAME_GLOBAL                   # ArduPilot's default for COMMAND_LONG
            lat, lon = p[4], p[5]
        if frame not in frames.GLOBAL_FRAMES:
            return Outcome(_UNSUPPORTED_FRAME, f"Reposition: unsupported frame {frame}")
        pos = frames.global_to_ned(status, lat, lon, p[6], frame)
        # p4 yaw: radians, as MAVSDK and QGroundControl (PX4 plugin) send it, although
        # common.xml lists degrees; NaN = keep the current yaw behaviour
        yaw = None if not _finite(p[3]) else float(p[3])
        flags = int(p[1]) if _finite(p[1]) else 0
        change_mode = bool(flags & M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE)
        return _from_result(self.vehicle.reposition(pos, yaw, change_mode))

    def _change_speed(self, c: Cmd, status, link) -> Outcome:
        speed = c.p[1]
        if _nan(speed) or speed == -1:
            return Outcome(MavResult.ACCEPTED)           # "no change"
        if not _finite(speed) or not 0.0 <= speed <= 200.0:
            return Outcome(MavResult.DENIED, f"Speed: {speed:g} m/s out of range")
        return _from_result(self.vehicle.change_speed(float(speed)))

    def _condition_yaw(self, c: Cmd, status, link) -> Outcome:
        ang, rate, direction, rel = c.p[0], c.p[1], c.p[2], c.p[3]
        if not _finite(ang) or abs(ang) > 3600.0:
            return Outcome(MavResult.DENIED, "Yaw: bad angle")
        rate = 0.0 if not _finite(rate) else rate
        direction = int(direction) if _finite(direction) else 0
        direction = 1 if direction > 0 else -1 if direction < 0 else 0
        relative = _finite(rel) and rel != 0
        return _from_result(self.vehicle.condition_yaw(math.radians(ang), math.radians(rate),
                                                       relative, direction))

    def _set_home(self, c: Cmd, status, link) -> Outcome:
        p = c.p
        if _finite(p[0]) and p[0] == 1:
            return _from_result(self.vehicle.set_home(None))
        if c.is_int:
            frame = c.frame
            lat, lon = degE7(p[4]), degE7(p[5])
        else:
            frame = M.MAV_FRAME_GLOBAL
            lat, lon = p[4], p[5]
        alt = p[6]
        if not (_finite(lat) and _finite(lon) and _finite(alt)) or abs(lat) > 90 \
                or abs(lon) > 180 or not frames.ALT_LIMITS_M[0] <= alt <= frames.ALT_LIMITS_M[1]:
            return Outcome(MavResult.DENIED, "Home: bad location")
        if frame in frames.RELATIVE_FRAMES:
            alt = alt + frames.home_alt_amsl(status)
        elif frame not in frames.AMSL_FRAMES:
            return Outcome(MavResult.DENIED, f"Home: unsupported frame {frame}")
        return _from_result(self.vehicle.set_home(GeoOrigin(float(lat), float(lon), float(alt))))

    # -- messages and streams ------------------------------------------------------------------
    def _send_message(self, msg_id: int, status, link, target: float) -> Outcome:
        builder = BUILDERS.get(msg_id)
        if builder is None:
            return Outcome(MavResult.UNSUPPORTED)
        msg = builder(status, self.ctx.ident)
        if msg is None:
            return Outcome(MavResult.FAILED)              # e.g. no home yet
        return Outcome(MavResult.ACCEPTED, send=[msg], broadcast=_finite(target) and target == 2)


    def _request_message(self, c: Cmd, status, link) -> Outcome:
        mid = c.p[0]
        if not _finite(mid) or mid != int(mid) or not 0 <= mid <= 0xFFFFFF:
            return Outcome(MavResult.DENIED)
        mid = int(mid)
        if mid in UNSUPPORTED_REQUESTS:
            return Outcome(MavResult.UNSUPPORTED)
        if mid == M.MAVLINK_MSG_ID_AVAILABLE_MODES:
            q = c.p[1]
            idx = 0 if not _finite(q) else int(q)
            msgs = standard_modes.available_modes(self.ctx.modes, idx)
            if not msgs:
                return Outcome(MavResult.DENIED, f"AVAILABLE_MODES: no mode {idx}")
            return Outcome(MavResult.ACCEPTED, send=msgs)
        if mid == M.MAVLINK_MSG_ID_CURRENT_MODE:
            return Outcome(MavResult.ACCEPTED, send=[standard_modes.current_mode(self.ctx.modes,
                                                                          status.custom_mode)])
        if mid == ID_MESSAGE_INTERVAL:
            q = c.p[1]
            if not _finite(q) or not 0 <= q <= 0xFFFF:
                return Outcome(MavResult.DENIED)
            return Outcome(MavResult.ACCEPTED, send=[interval_message(q, link.streams)])
        return self._send_message(mid, status, link, c.p[6])

    def _request_capabilities(self, c: Cmd, status, link) -> Outcome:
        if _finite(c.p[0]) and c.p[0] == 1:
            return self._send_message(ID_AUTOPILOT_VERSION, status, link, 0)
        return Outcome(MavResult.ACCEPTED)

    def _set_message_interval(self, c: Cmd, status, link) -> Outcome:
        return set_message_interval(c, link, self.ctx.links, _autopilot_streams)

    def _get_message_interval(self, c: Cmd, status, link) -> Outcome:
        return get_message_interval(c, link.streams)

    def _run_prearm_checks(self, c: Cmd, status, link) -> Outcome:
        if status.armed:
            return Outcome(MavResult.DENIED, "PreArm: vehicle is armed")
        out = Outcome(MavResult.ACCEPTED)
        texts = [f"PreArm: {f}" for f in status.prearm_failures] or (
            [] if status.prearm_ok else ["PreArm: checks failing"])
        if not texts:
            texts = ["PreArm: all checks passed"]
        for t in texts:
            self.ctx.statustext(SEV_CRITICAL if status.prearm_failures else SEV_INFO, t)
        return out

    def _mission_command(self, c: Cmd, status, link) -> Outcome:
        """MISSION_START / DO_SET_MISSION_CURRENT: autopilot/mavlink/mission.py."""
        r, msgs = self.ctx.mission_protocol.command(c.command, c.p, status)
        out = _from_result(r)
        out.send, out.broadcast = msgs, True          # MISSION_CURRENT to every link
        return out

    def _set_standard_mode(self, c: Cmd, status, link) -> Outcome:
        std = c.p[0]
        custom = self.ctx.modes.from_standard(int(std)) if _finite(std) else None
        if custom is None:
            return Outcome(MavResult.FAILED, f"No standard mode {std}")
        return _from_result(self.vehicle.set_mode(custom))

    def _flight_termination(self, c: Cmd, status, link) -> Outcome:
        if not _finite(c.p[0]) or c.p[0] <= 0.5:
            return Outcome(MavResult.ACCEPTED)          # p1 < 0.5: "no termination" (spec)
        return _from_result(self.vehicle.terminate_flight(), SEV_CRITICAL)

    def _reboot(self, c: Cmd, status, link) -> Outcome:
        """p1 = 1: restart the autopilot (the simulation keeps running); 0: nothing."""
        p1 = c.p[0]
        if not _finite(p1) or p1 == 0:
            return Outcome(MavResult.ACCEPTED)
        if p1 != 1:                                   # 1.5 is not "reboot" (ArduPilot: == 1)
            return Outcome(MavResult.UNSUPPORTED, "Reboot: only p1 = 1 (reboot) is supported")
        if status.armed:
            return Outcome(MavResult.DENIED, "Reboot: disarm first")
        self.vehicle.request_reboot()
        return Outcome(MavResult.ACCEPTED, "Rebooting autopilot", SEV_INFO)

    def _preflight_storage(self, c: Cmd, status, link) -> Outcome:
        # p1: 0 reload params.parm, 1 save, 2 reset to defaults (ParamService.storage_command)
        result, reason = self.ctx.params.storage_command(c.p[0])
        return Outcome(result, reason)

    # -- the arm (docs/mavlink.md "Arm"; maps: commander/arm.py) ------------------------------
    def do_set_servo(self, c: Cmd, status, link) -> Outcome:
        """MAV_CMD_DO_SET_SERVO: p1 output channel (a joint's: 9, 10), p2 PWM [us] over the
        joint's range (SERVOn_MIN/TRIM/MAX). No arm: UNSUPPORTED (no servo outputs)."""
        cfg = self.ctx.arm_config()
        if cfg is None:
            return Outcome(MavResult.UNSUPPORTED, "Servo: this airframe has no servo outputs")
        ch, pwm = c.p[0], c.p[1]
        if not _finite(ch) or ch != int(ch):
            return Outcome(MavResult.DENIED, "Servo: bad channel")
        j = cfg.joint_of_servo(int(ch))
        if j is None:
            chans = ", ".join(str(x.servo) for x in cfg.joints)
            return Outcome(MavResult.DENIED, f"Servo {int(ch)}: not an arm channel ({chans})")
        try:
            rad = cfg.joints[j].pwm_to_rad(float(pwm))
        except ValueError as exc:
            return Outcome(MavResult.DENIED, f"Servo {int(ch)}: {exc}")
        vals = [None] * len(cfg.joints)
        vals[j] = rad
        return _from_result(self.vehicle.set_arm_joints(vals))

    def do_set_actuator(self, c: Cmd, status, link) -> Outcome:
        """MAV_CMD_DO_SET_ACTUATOR: p1, p2 = joints 1, 2 normalized to [-1, 1] over each joint's
        range, NaN = unchanged; p7 = actuator set index, only 0 (actuators 1-6); p3-p6 are not
        assigned (ignored). All NaN or out of [-1, 1]: DENIED."""
        cfg = self.ctx.arm_config()
        if cfg is None:
            return Outcome(MavResult.UNSUPPORTED, "Actuator: this airframe has no actuators")
        p7 = c.p[6]
        if _finite(p7) and p7 != 0:
            return Outcome(MavResult.DENIED, f"Actuator: no actuator set {p7:g} (only 0)")
        vals = []
        for j, joint in enumerate(cfg.joints):
            v = c.p[j]
            if _nan(v):
                vals.append(None)
                continue
            try:
                vals.append(joint.norm_to_rad(float(v)))
            except ValueError as exc:
                return Outcome(MavResult.DENIED, f"Actuator {j + 1}: {exc}")
        if all(v is None for v in vals):
            return Outcome(MavResult.DENIED, "Actuator: no value given (all NaN)")
        return _from_result(self.vehicle.set_arm_joints(vals))

    # -- simulation ----------------------------------------------------------------------------
    def _inject_failure(self, c: Cmd, status, link) -> Outcome:
        """MAV_CMD_INJECT_FAILURE: p1 FAILURE_UNIT, p2 FAILURE_TYPE, p3 instance (0 all, 1 first).

        Only when SIM_FAULT_ENABLE = 1 (mavlink#1331: "only if specifically enabled"); the fault
        spec (simbridge.faults, docs/faults.md) goes to `vehicle.inject_fault(spec)`. Motors
        (FAILURE_UNIT_SYSTEM_MOTOR): OFF / OK, p3 = motor 1..n or 0 = all, anything else
        DENIED; spec {"motor": {"instance": p3, "mode": "off" | "ok"}}."""
        store = self.ctx.params.params                 # ParamService -> its ParamStore
        enabled = store.get("SIM_FAULT_ENABLE") if "SIM_FAULT_ENABLE" in store else 0
        if not enabled:
            return Outcome(MavResult.DENIED, "Failure injection disabled (SIM_FAULT_ENABLE=0)")
        unit, ftype, inst = c.p[0], c.p[1], c.p[2]
        if not (_finite(unit) and _finite(ftype)) or unit != int(unit) or ftype != int(ftype):
            return Outcome(MavResult.DENIED, "Failure injection: bad unit or type")
        if int(unit) == _FU_MOTOR:
            return self._inject_motor_failure(int(ftype), inst)
        if _finite(inst) and int(inst) not in (0, 1):
            return Outcome(MavResult.UNSUPPORTED,
                           f"Failure injection: no instance {int(inst)} (one of each sensor)")
        spec = INJECT_FAILURE_SPECS.get((int(unit), int(ftype)))
        if spec is None:
            return Outcome(MavResult.UNSUPPORTED,
                           f"Failure injection: unit {int(unit)} type {int(ftype)} not supported")
        return _from_result(self.vehicle.inject_fault({k: {f: list(x) if isinstance(x, list) else x
                                        for f, x in v.items()} for k, v in spec.items()}))

    def _inject_motor_failure(self, ftype: int, inst) -> Outcome:
        """FAILURE_UNIT_SYSTEM_MOTOR: FAILURE_TYPE_OFF stops motor `inst` (1-based, 0 = all),
        FAILURE_TYPE_OK restores it; the vehicle records it and forwards the spec."""
        if ftype not in (_FT_OK, _FT_OFF):
            return Outcome(MavResult.UNSUPPORTED,
                           f"Failure injection: motor failure type {ftype} not supported")
        n = self.ctx.capabilities.n_motors or None
        if not _finite(inst) or inst != int(inst) or inst < 0 or (n is not None and inst > n):
            return Outcome(MavResult.DENIED, f"Failure injection: no motor {inst:g}"
                           + (f" (1..{n}, 0 = all)" if n else ""))
        mode = "off" if ftype == _FT_OFF else "ok"
        return _from_result(self.vehicle.inject_fault({"motor": {"instance": int(inst), "mode": mode}}),
                            SEV_CRITICAL)


# (FAILURE_UNIT, FAILURE_TYPE) -> simbridge fault spec; everything else is UNSUPPORTED
_FU_GYRO, _FU_ACCEL, _FU_MAG, _FU_BARO, _FU_GPS = 0, 1, 2, 3, 4
_FU_MOTOR = 101                    # FAILURE_UNIT_SYSTEM_MOTOR: see _inject_motor_failure
_FT_OK, _FT_OFF, _FT_GARBAGE, _FT_WRONG = 0, 1, 3, 4
_GPS_DEGRADED = {"gps": {"mode": "degraded", "noise_scale": 5.0, "fix_type": 2, "satellites": 5}}
INJECT_FAILURE_SPECS = {
    (_FU_GPS, _FT_OK): {"gps": {"mode": "ok"}},
    (_FU_GPS, _FT_OFF): {"gps": {"mode": "lost"}},
    (_FU_GPS, _FT_WRONG): _GPS_DEGRADED,
    (_FU_GPS, _FT_GARBAGE): _GPS_DEGRADED,
    (_FU_MAG, _FT_OK): {"mag": {"clear": True}},
    (_FU_MAG, _FT_WRONG): {"mag": {"disturbance_gauss": [0.3, 0.0, 0.0], "frame": "body"}},
    (_FU_BARO, _FT_OK): {"baro": {"clear": True}},
    (_FU_BARO, _FT_WRONG): {"baro": {"drift_m_per_s": 0.5, "offset_m": 0.0}},
    (_FU_GYRO, _FT_OK): {"imu": {"gyro_bias_step_rad_s": [0.0, 0.0, 0.0]}},
    (_FU_GYRO, _FT_WRONG): {"imu": {"gyro_bias_step_rad_s": [0.05, 0.05, 0.05]}},
    (_FU_ACCEL, _FT_OK): {"imu": {"accel_bias_step_m_s2": [0.0, 0.0, 0.0]}},
    (_FU_ACCEL, _FT_WRONG): {"imu": {"accel_bias_step_m_s2": [0.5, 0.5, 0.5]}},
}


def _autopilot_streams(link):
    return link.streams


def interval_message(msg_id, streams):
    """MESSAGE_INTERVAL for `msg_id` as `streams` (one link's table of one component) has it."""
    return M.MAVLink_message_interval_message(int(msg_id) & 0xFFFF,
                                              streams.interval_us(int(msg_id)))


def set_message_interval(c: Cmd, link, links, streams_of) -> Outcome:
    """MAV_CMD_SET_MESSAGE_INTERVAL on `link`'s stream table (`streams_of(link)`), or on every
    link's when param 7 is 2 (all links, as ArduPilot's response_target 2 does)."""
    mid, us = c.p[0], c.p[1]
    if not _finite(mid) or not _finite(us):
        return Outcome(MavResult.DENIED)
    targets = links if (_finite(c.p[6]) and c.p[6] == 2) else [link]
    res = MavResult.ACCEPTED
    for ln in targets:
        res = streams_of(ln).set_interval_us(mid, us)
    return Outcome(int(res))


def get_message_interval(c: Cmd, streams) -> Outcome:
    """MAV_CMD_GET_MESSAGE_INTERVAL: MESSAGE_INTERVAL from `streams`."""
    mid = c.p[0]
    if not _finite(mid) or not 0 <= mid <= 0xFFFF:
        return Outcome(MavResult.DENIED)
    return Outcome(MavResult.ACCEPTED, send=[interval_message(mid, streams)])
