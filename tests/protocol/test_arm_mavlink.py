"""The arm over MAVLink (issue #10, docs/mavlink.md "Arm") without a simulator: the real
Commander behind GcsService (commander_harness), an airframe given an arm by its capabilities.

The arm component (compid 140): heartbeat type / autopilot, COMMAND_ACK from 140, its own stream
rates; DO_SET_SERVO / DO_SET_ACTUATOR -> ArmTarget and the DENIED cases; tip targets by
SET_POSITION_TARGET_LOCAL_NED to 140 (LOCAL_NED, BODY_FRD) vs to 1 (the CoM); NAMED_VALUE_FLOAT
names and rates; a mission's DO_SET_SERVO item; the SERVO_OUTPUT_RAW joint view."""
from __future__ import annotations

import math
import time

import pytest

from autopilot.types import ArmTargetKind, SetpointKind
from autopilot.vehicle_api import ArmTelemetry, CopterMode, VehicleCapabilities
from commander_harness import CommanderHarness
from gcs_harness import SYSID, connect, recv
from test_mission_helpers import HOME_LAT, HOME_LON, upload, wp
from pymavlink import mavutil

M = mavutil.mavlink
NAN = float("nan")
ARM = 140
ARM_CAPS = VehicleCapabilities(n_motors=6, n_arm_joints=2)
NAMES = {"ARM_R1", "ARM_R2", "ARM_W1", "ARM_W2", "ARM_T1", "ARM_T2", "ARM_R1_SP", "ARM_R2_SP",
         "TIP_X", "TIP_Y", "TIP_Z", "TIP_SP_X", "TIP_SP_Y", "TIP_SP_Z", "TIP_DIST", "LYAP_V",
         "LYAP_VDOT", "THRUST", "TAU_X", "TAU_Y", "TAU_Z"}


def _wait(cond, timeout=3.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.005)
    return cond()


def _client(port):
    c = connect(port)
    c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert c.wait_heartbeat(timeout=3) is not None
    return c


def _fake_telemetry(h):
    """What the loop would build from the estimate and the controller (fixed values)."""
    def tel():
        return ArmTelemetry(time_s=h.commander.time_s, joint_rad=(-0.5, -1.25),
                            joint_rate_rad_s=(0.01, -0.02), joint_torque_nm=(-0.3, -0.2),
                            joint_target_rad=(-0.5, -1.2), tip_ned_m=(1.0, 2.0, -5.5),
                            tip_target_ned_m=(1.0, 2.0, -5.4), tip_dist_m=0.5,
                            lyapunov_v=0.25, lyapunov_vdot=-0.1, thrust_n=11.8,
                            torque_frd_nm=(0.01, -0.2, 0.0))
    return tel


@pytest.fixture
def ah(tmp_path):
    h = CommanderHarness(tmp_path, "hexa", capabilities=ARM_CAPS, steps_per_ms=1)
    h.commander.arm_telemetry = _fake_telemetry(h)
    yield h
    h.stop()


@pytest.fixture
def ac(ah):
    """A client; the arm's NAMED_VALUE_FLOATs are stopped (the harness runs ~8x faster than
    real time: 17 names at 10 Hz of sim time would bury the replies the tests look for), the
    telemetry tests start them again."""
    c = _client(ah.port())
    ack = _cmd(c, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, -1)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    _drain(c)
    yield c
    c.close()


def _drain(c):
    while c.recv_match(blocking=False) is not None:
        pass


def _cmd(c, comp, cmd, *p, timeout=2.0):
    p = [float(x) for x in p] + [0.0] * (7 - len(p))
    c.mav.command_long_send(SYSID, comp, cmd, 0, *p)
    return recv(c, "COMMAND_ACK", timeout, cond=lambda a: a.command == cmd)


def _arm(h):
    return h.call(lambda cm: cm.arm_targets.target)


def _tip(c, comp, frame, pos, mask=0b110111111000):
    c.mav.set_position_target_local_ned_send(0, SYSID, comp, frame, mask, *pos, 0, 0, 0,
                                             0, 0, 0, 0, 0)


# -- identity ------------------------------------------------------------------------------------
def test_arm_heartbeat_is_a_servo_never_a_vehicle(ah, ac):
    hb = recv(ac, "HEARTBEAT", 3.0, cond=lambda m: m.get_srcComponent() == ARM)
    assert hb is not None and hb.get_srcSystem() == SYSID
    assert hb.type == M.MAV_TYPE_SERVO and hb.autopilot == M.MAV_AUTOPILOT_INVALID
    assert not ac.probably_vehicle_heartbeat(hb)
    veh = recv(ac, "HEARTBEAT", 3.0, cond=lambda m: m.get_srcComponent() == 1)
    assert veh.type == M.MAV_TYPE_HEXAROTOR and veh.autopilot == M.MAV_AUTOPILOT_ARDUPILOTMEGA
    # a second arm heartbeat after the vehicle's: pymavlink's vehicle state is still the copter's
    assert recv(ac, "HEARTBEAT", 3.0, cond=lambda m: m.get_srcComponent() == ARM) is not None
    assert ac.sysid_state[SYSID].mav_type == M.MAV_TYPE_HEXAROTOR
    assert ac.flightmode == "STABILIZE"


def test_heartbeat_rate_is_1_hz(ah, ac):
    t = []
    end = time.monotonic() + 3.2
    while time.monotonic() < end:
        m = recv(ac, "HEARTBEAT", 0.5, cond=lambda m: m.get_srcComponent() == ARM)
        if m is not None:
            t.append(time.monotonic())
    assert 3 <= len(t) <= 5


def test_no_arm_component_without_an_arm(tmp_path):
    h = CommanderHarness(tmp_path, "hexa")
    try:
        c = _client(h.port())
        assert recv(c, "HEARTBEAT", 2.5, cond=lambda m: m.get_srcComponent() == ARM) is None
        ack = _cmd(c, 1, M.MAV_CMD_DO_SET_SERVO, 9, 1500)
        assert ack.result == M.MAV_RESULT_UNSUPPORTED
        ack = _cmd(c, 1, M.MAV_CMD_DO_SET_ACTUATOR, 0.5, NAN, NAN, NAN, NAN, NAN, 0)
        assert ack.result == M.MAV_RESULT_UNSUPPORTED
        assert recv(c, "NAMED_VALUE_FLOAT", 0.5) is None
        c.close()
    finally:
        h.stop()


# -- commands -----------------------------------------------------------------------------------
def test_command_ack_comes_from_the_arm(ah, ac):
    ack = _cmd(ac, ARM, M.MAV_CMD_DO_SET_ACTUATOR, 0.5, NAN, NAN, NAN, NAN, NAN, 0)
    assert ack is not None and ack.get_srcComponent() == ARM and ack.get_srcSystem() == SYSID
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert (ack.target_system, ack.target_component) == (255, 190)
    # only one ACK: the autopilot does not answer a command addressed to the arm
    assert recv(ac, "COMMAND_ACK", 0.4) is None
    ack = _cmd(ac, ARM, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, 0, 0, 10)
    assert ack.get_srcComponent() == ARM and ack.result == M.MAV_RESULT_UNSUPPORTED
    ack = _cmd(ac, 1, M.MAV_CMD_DO_SET_ACTUATOR, 0.25, NAN, NAN, NAN, NAN, NAN, 0)
    assert ack.get_srcComponent() == 1 and ack.result == M.MAV_RESULT_ACCEPTED
    assert ah.gcs.arm.commands_handled == 3          # with the fixture's SET_MESSAGE_INTERVAL


def test_command_int_to_the_arm(ah, ac):
    ac.mav.command_int_send(SYSID, ARM, 0, M.MAV_CMD_DO_SET_ACTUATOR, 0, 0, -0.5, 0.5, NAN,
                            NAN, 0, 0, 0)
    ack = recv(ac, "COMMAND_ACK", 2.0, cond=lambda a: a.command == M.MAV_CMD_DO_SET_ACTUATOR)
    assert ack.get_srcComponent() == ARM and ack.result == M.MAV_RESULT_ACCEPTED
    t = _arm(ah)
    assert t.kind == ArmTargetKind.JOINTS and t.joint_rad == pytest.approx((-1.5, 1.5))


def test_do_set_servo_maps_pwm_over_the_joint_range(ah, ac):
    assert _arm(ah).kind == ArmTargetKind.NONE
    ack = _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 9, 1750)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    t1 = _arm(ah)
    # ARM_J1 -3..3 rad over SERVO9 1000..2000 (trim 1500 = 0): 1750 -> +1.5 rad; joint 2 keeps
    # its present reference (the controller's r_d: the fake telemetry's -1.2)
    assert t1.kind == ArmTargetKind.JOINTS and t1.joint_rad == pytest.approx((1.5, -1.2))
    ack = _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 10, 1100)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    t2 = _arm(ah)
    assert t2.joint_rad == pytest.approx((1.5, -2.4)) and t2.seq == t1.seq + 1
    # the same command again (a retransmission) keeps the target and its seq
    assert _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 10, 1100).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah) == t2
    # it reaches the controller on the setpoint
    assert _wait(lambda: ah.setpoints[-1].arm == t2)
    # the PWM map follows SERVOn_* (trim off-centre: piecewise linear)
    ah.call(lambda cm: cm.p.set("SERVO9_TRIM", 1600))
    assert _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 9, 1300).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah).joint_rad[0] == pytest.approx(-3.0 * 300 / 600)
    ah.call(lambda cm: cm.p.set("SERVO9_REVERSED", 1))
    assert _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 9, 1000).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah).joint_rad[0] == pytest.approx(3.0)


@pytest.mark.parametrize("ch, pwm, why", [(5, 1500, "not an arm channel"), (9, 2100, "outside"),
                                          (10, 900, "outside"), (9, NAN, "outside"),
                                          (9.5, 1500, "bad channel")])
def test_do_set_servo_denied(ah, ac, ch, pwm, why):
    before = _arm(ah)
    ack = _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, ch, pwm)
    assert ack.result == M.MAV_RESULT_DENIED
    st = recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "Servo" in m.text)
    assert st is not None and why in st.text, st and st.text
    assert _arm(ah) == before


def test_joint_range_limits_the_pwm_map(ah, ac):
    ah.call(lambda cm: cm.p.set("ARM_J2_MIN", -2.0))
    ah.call(lambda cm: cm.p.set("ARM_J2_MAX", 0.0))
    assert _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 10, 2000).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah).joint_rad[1] == pytest.approx(0.0)
    assert _cmd(ac, ARM, M.MAV_CMD_DO_SET_ACTUATOR, NAN, -1.0).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah).joint_rad[1] == pytest.approx(-2.0)


@pytest.mark.parametrize("comp", [ARM, 1])
def test_do_set_actuator_normalized(ah, ac, comp):
    ack = _cmd(ac, comp, M.MAV_CMD_DO_SET_ACTUATOR, 0.5, -0.25, NAN, NAN, NAN, NAN, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED and ack.get_srcComponent() == comp
    t = _arm(ah)
    assert t.kind == ArmTargetKind.JOINTS and t.joint_rad == pytest.approx((1.5, -0.75))
    # NaN = unchanged: joint 1 keeps its target
    assert _cmd(ac, comp, M.MAV_CMD_DO_SET_ACTUATOR, NAN, 1.0, NAN, NAN, NAN, NAN,
                0).result == M.MAV_RESULT_ACCEPTED
    t2 = _arm(ah)
    assert t2.joint_rad == pytest.approx((1.5, 3.0)) and t2.seq == t.seq + 1


@pytest.mark.parametrize("p, why", [
    ((NAN, NAN, NAN, NAN, NAN, NAN, 0), "all NaN"),
    ((1.5, 0.0, NAN, NAN, NAN, NAN, 0), "outside -1..1"),
    ((0.0, -1.01, NAN, NAN, NAN, NAN, 0), "outside -1..1"),
    ((0.0, math.inf, NAN, NAN, NAN, NAN, 0), "outside -1..1"),
    ((0.0, 0.0, NAN, NAN, NAN, NAN, 1), "actuator set")])
@pytest.mark.parametrize("comp", [ARM, 1])
def test_do_set_actuator_denied(ah, ac, comp, p, why):
    before = _arm(ah)
    ack = _cmd(ac, comp, M.MAV_CMD_DO_SET_ACTUATOR, *p)
    assert ack.result == M.MAV_RESULT_DENIED and ack.get_srcComponent() == comp
    st = recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "Actuator" in m.text)
    assert st is not None and why in st.text, st and st.text
    assert _arm(ah) == before


def test_joint_commands_accepted_in_any_mode_and_disarmed(ah, ac):
    assert not ah.commander.armed and ah.commander.mode == CopterMode.STABILIZE
    assert _cmd(ac, 1, M.MAV_CMD_DO_SET_SERVO, 9, 1250).result == M.MAV_RESULT_ACCEPTED
    assert _arm(ah).joint_rad[0] == pytest.approx(-1.5)
    # disarmed, the setpoint (IDLE) still carries the held target
    assert _wait(lambda: ah.setpoints[-1].kind == SetpointKind.IDLE
                 and ah.setpoints[-1].arm == _arm(ah))


# -- tip targets ------------------------------------------------------------------------------------
def test_tip_target_to_the_arm_local_ned_and_body_frd(ah, ac):
    ah.hover(5.0)
    com0 = ah.commander.ctx.shaper.goal
    _tip(ac, ARM, M.MAV_FRAME_LOCAL_NED, (0.3, 0.4, -4.8))
    assert _wait(lambda: _arm(ah).kind == ArmTargetKind.TIP)
    t = _arm(ah)
    assert t.tip_ned_m == pytest.approx((0.3, 0.4, -4.8)) and t.tip_frd_m is None
    assert _wait(lambda: ah.setpoints[-1].arm == t)
    _tip(ac, ARM, M.MAV_FRAME_BODY_FRD, (0.0, 0.45, 0.05))
    assert _wait(lambda: _arm(ah).tip_frd_m is not None)
    t2 = _arm(ah)
    assert t2.kind == ArmTargetKind.TIP and t2.tip_ned_m is None and t2.seq == t.seq + 1
    assert t2.tip_frd_m == pytest.approx((0.0, 0.45, 0.05))
    # the CoM target did not move
    assert tuple(ah.commander.ctx.shaper.goal) == pytest.approx(tuple(com0))


@pytest.mark.parametrize("comp", [1, 0])
def test_position_target_to_the_autopilot_stays_the_com_target(ah, ac, comp):
    ah.hover(5.0)
    before = _arm(ah)
    _tip(ac, comp, M.MAV_FRAME_LOCAL_NED, (1.0, 2.0, -6.0))
    assert _wait(lambda: tuple(ah.commander.ctx.shaper.goal) == pytest.approx((1.0, 2.0, -6.0)))
    assert _arm(ah) == before


@pytest.mark.parametrize("frame, mask", [(M.MAV_FRAME_LOCAL_OFFSET_NED, 0b110111111000),
                                         (M.MAV_FRAME_BODY_NED, 0b110111111000),
                                         (M.MAV_FRAME_LOCAL_NED, 0b110111000111)])
def test_tip_target_bad_frame_or_mask_refused(ah, ac, frame, mask):
    ah.hover(5.0)
    _drain(ac)
    before = _arm(ah)
    _tip(ac, ARM, frame, (0.1, 0.1, 0.1), mask=mask)
    assert _wait(lambda: ah.gcs.arm.rejected_targets == 1)
    st = recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "arm tip target" in m.text)
    assert st is not None
    assert _arm(ah) == before


def test_tip_target_refused_outside_guided_and_nan(ah, ac):
    _tip(ac, ARM, M.MAV_FRAME_LOCAL_NED, (0.3, 0.4, -4.8))          # STABILIZE, disarmed
    assert _wait(lambda: ah.gcs.arm.rejected_targets == 1)
    st = recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "not in GUIDED" in m.text)
    assert st is not None
    ah.hover(5.0)
    _drain(ac)
    _tip(ac, ARM, M.MAV_FRAME_LOCAL_NED, (NAN, 0.4, -4.8))
    assert _wait(lambda: ah.gcs.arm.rejected_targets == 2)
    assert _arm(ah).kind == ArmTargetKind.NONE


def test_leaving_guided_releases_a_world_tip_target(ah, ac):
    ah.hover(5.0)
    _drain(ac)
    _tip(ac, ARM, M.MAV_FRAME_LOCAL_NED, (0.3, 0.4, -4.8))
    assert _wait(lambda: _arm(ah).kind == ArmTargetKind.TIP)
    ac.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(CopterMode.LOITER))
    assert _wait(lambda: ah.commander.mode == CopterMode.LOITER)
    t = _arm(ah)
    # held at the joints' present reference (the controller's r_d, here the fake telemetry's)
    assert t.kind == ArmTargetKind.JOINTS and t.joint_rad == pytest.approx((-0.5, -1.2))
    assert recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "tip target released" in m.text)
    # a body-frame tip target survives a mode change
    ac.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(CopterMode.GUIDED))
    assert _wait(lambda: ah.commander.mode == CopterMode.GUIDED)
    _tip(ac, ARM, M.MAV_FRAME_BODY_FRD, (0.3, 0.0, 0.3))
    assert _wait(lambda: _arm(ah).tip_frd_m is not None)
    ac.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(CopterMode.LOITER))
    assert _wait(lambda: ah.commander.mode == CopterMode.LOITER)
    assert _arm(ah).tip_frd_m == pytest.approx((0.3, 0.0, 0.3))


def test_clamp_statustext_rate_limited(ah, ac):
    for _ in range(5):
        ah.call(lambda cm: cm.note_arm_clamp(True, "0.62 m beyond reach 0.50 m"))
    st = recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "clamped" in m.text)
    assert st is not None and "0.62 m beyond" in st.text
    assert recv(ac, "STATUSTEXT", 0.5, cond=lambda m: "clamped" in m.text) is None
    ah.call(lambda cm: cm.note_arm_clamp(False, ""))
    ah.call(lambda cm: cm.note_arm_clamp(True, "again"))
    assert recv(ac, "STATUSTEXT", 2.0, cond=lambda m: "again" in m.text) is not None


# -- telemetry --------------------------------------------------------------------------------------
def _named(c, seconds):
    got = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = recv(c, "NAMED_VALUE_FLOAT", 0.2)
        if m is not None:
            got.append(m)
    return got


def _rate_sim_hz(msgs, name="ARM_R1"):
    """1 / the median sim-time interval between samples of `name` (robust to a datagram lost
    on a busy machine)."""
    t = sorted(m.time_boot_ms for m in msgs if m.name == name)
    assert len(t) >= 5, t
    d = sorted(b - a for a, b in zip(t, t[1:]))
    mid = len(d) // 2
    return 1000.0 / (d[mid] if len(d) % 2 else 0.5 * (d[mid - 1] + d[mid]))


def test_named_value_floats_names_values_and_default_rate(ah, ac):
    assert _cmd(ac, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
                0).result == M.MAV_RESULT_ACCEPTED                 # back to the default
    got = _named(ac, 1.5)
    assert got and all(m.get_srcComponent() == ARM for m in got)
    assert {m.name for m in got} == NAMES
    last = {m.name: m.value for m in got}
    assert last["ARM_R1"] == pytest.approx(-0.5) and last["ARM_R2"] == pytest.approx(-1.25)
    assert (last["TIP_X"], last["TIP_Y"], last["TIP_Z"]) == pytest.approx((1.0, 2.0, -5.5))
    assert last["LYAP_V"] == pytest.approx(0.25) and last["TIP_DIST"] == pytest.approx(0.5)
    # 10 Hz of simulated time (the harness runs faster than real time), stamped in sim time
    assert _rate_sim_hz(got) == pytest.approx(10.0, rel=0.1)
    assert abs(max(m.time_boot_ms for m in got) / 1000.0 - ah.commander.time_s) < 1.0


def test_set_message_interval_on_the_arm(ah, ac):
    ack = _cmd(ac, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 1e6 / 50)
    assert ack.result == M.MAV_RESULT_ACCEPTED and ack.get_srcComponent() == ARM
    time.sleep(0.2)
    got = _named(ac, 1.5)
    assert _rate_sim_hz(got) == pytest.approx(50.0, rel=0.1)
    ac.mav.command_long_send(SYSID, ARM, M.MAV_CMD_GET_MESSAGE_INTERVAL, 0,
                             M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 0, 0, 0, 0, 0, 0)
    mi = recv(ac, "MESSAGE_INTERVAL", 2.0)
    assert mi.get_srcComponent() == ARM and mi.interval_us == 20000
    # the vehicle's own streams are another component's: a NAMED_VALUE_FLOAT rate asked of 1
    # is not the arm's
    ack = _cmd(ac, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, 1e6)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED
    # the arm streams nothing else
    ack = _cmd(ac, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_ATTITUDE, 1e5)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED
    # stop, then back to the default
    assert _cmd(ac, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
                -1).result == M.MAV_RESULT_ACCEPTED
    time.sleep(0.1)
    _named(ac, 0.1)
    assert _named(ac, 0.6) == []
    assert _cmd(ac, ARM, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
                0).result == M.MAV_RESULT_ACCEPTED
    assert _rate_sim_hz(_named(ac, 1.5)) == pytest.approx(10.0, rel=0.15)


def test_request_message_on_the_arm(ah, ac):
    ack = _cmd(ac, ARM, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_HEARTBEAT)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    ack = _cmd(ac, ARM, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == M.MAV_RESULT_UNSUPPORTED and ack.get_srcComponent() == ARM


def test_servo_output_raw_shows_the_joints(ah, ac):
    assert _cmd(ac, 1, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
                1e5).result == M.MAV_RESULT_ACCEPTED
    so = recv(ac, "SERVO_OUTPUT_RAW", 2.0)
    assert so is not None and so.get_srcComponent() == 1
    # measured joints (-0.5, -1.25) rad over -3..3 rad = 1000..2000 us
    assert so.servo9_raw == round(1500 - 0.5 / 3 * 500)
    assert so.servo10_raw == round(1500 - 1.25 / 3 * 500)


# -- missions ------------------------------------------------------------------------------------
def _servo_item(seq, ch, pwm):
    return wp(seq, cmd=M.MAV_CMD_DO_SET_SERVO, frame=M.MAV_FRAME_MISSION, p=(ch, pwm, 0, 0),
              x=0, y=0, alt=0.0)


def _arm_mission():
    dn = 4e-5                                               # ~4.5 m north
    return [wp(0, frame=M.MAV_FRAME_GLOBAL, alt=584.0, current=1),
            wp(1, cmd=M.MAV_CMD_NAV_TAKEOFF, x=0, y=0, alt=5.0),
            wp(2, HOME_LAT + dn, HOME_LON, 5.0, p=(0.5, 0.3, 0.0, NAN)),   # hold 0.5 s, r 0.3 m
            _servo_item(3, 9, 1250),
            _servo_item(4, 10, 1900),
            wp(5, HOME_LAT + 2 * dn, HOME_LON, 5.0),
            wp(6, cmd=M.MAV_CMD_NAV_LAND, x=0, y=0, alt=0.0)]


def test_mission_set_servo_moves_the_arm_at_its_item(ah, ac):
    ack, _ = upload(ac, _arm_mission())
    assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
    home = None

    def start(cm):
        assert cm.set_mode(CopterMode.GUIDED).result == 0
        assert cm.arm().result == 0
        assert cm.mission_start(0, 0).result == 0
    ah.call(start)
    assert _wait(lambda: ah.commander.mission.seq >= 5, timeout=30.0)
    home = ah.commander.home_ned
    sps = list(ah.setpoints)
    first = next(i for i, sp in enumerate(sps) if sp.arm is not None
                 and sp.arm.kind == ArmTargetKind.JOINTS)
    # joint 1 then joint 2 in the same step: the target at once is both
    assert sps[first].arm.joint_rad == pytest.approx((-1.5, 2.4))
    # the arm moved when the vehicle had held waypoint 2 (4.45 m north of home), not before
    assert all(sp.arm.kind == ArmTargetKind.NONE for sp in sps[:first])
    assert ah.commander.mission.seq >= 5
    n_at = sps[first].pos_ned_m[0] - home[0]
    assert abs(n_at - 4.45) < 0.3, n_at


@pytest.mark.parametrize("item, result", [
    (_servo_item(3, 5, 1500), M.MAV_MISSION_INVALID_PARAM1),
    (_servo_item(3, 9, 2500), M.MAV_MISSION_INVALID_PARAM2),
    (_servo_item(3, 10, NAN), M.MAV_MISSION_INVALID_PARAM2)])
def test_mission_set_servo_checked_at_upload(ah, ac, item, result):
    items = _arm_mission()
    items[3] = item
    ack, _ = upload(ac, items)
    assert ack is not None and ack.type == result


def test_mission_set_servo_unsupported_without_an_arm(tmp_path):
    h = CommanderHarness(tmp_path, "hexa")
    try:
        c = _client(h.port())
        ack, _ = upload(c, _arm_mission())
        assert ack is not None and ack.type == M.MAV_MISSION_UNSUPPORTED
        c.close()
    finally:
        h.stop()
