"""The arm as its own MAVLink component of the vehicle's system (issue #10, docs/mavlink.md "Arm").

compid 140 (MAV_COMP_ID_SERVO1), HEARTBEAT at 1 Hz (wall time) with type MAV_TYPE_SERVO and
autopilot MAV_AUTOPILOT_INVALID, so pymavlink's vehicle detection and QGroundControl never take
it for a vehicle. It answers COMMAND_LONG / COMMAND_INT addressed to it (target_component 140)
with a COMMAND_ACK from 140: DO_SET_ACTUATOR, DO_SET_SERVO (the same maps as compid 1),
SET/GET_MESSAGE_INTERVAL and REQUEST_MESSAGE for its own messages; anything else UNSUPPORTED.
SET_POSITION_TARGET_LOCAL_NED addressed to it is the tip target (frames.arm_tip_target).
It streams NAMED_VALUE_FLOAT (one message per name, all names at the stream's rate, default
10 Hz, sim time) built from the vehicle's ArmTelemetry (`VehicleStatus.arm`):

    ARM_R1 ARM_R2      joint angles [rad] (seed 001: 0 hanging down, positive r1 swings aft)
    ARM_W1 ARM_W2      joint rates [rad/s]
    ARM_T1 ARM_T2      joint torques commanded [N m]
    ARM_R1_SP ARM_R2_SP  joint reference r_d(t) tracked now [rad]
    TIP_X TIP_Y TIP_Z  tip position [m], local NED of LOCAL_POSITION_NED
    TIP_SP_X TIP_SP_Y TIP_SP_Z  tip reference y_d(t) [m], same frame
    TIP_DIST           tip distance from the base centre [m]
    LYAP_V LYAP_VDOT   the controller's Lyapunov function V and its predicted derivative
    THRUST             the controller's collective thrust u [N] (seed 001's input)
    TAU_X TAU_Y TAU_Z  its body torque [N m] (FRD)
Values the vehicle does not have (disarmed: the references, V; joint mode: TIP_SP_*) are not sent.

Per-link state (the stream rates, the heartbeat schedule) lives in `ln.arm_streams`; the
messages go out with the link's encoder for compid 140 (`Link.send_as`).
"""
from __future__ import annotations

import math

from autopilot.mavlink.commands import (Cmd, Outcome, cmd_from_int, cmd_from_long,
                                       get_message_interval, set_message_interval)
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.frames import FrameError, arm_tip_target
from autopilot.mavlink.streams import LinkStreams
from autopilot.vehicle_api import MavResult
from sitl.geometry import finite as _finite

COMPID = M.MAV_COMP_ID_SERVO1                 # 140
NVF_ID = M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT
HEARTBEAT_ID = M.MAVLINK_MSG_ID_HEARTBEAT
DEFAULT_RATES_HZ = {NVF_ID: 10.0}
STREAMABLE = frozenset((NVF_ID,))
TEXT_INTERVAL_S = 2.0                         # rejected tip targets: at most one text per this


def _arm_streams(link):
    return link.arm_streams


def _nan(v) -> bool:
    return v != v


def _ms(t: float) -> int:
    return max(0, min(0xFFFFFFFF, int(round(t * 1000.0)))) if math.isfinite(t) else 0


def named_values(tel) -> list[tuple[bytes, float]]:
    """ArmTelemetry -> [(name, value)] in a fixed order; unknown values left out."""
    out: list[tuple[bytes, float]] = []

    def add(name: bytes, v) -> None:
        if v is not None and math.isfinite(v):
            out.append((name, float(v)))

    def add_seq(names, seq) -> None:
        if seq:
            for n, v in zip(names, seq):
                add(n, v)
    add_seq((b"ARM_R1", b"ARM_R2"), tel.joint_rad)
    add_seq((b"ARM_W1", b"ARM_W2"), tel.joint_rate_rad_s)
    add_seq((b"ARM_T1", b"ARM_T2"), tel.joint_torque_nm)
    add_seq((b"ARM_R1_SP", b"ARM_R2_SP"), tel.joint_target_rad)
    add_seq((b"TIP_X", b"TIP_Y", b"TIP_Z"), tel.tip_ned_m)
    add_seq((b"TIP_SP_X", b"TIP_SP_Y", b"TIP_SP_Z"), tel.tip_target_ned_m)
    add(b"TIP_DIST", tel.tip_dist_m)
    add(b"LYAP_V", tel.lyapunov_v)
    add(b"LYAP_VDOT", tel.lyapunov_vdot)
    add(b"THRUST", tel.thrust_n)
    add_seq((b"TAU_X", b"TAU_Y", b"TAU_Z"), tel.torque_frd_nm)
    return out


def heartbeat_message():
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_SERVO, M.MAV_AUTOPILOT_INVALID, 0, 0,
                                       M.MAV_STATE_ACTIVE, 3)


class ArmComponent:
    """The arm's MAVLink face inside GcsService (`gcs`: statustext, links, arm_config,
    vehicle, commands (the vehicle's CommandDispatcher, for DO_SET_SERVO / DO_SET_ACTUATOR))."""

    def __init__(self, gcs):
        self.gcs = gcs
        self.sysid = gcs.sysid
        self.rejected_targets = 0
        self.commands_handled = 0
        self._text_wall = -math.inf
        for ln in gcs.links:
            self.attach(ln)

    @staticmethod
    def attach(ln) -> None:
        ln.arm_streams = LinkStreams(defaults=DEFAULT_RATES_HZ, streamable=STREAMABLE)

    # -- inbound ---------------------------------------------------------------------------
    @staticmethod
    def addressed(m) -> bool:
        return m.target_component == COMPID

    def on_command(self, ln, m, status, now: float) -> None:
        cmd = cmd_from_long(m) if m.get_type() == "COMMAND_LONG" else cmd_from_int(m)
        try:
            out = self._handle(cmd, status, ln)
        except Exception as exc:                     # never let a bug kill the link
            out = Outcome(MavResult.FAILED, f"Arm: command {cmd.command} failed: {exc}"[:200])
        self.commands_handled += 1
        ln.send_as(COMPID, M.MAVLink_command_ack_message(cmd.command & 0xFFFF, int(out.result),
                                                         0, 0, cmd.src_sys, cmd.src_comp))
        for msg in out.send:
            ln.send_as(COMPID, msg)
        if out.reason:
            self.gcs.statustext(out.severity, out.reason)

    def _handle(self, c: Cmd, status, ln) -> Outcome:
        disp = self.gcs.commands
        if c.command == M.MAV_CMD_DO_SET_ACTUATOR:
            return disp.do_set_actuator(c, status, ln)
        if c.command == M.MAV_CMD_DO_SET_SERVO:
            return disp.do_set_servo(c, status, ln)
        if c.command == M.MAV_CMD_SET_MESSAGE_INTERVAL:
            return set_message_interval(c, ln, self.gcs.links, _arm_streams)
        if c.command == M.MAV_CMD_GET_MESSAGE_INTERVAL:
            return get_message_interval(c, ln.arm_streams)
        if c.command == M.MAV_CMD_REQUEST_MESSAGE:
            mid = c.p[0]
            if not _finite(mid) or mid != int(mid):
                return Outcome(MavResult.DENIED)
            if int(mid) == HEARTBEAT_ID:
                return Outcome(MavResult.ACCEPTED, send=[heartbeat_message()])
            if int(mid) == NVF_ID:
                return Outcome(MavResult.ACCEPTED, send=self._named_value_msgs(status))
            return Outcome(MavResult.UNSUPPORTED)
        return Outcome(MavResult.UNSUPPORTED)

    def on_target(self, ln, m, status, now: float) -> None:
        """SET_POSITION_TARGET_LOCAL_NED to 140: the tip target (no ACK exists for it: a
        refusal is counted and explained by a rate-limited STATUSTEXT)."""
        try:
            ned, frd = arm_tip_target(m)
        except FrameError as exc:
            self._reject(str(exc), now)
            return
        r = self.gcs.vehicle.set_arm_tip(ned, frd)
        if r.result != MavResult.ACCEPTED:
            self._reject(r.reason or "Arm: tip target refused", now)

    def _reject(self, why: str, now: float) -> None:
        self.rejected_targets += 1
        if now - self._text_wall >= TEXT_INTERVAL_S:
            self._text_wall = now
            self.gcs.statustext(M.MAV_SEVERITY_WARNING, why)

    # -- outbound --------------------------------------------------------------------------
    def _named_value_msgs(self, status) -> list:
        get = status.arm
        tel = get() if get is not None else None
        if tel is None:
            return []
        t = _ms(tel.time_s)
        return [M.MAVLink_named_value_float_message(t, n, v) for n, v in named_values(tel)]

    def send_due(self, status, now: float) -> None:
        """Heartbeat (wall time) and the NAMED_VALUE_FLOAT stream (sim time) on every link."""
        msgs = None
        t = status.time_s
        for ln in self.gcs.links:
            if not ln.has_peer:
                continue
            st = ln.arm_streams
            if now >= st.next_heartbeat_wall and st.heartbeat_due(now):
                ln.send_as(COMPID, heartbeat_message())
            if t >= st.next_min and st.due(t):
                if msgs is None:
                    msgs = self._named_value_msgs(status)
                for msg in msgs:
                    ln.send_as(COMPID, msg)
