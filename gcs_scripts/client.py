"""One pymavlink ground-station client for the scripts and the end-to-end tests.

    v = Vehicle("udpin:127.0.0.1:14550")
    v.connect()                                   # first HEARTBEAT of an autopilot (component 1)
    v.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
    v.prepare_guided()                            # GUIDED first, then the pre-arm checks
    v.arm()
    v.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, 10.0)
    v.wait(lambda: -v.pos()[2] > 9.9, "take-off altitude", sim_s=60)
    v.land()

Everything received goes through `pump`/`recv`, which keep the last message of each type from
the vehicle (`last`), its STATUSTEXTs, COMMAND_ACKs and PARAM_VALUEs, and the vehicle's clock.
Waits have two limits: simulated seconds, measured on the vehicle's `time_boot_ms` (so a script
behaves the same at any `sitl --speedup`), and wall seconds (a dead link). The sim clock counts
from the first time-stamped message it sees, never from 0: a vehicle that has been up for longer
than a wait's limit does not time the wait out at once; a reboot (time going back) continues it.
Failures raise `ClientError` subclasses: `NoHeartbeat`, `WaitTimeout`, `CommandError` (with the
COMMAND_ACK's result), `ParamError`.
"""
from __future__ import annotations

import math
import os
import struct
import time
from dataclasses import dataclass, field
from typing import Callable

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

M = mavutil.mavlink
ACCEPTED = M.MAV_RESULT_ACCEPTED
#: ArduCopter's mode numbers (pymavlink's table), used when the vehicle lists no AVAILABLE_MODES
ARDUCOPTER_MODES = {name: num for num, name in mavutil.mode_mapping_acm.items()}
# SET_POSITION_TARGET_LOCAL_NED type masks (bit set = field ignored)
MASK_POS = 0b110111111000             # position only
MASK_PVA = 0b110000000000             # position + velocity + acceleration, no yaw / yaw rate
# SET_ATTITUDE_TARGET: bit 6 throttle ignored, bits 0-2 body rates ignored
ATT_IGNORE_RATES_THRUST = 0b01000111
ATT_IGNORE_THRUST = 0b01000000
FORCE_DISARM = 21196                  # MAV_CMD_COMPONENT_ARM_DISARM param2: disarm even in flight


class ClientError(RuntimeError):
    """Something the vehicle did not do (or did not answer)."""


class NoHeartbeat(ClientError):
    pass


class WaitTimeout(ClientError):
    pass


class CommandError(ClientError):
    """A COMMAND_LONG not answered, or answered with another result than the one wanted."""

    def __init__(self, command: int, result: int | None, expect: int | None = ACCEPTED,
                 ack=None):
        self.command, self.result, self.expect, self.ack = command, result, expect, ack
        if result is None:
            super().__init__(f"command {command}: no COMMAND_ACK")
        else:
            super().__init__(f"command {command} answered {result}, wanted {expect}")


class ParamError(ClientError):
    pass


def f32(v: float) -> float:
    """`v` as the float32 a PARAM_VALUE carries."""
    return struct.unpack("<f", struct.pack("<f", float(v)))[0]


def param_name(pid) -> str:
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return str(pid).split("\0", 1)[0]


class SimClock:
    """The vehicle's time from `time_boot_ms`, and a continuous sim time for waits.

    `boot_s`: the largest time_boot_ms seen in this boot (None before the first stamped message).
    `total_s`: simulated seconds since the first stamped message, continued over a reboot. Only
    time going forward moves it: a message stamped in the past (out of order, or a cached sample
    re-sent) changes nothing; a reboot is recognised from SYSTEM_TIME alone (`current=True`),
    the vehicle's own clock report, going back by more than RESET_S.
    """

    RESET_S = 5.0

    def __init__(self) -> None:
        self.boot_s: float | None = None
        self.total_s = 0.0
        self.reboots = 0

    @property
    def known(self) -> bool:
        return self.boot_s is not None

    def update(self, t_s: float, current: bool = False) -> None:
        if self.boot_s is None:
            self.boot_s = t_s
        elif t_s > self.boot_s:
            self.total_s += t_s - self.boot_s
            self.boot_s = t_s
        elif current and t_s < self.boot_s - self.RESET_S:
            self.reboots += 1
            self.total_s += t_s
            self.boot_s = t_s

    def stopwatch(self) -> Callable[[], float]:
        """elapsed() -> simulated seconds since now; 0 until the first stamped message, from
        which it counts if none had been seen yet (not from boot time 0)."""
        t0 = self.total_s                  # 0.0 if unknown: total_s starts at the first stamp
        return lambda: self.total_s - t0 if self.known else 0.0


@dataclass
class ParamSetResult:
    accepted: bool
    value: object = None                     # the PARAM_VALUE answer, or None
    reasons: list[str] = field(default_factory=list)


class Vehicle:
    """A pymavlink ground station talking to one vehicle (system id from its first heartbeat).

    url: pymavlink URL (udpin:HOST:PORT listens for `sitl`'s udpout); wall_timeout: dead-link
    limit added to every wait's sim limit; echo_texts: print each STATUSTEXT as it comes;
    track: record LOCAL_POSITION_NED and ATTITUDE_QUATERNION in `track` / `q_track`;
    diagnose: WaitTimeout messages add the last STATUSTEXTs and cond's last exception (tests).
    """

    def __init__(self, url: str, *, wall_timeout: float = 60.0, source_system: int = 254,
                 source_component: int = 190, echo_texts: bool = False, track: bool = False,
                 diagnose: bool = False):
        self.url = url
        # "all" named, not left to pymavlink's process-wide current dialect (any earlier
        # mavlink_connection(dialect=...) changes it): AVAILABLE_MODES is not in ardupilotmega
        self.m = mavutil.mavlink_connection(url, source_system=source_system,
                                            source_component=source_component, dialect="all")
        self.wall_timeout = wall_timeout
        self.echo_texts, self.record, self.diagnose = echo_texts, track, diagnose
        self.sysid: int | None = None
        self.compid = 1
        self.clock = SimClock()
        self.last: dict[str, object] = {}
        self.texts: list[str] = []
        self.acks: list = []
        self.params: dict[str, float] = {}         # every PARAM_VALUE seen, by name
        self.named: dict[str, tuple[float, float]] = {}   # NAMED_VALUE_FLOAT: name -> (t_sim, value)
        self.track: list[tuple[float, float, float, float]] = []     # (t_sim, n, e, d)
        self.q_track: list[tuple[float, tuple]] = []                 # (t_sim, (w, x, y, z))
        self.listeners: list[Callable[[object], None]] = []         # called with each message
        self._modes: dict[str, int] | None = None

    # -- link -----------------------------------------------------------------------------------
    def connect(self, timeout: float = 30.0, announce: bool = False, process=None):
        """Wait for an autopilot's HEARTBEAT (component 1, not a GCS); returns it. announce:
        send our own GCS HEARTBEAT meanwhile (needed when the vehicle listens, udpout/tcp).
        process: a `sitl.testing.SitlProcess`; stop waiting if it exits."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if process is not None and not process.running():
                raise NoHeartbeat(f"sitl exited early:\n{process.output()[-2000:]}")
            if announce:
                self.send_heartbeat()
            hb = self.m.recv_match(type="HEARTBEAT", blocking=True,
                                   timeout=min(0.5, max(0.01, timeout - (time.monotonic() - t0))))
            if (hb is not None and hb.get_srcComponent() == self.compid
                    and hb.type != M.MAV_TYPE_GCS):
                self.sysid = hb.get_srcSystem()
                self.m.target_system, self.m.target_component = self.sysid, self.compid
                self._note(hb)
                return hb
        raise NoHeartbeat(f"no heartbeat on {self.url} within {timeout:g} s")

    def close(self) -> None:
        self.m.close()

    def _note(self, msg) -> None:
        t = msg.get_type()
        if t == "BAD_DATA" or (self.sysid is not None and msg.get_srcSystem() != self.sysid):
            return
        if t == "HEARTBEAT" and (msg.get_srcComponent() != self.compid
                                 or msg.type == M.MAV_TYPE_GCS):
            for f in self.listeners:       # another component's (the arm's): not the vehicle's
                f(msg)
            return
        self.last[t] = msg
        tb = getattr(msg, "time_boot_ms", None)
        if tb is not None:
            self.clock.update(tb / 1000.0, current=t == "SYSTEM_TIME")
        if t == "STATUSTEXT":
            self.texts.append(msg.text)
            if self.echo_texts:
                print(f"  vehicle: {msg.text}")
        elif t == "COMMAND_ACK":
            self.acks.append(msg)
        elif t == "PARAM_VALUE":
            self.params[param_name(msg.param_id)] = msg.param_value
        elif t == "NAMED_VALUE_FLOAT":
            self.named[param_name(msg.name)] = (msg.time_boot_ms / 1000.0, msg.value)
        elif self.record and t == "LOCAL_POSITION_NED":
            self.track.append((msg.time_boot_ms / 1000.0, msg.x, msg.y, msg.z))
        elif self.record and t == "ATTITUDE_QUATERNION":
            self.q_track.append((msg.time_boot_ms / 1000.0, (msg.q1, msg.q2, msg.q3, msg.q4)))
        for f in self.listeners:
            f(msg)

    def pump(self, timeout: float = 0.05) -> None:
        """Take in everything waiting (blocking up to `timeout` for the first message)."""
        msg = self.m.recv_match(blocking=True, timeout=timeout)
        while msg is not None:
            self._note(msg)
            msg = self.m.recv_match(blocking=False)

    def recv(self, types, timeout: float = 1.0):
        """The next message of `types` (a name or a list) from the vehicle, or None after
        `timeout` wall seconds; every message meanwhile is taken in as by pump."""
        types = {types} if isinstance(types, str) else set(types)
        deadline = time.monotonic() + timeout
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            msg = self.m.recv_match(blocking=True, timeout=left)
            if msg is None:
                return None
            self._note(msg)
            if msg.get_type() in types and (self.sysid is None
                                            or msg.get_srcSystem() == self.sysid):
                return msg

    # -- time and waits ---------------------------------------------------------------------------
    @property
    def t_sim(self) -> float:
        """The vehicle's time since boot, s (0 before the first time-stamped message)."""
        return self.clock.boot_s or 0.0

    def wait(self, cond, what: str = "condition", sim_s: float = 30.0,
             wall_s: float | None = None, poll: float = 0.05, diag=None):
        """Pump until cond() is true and return its value. Fails (WaitTimeout) after `sim_s`
        simulated seconds or `wall_s` wall seconds (default sim_s + wall_timeout). Exceptions
        of cond (KeyError, AttributeError, TypeError, ValueError: data not there yet) count as
        "not yet"."""
        self.pump(0.0)                # the backlog first, or stale messages eat the sim budget
        elapsed = self.clock.stopwatch()
        w0 = time.monotonic()
        wall = self.wall_timeout + sim_s if wall_s is None else wall_s
        last_exc = None
        while True:
            try:
                v = cond()
                if v:
                    self.pump(0.0)    # what arrived while cond ran (it may poll another link)
                    return v
            except (KeyError, AttributeError, TypeError, ValueError) as e:
                last_exc = e
            if elapsed() > sim_s:
                self._timeout(f"{what}: not reached within {sim_s:g} s (sim)", last_exc, diag)
            if time.monotonic() - w0 > wall:
                self._timeout(f"{what}: link silent (wall-clock timeout)", last_exc, diag)
            self.pump(poll)

    def _timeout(self, text: str, last_exc, diag):
        if self.diagnose:
            text += f"; vehicle said {self.texts[-6:]}"
            if last_exc is not None:
                text += f"; last error {last_exc!r}"
            if diag is not None:
                text += f"; {diag()}"
        raise WaitTimeout(text)

    def sleep_sim(self, seconds: float, poll: float = 0.05) -> None:
        """Pump for `seconds` of simulated time."""
        elapsed = self.clock.stopwatch()
        self.wait(lambda: elapsed() >= seconds, what=f"{seconds:g} s of sim time",
                  sim_s=seconds + 1, poll=poll)

    # -- what the vehicle says about itself -------------------------------------------------------
    def heartbeat(self):
        return self.last.get("HEARTBEAT")

    def armed(self) -> bool:
        hb = self.heartbeat()
        return bool(hb and hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED)

    def mode(self) -> int | None:
        """custom_mode of the last HEARTBEAT."""
        hb = self.heartbeat()
        return hb.custom_mode if hb else None

    def prearm_ok(self) -> bool:
        s = self.last.get("SYS_STATUS")
        return bool(s and s.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK)

    def pos(self) -> tuple[float, float, float]:
        """(north, east, down) m from the last LOCAL_POSITION_NED (KeyError if none yet)."""
        lp = self.last["LOCAL_POSITION_NED"]
        return (lp.x, lp.y, lp.z)

    def vel(self) -> tuple[float, float, float]:
        lp = self.last["LOCAL_POSITION_NED"]
        return (lp.vx, lp.vy, lp.vz)

    def attitude_q(self) -> tuple[float, float, float, float]:
        """(w, x, y, z) from the last ATTITUDE_QUATERNION."""
        a = self.last["ATTITUDE_QUATERNION"]
        return (a.q1, a.q2, a.q3, a.q4)

    def rel_alt(self) -> float:
        return self.last["GLOBAL_POSITION_INT"].relative_alt / 1000.0

    def landed_state(self) -> int | None:
        e = self.last.get("EXTENDED_SYS_STATE")
        return e.landed_state if e else None

    def forget(self, *types: str) -> None:
        """Drop the last messages of `types` (e.g. a SYS_STATUS older than a parameter change)."""
        for t in types:
            self.last.pop(t, None)

    # -- commands ------------------------------------------------------------------------------
    def send_heartbeat(self) -> None:
        """A ground station's HEARTBEAT (the vehicle's GCS failsafe watches for these)."""
        self.m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def command_ack(self, cmd: int, *params: float, timeout: float = 3.0,
                    component: int | None = None):
        """COMMAND_LONG `cmd` to the autopilot (or another `component` of its system, e.g. the
        arm, 140); its COMMAND_ACK from that component whatever the result (CommandError if
        none within `timeout` wall seconds)."""
        comp = self.compid if component is None else component
        p = [float(x) for x in params] + [0.0] * (7 - len(params))
        self.acks.clear()
        self.m.mav.command_long_send(self.sysid or self.m.target_system, comp, cmd, 0, *p)

        def mine(a):
            return a.command == cmd and a.get_srcComponent() == comp
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            for a in self.acks:
                if mine(a):
                    return a
            self.pump(min(0.05, max(0.0, deadline - time.monotonic())))
        for a in self.acks:
            if mine(a):
                return a
        raise CommandError(cmd, None)

    def command(self, cmd: int, *params: float, expect: int = ACCEPTED, timeout: float = 3.0,
                component: int | None = None):
        """COMMAND_LONG `cmd`; the COMMAND_ACK, CommandError unless its result is `expect`."""
        return self._command(cmd, *params, expect=expect, timeout=timeout, component=component)

    def _command(self, cmd: int, *params: float, expect: int = ACCEPTED, timeout: float = 3.0,
                 component: int | None = None):
        ack = self.command_ack(cmd, *params, timeout=timeout, component=component)
        if ack.result != expect:
            raise CommandError(cmd, ack.result, expect, ack)
        return ack

    def set_rate(self, msg_id: int, hz: float, component: int | None = None) -> None:
        """MAV_CMD_SET_MESSAGE_INTERVAL: stream `msg_id` at `hz` on this link (from the
        autopilot, or from another `component` of the system)."""
        self._command(M.MAV_CMD_SET_MESSAGE_INTERVAL, msg_id, 1e6 / hz, component=component)

    def request_message(self, msg_id: int, *params: float):
        """MAV_CMD_REQUEST_MESSAGE (the message itself arrives through pump)."""
        return self._command(M.MAV_CMD_REQUEST_MESSAGE, msg_id, *params)

    # -- modes -------------------------------------------------------------------------------------
    def modes(self) -> dict[str, int]:
        """{name: custom_mode}: the vehicle's AVAILABLE_MODES if it lists them, else pymavlink's
        table for its MAV_TYPE, else ArduCopter's."""
        if self._modes is not None:
            return self._modes
        got: dict[int, object] = {}

        def take(msg):
            if msg.get_type() == "AVAILABLE_MODES":
                got[msg.mode_index] = msg
        self.listeners.append(take)
        try:
            for _ in range(3):           # a lost request or ACK is asked again, as QGC does
                try:
                    self.request_message(M.MAVLINK_MSG_ID_AVAILABLE_MODES, 0)
                except CommandError as exc:
                    if exc.result is None:
                        continue
                    break                # answered: the vehicle does not list its modes
                self._collect_modes(got, 2.0)
                break
            # a burst's lost messages (a shared, busy UDP port drops datagrams) asked one by one
            for _ in range(3):
                n = next(iter(got.values())).number_modes if got else 0
                missing = [i for i in range(1, n + 1) if i not in got]
                if not missing:
                    break
                for i in missing:
                    try:
                        self.request_message(M.MAVLINK_MSG_ID_AVAILABLE_MODES, i)
                    except CommandError:
                        pass
                self._collect_modes(got, 1.0)
        finally:
            self.listeners.remove(take)
        n = next(iter(got.values())).number_modes if got else 0
        if got and len(got) < n:
            raise ClientError(f"AVAILABLE_MODES: {len(got)} of the vehicle's {n} modes came in")
        if got:
            self._modes = {param_name(m.mode_name): m.custom_mode for m in got.values()}
        else:
            hb = self.heartbeat()
            table = mavutil.mode_mapping_byname(hb.type) if hb is not None else None
            self._modes = dict(table) if table else dict(ARDUCOPTER_MODES)
        return self._modes

    def _collect_modes(self, got: dict, wall_s: float) -> None:
        """Take in AVAILABLE_MODES until all `number_modes` are in `got` or `wall_s` passes."""
        deadline = time.monotonic() + wall_s
        while time.monotonic() < deadline:
            if got and len(got) >= next(iter(got.values())).number_modes:
                return
            self.pump(0.05)

    def mode_number(self, mode: str | int) -> int:
        if isinstance(mode, int):
            return mode
        table = self.modes()
        if mode.upper() not in table:
            raise ClientError(f"unknown mode {mode!r} (have {', '.join(table)})")
        return table[mode.upper()]

    def set_mode(self, mode: str | int, sim_s: float = 10.0, what: str | None = None) -> None:
        """MAV_CMD_DO_SET_MODE by name (or custom_mode number), re-asked once a simulated second
        while the vehicle refuses (e.g. GUIDED before it has a position), until its HEARTBEAT
        shows the mode."""
        num = self.mode_number(mode)
        what = what or f"{mode} mode"
        state = {"asked": None}
        elapsed = self.clock.stopwatch()

        def there():
            if self.mode() == num:
                return True
            if state["asked"] is None or elapsed() - state["asked"] >= 1.0:
                state["asked"] = elapsed()
                try:
                    self.command_ack(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                                     num)
                except CommandError:
                    pass                              # lost: asked again in a second
            return self.mode() == num
        self.wait(there, what=what, sim_s=sim_s)

    def prepare_guided(self, sim_s: float = 120.0) -> None:
        """Ready to arm in GUIDED: a position, GUIDED (the pre-arm checks fail in modes that
        cannot arm, e.g. LAND after a landing: switch first), then the pre-arm checks."""
        self.wait(lambda: "LOCAL_POSITION_NED" in self.last, what="position estimate", sim_s=sim_s)
        self.set_mode("GUIDED", sim_s=sim_s, what="GUIDED mode")
        self.forget("SYS_STATUS")                       # its pre-arm bit was for the old mode
        self.wait(lambda: self.prearm_ok() and self.mode() == self.mode_number("GUIDED"),
                  what="pre-arm checks", sim_s=sim_s)

    def arm(self, sim_s: float = 5.0) -> None:
        self._command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        self.wait(self.armed, what="armed", sim_s=sim_s)

    def disarm(self, force: bool = False, sim_s: float = 5.0) -> None:
        self._command(M.MAV_CMD_COMPONENT_ARM_DISARM, 0, FORCE_DISARM if force else 0)
        self.wait(lambda: not self.armed(), what="disarmed", sim_s=sim_s)

    def takeoff(self, alt: float, sim_s: float = 40.0, tol: float = 0.3) -> None:
        """prepare_guided, arm, NAV_TAKEOFF to `alt` m; until `alt` above the local origin."""
        self.prepare_guided()
        self.arm()
        self._command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt)
        self.wait(lambda: abs(-self.pos()[2] - alt) < tol, what="take-off altitude", sim_s=sim_s)

    def guided_takeoff(self, alt: float, tol: float = 0.05, sim_s: float = 60.0):
        """prepare_guided, arm, NAV_TAKEOFF `alt` m above where the vehicle stands, and wait
        until it holds that height (position and climb rate both within `tol`, m and m/s).
        Returns (home, target): the NED position at arming and the hover point above it."""
        self.prepare_guided(sim_s=120)    # GUIDED first: after a landing the vehicle is in LAND
        home = self.pos()
        self.arm()
        self._command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, alt)
        target = (home[0], home[1], home[2] - alt)
        self.wait(lambda: abs(self.pos()[2] - target[2]) < tol and abs(self.vel()[2]) < tol,
                  what="take-off altitude", sim_s=sim_s)
        return home, target

    def land(self, sim_s: float = 120.0) -> float:
        """NAV_LAND and wait for the disarm; returns the simulated seconds it took."""
        self._command(M.MAV_CMD_NAV_LAND)
        elapsed = self.clock.stopwatch()
        self.wait(lambda: not self.armed(), what="landed and disarmed", sim_s=sim_s)
        return elapsed()

    # -- setpoints ---------------------------------------------------------------------------------
    def send_position_target(self, pos, vel=None, acc=None, t_sim: float | None = None,
                             component: int | None = None,
                             frame: int = M.MAV_FRAME_LOCAL_NED) -> None:
        """SET_POSITION_TARGET_LOCAL_NED: a position, or position + velocity + acceleration,
        stamped with the vehicle time `t_sim` it is for (default: the last one seen); to the
        autopilot, or to another `component` (the arm, 140: a tip target, frame LOCAL_NED or
        BODY_FRD)."""
        t = self.t_sim if t_sim is None else t_sim
        if vel is None:
            mask, vel, acc = MASK_POS, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        else:
            mask, acc = MASK_PVA, acc if acc is not None else (0.0, 0.0, 0.0)
        self.m.mav.set_position_target_local_ned_send(
            int(round(t * 1000)), self.sysid, self.compid if component is None else component,
            frame, mask, *pos, *vel, *acc, 0.0, 0.0)

    def send_attitude_target(self, q, rates=None, t_sim: float | None = None) -> None:
        """SET_ATTITUDE_TARGET (thrust ignored; body rates as feed-forward if given)."""
        t = self.t_sim if t_sim is None else t_sim
        mask = ATT_IGNORE_RATES_THRUST if rates is None else ATT_IGNORE_THRUST
        r = rates or (0.0, 0.0, 0.0)
        self.m.mav.set_attitude_target_send(int(round(t * 1000)), self.sysid, self.compid, mask,
                                            [float(x) for x in q], r[0], r[1], r[2], 0.0)

    # -- parameters ----------------------------------------------------------------------------
    def get_param(self, name: str, retries: int = 3, timeout: float = 1.0):
        """PARAM_VALUE for `name` (PARAM_REQUEST_READ), or None (unknown / no answer)."""
        for _ in range(retries):
            self.m.mav.param_request_read_send(self.sysid, self.compid, name.encode(), -1)
            deadline = time.monotonic() + timeout
            while True:
                m = self.recv(("PARAM_VALUE", "PARAM_ERROR"), deadline - time.monotonic())
                if m is None:
                    break
                if param_name(m.param_id) == name:
                    return m if m.get_type() == "PARAM_VALUE" else None
        return None

    def read_param(self, name: str, retries: int = 5) -> float:
        """The vehicle's value of `name` (ParamError if it never answers)."""
        pv = self.get_param(name, retries)
        if pv is None:
            raise ParamError(f"no PARAM_VALUE for {name}")
        return pv.param_value

    def param_set(self, name: str, value: float, ptype: int = M.MAV_PARAM_TYPE_REAL32,
                  retries: int = 3) -> ParamSetResult:
        """PARAM_SET, re-sent on silence. Accepted when the PARAM_VALUE answer carries our value;
        reasons: the STATUSTEXTs naming the parameter (a rejection's explanation)."""
        n_text = len(self.texts)

        def reasons():
            return [t for t in self.texts[n_text:] if name in t]
        for _ in range(retries):
            self.m.mav.param_set_send(self.sysid, self.compid, name.encode(), float(value), ptype)
            deadline = time.monotonic() + 1.0
            while True:
                m = self.recv(("PARAM_VALUE", "PARAM_ERROR"), deadline - time.monotonic())
                if m is None:
                    break
                if param_name(m.param_id) != name:
                    continue
                if m.get_type() == "PARAM_ERROR":
                    self._drain_texts(0.2)
                    return ParamSetResult(False, None, reasons() or [f"{name}: no such parameter"])
                ok = f32(m.param_value) == f32(value)
                if not ok:
                    self._drain_texts(0.2)           # a rejection's STATUSTEXT follows at once
                return ParamSetResult(ok, m, reasons())
        return ParamSetResult(False, None, ["no PARAM_VALUE answer"])

    def set_param(self, name: str, value: float, ptype: int = M.MAV_PARAM_TYPE_REAL32,
                  retries: int = 5) -> None:
        """param_set, ParamError unless accepted."""
        r = self.param_set(name, value, ptype, retries)
        if not r.accepted:
            raise ParamError(f"could not set {name} = {value:g}"
                             + (f" ({'; '.join(r.reasons)})" if r.reasons else ""))

    def _drain_texts(self, dt: float) -> None:
        deadline = time.monotonic() + dt
        while self.recv("STATUSTEXT", deadline - time.monotonic()) is not None:
            pass

    def fetch_all_params(self, timeout: float = 10.0, silence: float = 0.3, chunk: int = 10):
        """({index: PARAM_VALUE} for indices 0..count-1, count or None): PARAM_REQUEST_LIST, then
        the missing indices `chunk` at a time after `silence` s without an answer (as MAVProxy)."""
        got: dict[int, object] = {}
        count = None
        self.m.mav.param_request_list_send(self.sysid, self.compid)
        t_list = last_rx = time.monotonic()
        deadline = t_list + timeout
        while time.monotonic() < deadline:
            m = self.recv("PARAM_VALUE", 0.02)
            now = time.monotonic()
            if m is not None:
                if m.get_srcComponent() != self.compid:
                    continue
                last_rx = now
                if m.param_index < m.param_count:
                    count = m.param_count
                    got[m.param_index] = m
                    if len(got) >= count:
                        break
                continue
            if count is None:
                if now - t_list > 1.0:                    # the list request itself was lost
                    self.m.mav.param_request_list_send(self.sysid, self.compid)
                    t_list = now
            elif now - last_rx > silence:
                for i in [i for i in range(count) if i not in got][:chunk]:
                    self.m.mav.param_request_read_send(self.sysid, self.compid, b"", i)
                last_rx = now
        return got, count

    # -- missions ------------------------------------------------------------------------------
    def upload_mission(self, items, mission_type: int = M.MAV_MISSION_TYPE_MISSION,
                       timeout: float = 10.0) -> float:
        """Upload `items` (objects with seq, frame, command, autocontinue, params[4], x, y, z)
        answering MISSION_REQUEST_INT / MISSION_REQUEST, MISSION_COUNT re-sent on 1.5 s of
        silence (5 times); returns the seconds it took. ClientError on an error MISSION_ACK."""
        name = _MISSION_TYPE_NAMES.get(mission_type, str(mission_type))
        t0 = time.monotonic()
        self.m.mav.mission_count_send(self.sysid, self.compid, len(items), mission_type)
        last = time.monotonic()
        retries = 0
        while time.monotonic() - t0 < timeout:
            msg = self.recv(("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"), 0.25)
            if msg is None:
                if time.monotonic() - last > 1.5:
                    if retries >= 5:
                        raise ClientError(f"{name} upload: vehicle silent")
                    retries += 1
                    last = time.monotonic()
                    self.m.mav.mission_count_send(self.sysid, self.compid, len(items),
                                                  mission_type)
                continue
            if getattr(msg, "mission_type", 0) != mission_type:
                continue
            last = time.monotonic()
            if msg.get_type() == "MISSION_ACK":
                if msg.type != M.MAV_MISSION_ACCEPTED:
                    raise ClientError(f"{name} upload refused: MISSION_ACK {msg.type}")
                return time.monotonic() - t0
            if not 0 <= msg.seq < len(items):
                continue
            it = items[msg.seq]
            current = 1 if it.seq == 0 and mission_type == M.MAV_MISSION_TYPE_MISSION else 0
            self.m.mav.mission_item_int_send(self.sysid, self.compid, it.seq, it.frame,
                                             it.command, current, it.autocontinue, *it.params,
                                             it.x, it.y, it.z, mission_type)
        raise ClientError(f"{name} upload timed out")

    def download_mission(self, mission_type: int = M.MAV_MISSION_TYPE_MISSION,
                         timeout: float = 10.0) -> list:
        """The vehicle's plan of `mission_type` as MISSION_ITEM_INT messages."""
        self.m.mav.mission_request_list_send(self.sysid, self.compid, mission_type)
        t0 = time.monotonic()
        count = None
        got: dict[int, object] = {}
        while time.monotonic() - t0 < timeout:
            msg = self.recv(("MISSION_COUNT", "MISSION_ITEM_INT"), 0.25)
            if msg is None:
                if count is None:
                    self.m.mav.mission_request_list_send(self.sysid, self.compid, mission_type)
                else:
                    missing = [s for s in range(count) if s not in got]
                    self.m.mav.mission_request_int_send(self.sysid, self.compid, missing[0],
                                                        mission_type)
                continue
            if getattr(msg, "mission_type", 0) != mission_type:
                continue
            if msg.get_type() == "MISSION_COUNT" and count is None:
                count = msg.count
            elif msg.get_type() == "MISSION_ITEM_INT":
                got[msg.seq] = msg
            if count is not None:
                missing = [s for s in range(count) if s not in got]
                if not missing:
                    self.m.mav.mission_ack_send(self.sysid, self.compid, M.MAV_MISSION_ACCEPTED,
                                                mission_type)
                    return [got[s] for s in range(count)]
                self.m.mav.mission_request_int_send(self.sysid, self.compid, missing[0],
                                                    mission_type)
        raise ClientError("download timed out")


_MISSION_TYPE_NAMES = {M.MAV_MISSION_TYPE_MISSION: "mission", M.MAV_MISSION_TYPE_FENCE: "fence",
                       M.MAV_MISSION_TYPE_RALLY: "rally"}

__all__ = ["ACCEPTED", "ARDUCOPTER_MODES", "ClientError", "CommandError", "M", "MASK_POS",
           "MASK_PVA", "NoHeartbeat", "ParamError", "ParamSetResult", "SimClock", "Vehicle",
           "WaitTimeout", "f32", "mavutil", "param_name"]
