"""Full-pose offboard over MAVLink (issue #4): SET_POSITION_TARGET_LOCAL_NED passthrough with
time_boot_ms sample times, SET_ATTITUDE_TARGET as the orientation of an omnidirectional
airframe (body rates, thrust_body extension), stream timeouts, rejections, and the mission
attitude item (DO_MOUNT_CONTROL) at upload."""
from __future__ import annotations

import math
import struct
import time

import pytest
from pymavlink import mavutil

from sitl.geometry import euler_to_quat
from autopilot.types import SetpointKind
from autopilot.vehicle_api import CommandResult, CopterMode, MavResult
from commander_harness import CommanderHarness
from gcs_harness import SYSID, Harness, connect, recv
from test_mission_helpers import MissionHarness, gcs_client, upload, wp

M = mavutil.mavlink
NAN = float("nan")
IGNORE_YAW = 0b110000000000                 # yaw and yaw rate ignored: pos + vel + acc used
IGNORE_ACC_YAW = IGNORE_YAW | 0b111000000   # pos + vel
ATT_ONLY = 64 | 7                            # thrust and body rates ignored
THRUST_BODY_SET = 32


def f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", v))[0]


class SetAttitudeTargetThrustBody(M.MAVLink_set_attitude_target_message):
    """SET_ATTITUDE_TARGET with the upstream `thrust_body` extension (float[3] after type_mask),
    which pymavlink's bundled dialects lack (as the PX4 ground stations send it). Same message
    id and CRC_EXTRA (extensions do not change it); pymavlink frames, truncates and signs it."""
    unpacker = struct.Struct("<I4fffffBBB3f")

    def __init__(self, time_boot_ms, target_system, target_component, type_mask, q,
                 body_roll_rate, body_pitch_rate, body_yaw_rate, thrust, thrust_body):
        super().__init__(time_boot_ms, target_system, target_component, type_mask, q,
                         body_roll_rate, body_pitch_rate, body_yaw_rate, thrust)
        self.thrust_body = list(thrust_body)

    def pack(self, mav, force_mavlink1=False):
        return self._pack(mav, self.crc_extra, self.unpacker.pack(
            self.time_boot_ms, *self.q, self.body_roll_rate, self.body_pitch_rate,
            self.body_yaw_rate, self.thrust, self.target_system, self.target_component,
            self.type_mask, *self.thrust_body), force_mavlink1=force_mavlink1)


def _client(port):
    c = connect(port)
    c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert c.wait_heartbeat(timeout=3) is not None
    return c


def _pva(c, t_ms, p, v, a=(0.0, 0.0, 0.0), mask=IGNORE_YAW, frame=M.MAV_FRAME_LOCAL_NED):
    c.mav.set_position_target_local_ned_send(int(t_ms), SYSID, 1, frame, mask, *p, *v, *a,
                                             0.0, 0.0)


def _att(c, q, mask=ATT_ONLY, rates=(0.0, 0.0, 0.0), thrust=0.0, t_ms=0):
    c.mav.set_attitude_target_send(int(t_ms), SYSID, 1, mask, list(q), *rates, thrust)


def _wait(cond, timeout=3.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.005)
    return False


def _our_time_ms(c) -> int:
    """Our time_boot_ms (sim time) as a client learns it: the newest ATTITUDE received."""
    last = None
    while True:                                   # what is queued already, newest last
        m = c.recv_match(type="ATTITUDE", blocking=False)
        if m is None:
            break
        last = m
    if last is None:
        last = recv(c, "ATTITUDE", 3.0)
    assert last is not None
    return last.time_boot_ms


# -- time_boot_ms -> sample time (the MAVLink layer) -----------------------------------------------
@pytest.fixture
def fake(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path, airframe="biotetra")
    yield h
    h.stop()


@pytest.fixture
def fc(fake):
    c = _client(fake.port())
    yield c
    c.close()


def test_plausible_time_boot_ms_is_the_sample_time(fc, fake):
    time.sleep(0.3)
    now_ms = int(fake.vehicle.status().time_s * 1000)
    _pva(fc, now_ms - 300, (1.0, 2.0, -3.0), (0.5, 0.0, 0.0))
    assert _wait(lambda: len(fake.vehicle.sample_times) == 1)
    assert fake.vehicle.sample_times[0] == pytest.approx((now_ms - 300) / 1000.0, abs=1e-9)
    _, pos, vel, acc, yaw, rate = fake.vehicle.called("set_guided_target")[0]
    assert pos == (1.0, 2.0, -3.0) and vel == (0.5, 0.0, 0.0) and acc == (0.0, 0.0, 0.0)
    assert yaw is None and rate is None


@pytest.mark.parametrize("offset_ms", [+5000, -5000, "zero"])
def test_implausible_time_boot_ms_uses_the_receive_time(fc, fake, offset_ms):
    fake.vehicle.sim_speed = 10.0                    # our clock well past 1 s: 0 is implausible
    time.sleep(0.3)
    now_ms = int(fake.vehicle.status().time_s * 1000)
    stamp = 0 if offset_ms == "zero" else max(0, now_ms + offset_ms)
    _pva(fc, stamp, (1.0, 2.0, -3.0), (0.5, 0.0, 0.0))
    assert _wait(lambda: len(fake.vehicle.sample_times) == 1)
    t_rx = fake.vehicle.sample_times[0]
    assert abs(t_rx - now_ms / 1000.0) < 1.0 and abs(t_rx - stamp / 1000.0) > 1.0


# -- SET_ATTITUDE_TARGET parsing (the MAVLink layer) --------------------------------------------
def test_attitude_target_fields_omni(fc, fake):
    q = euler_to_quat(0.1, 0.2, 0.3)
    _att(fc, q)                                             # attitude only
    _att(fc, q, mask=64, rates=(0.1, -0.2, 0.3))            # + body rates
    _att(fc, q, mask=64 | 2, rates=(0.1, -0.2, 0.3))        # pitch rate ignored
    _att(fc, q, mask=7, thrust=0.7)                         # + ArduCopter thrust
    assert _wait(lambda: len(fake.vehicle.called("set_attitude_target")) == 4)
    calls = fake.vehicle.called("set_attitude_target")
    assert calls[0][1] == pytest.approx(q, abs=1e-7) and calls[0][2] is None
    assert calls[0][3]["body_rates_frd_rad_s"] is None and calls[0][3]["thrust_body"] is None
    assert "sample_time_s" in calls[0][3]          # time_boot_ms -> extrapolation with the rates
    assert calls[1][3]["body_rates_frd_rad_s"] == pytest.approx((0.1, -0.2, 0.3), abs=1e-7)
    assert calls[2][3]["body_rates_frd_rad_s"] == pytest.approx((0.1, 0.0, 0.3), abs=1e-7)
    assert calls[3][2] == pytest.approx(0.7) and calls[3][3]["body_rates_frd_rad_s"] is None
    assert fake.gcs.rejected_targets == 0


@pytest.mark.parametrize("tb", [(0.1, -0.2, -0.6), (0.0, 0.0, -0.5), (0.0, 0.0, 0.0)])
def test_thrust_body_extension_is_read(fc, fake, tb):
    q = (1.0, 0.0, 0.0, 0.0)
    fc.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, ATT_ONLY | THRUST_BODY_SET, q,
                                            0.0, 0.0, 0.0, 0.0, tb))
    assert _wait(lambda: len(fake.vehicle.called("set_attitude_target")) == 1)
    extra = fake.vehicle.called("set_attitude_target")[0][3]
    assert extra["thrust_body"] == pytest.approx(tb, abs=1e-7)


def test_thrust_body_without_the_flag_is_not_used(fc, fake):
    fc.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, ATT_ONLY, (1.0, 0.0, 0.0, 0.0),
                                            0.0, 0.0, 0.0, 0.0, (0.0, 0.0, -0.5)))
    assert _wait(lambda: len(fake.vehicle.called("set_attitude_target")) == 1)
    assert fake.vehicle.called("set_attitude_target")[0][3]["thrust_body"] is None


def test_bad_attitude_targets_are_counted_not_passed(fc, fake):
    q = (1.0, 0.0, 0.0, 0.0)
    _att(fc, q, mask=128 | 64)                                   # rates only: unsupported
    _att(fc, q, mask=64, rates=(NAN, 0.0, 0.0))                   # bad rate
    _att(fc, q, mask=64, rates=(100.0, 0.0, 0.0))                 # absurd rate
    fc.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, ATT_ONLY | THRUST_BODY_SET, q,
                                            0, 0, 0, 0, (0.0, 0.0, -1.5)))   # |thrust_body| > 1
    fc.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, ATT_ONLY | THRUST_BODY_SET, q,
                                            0, 0, 0, 0, (NAN, 0.0, 0.0)))
    _att(fc, q)                                                   # a good one last
    assert _wait(lambda: len(fake.vehicle.called("set_attitude_target")) == 1)
    time.sleep(0.05)
    assert len(fake.vehicle.called("set_attitude_target")) == 1
    assert fake.gcs.rejected_targets == 5 and fake.gcs.errors == 0


def test_vehicle_refusal_is_counted(fc, fake):
    fake.vehicle.attitude_result = CommandResult(MavResult.DENIED, "no")
    _att(fc, (1.0, 0.0, 0.0, 0.0))
    assert _wait(lambda: fake.gcs.rejected_targets == 1)


def test_os4_attitude_target_as_today(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path, airframe="os4")
    try:
        c = _client(h.port())
        c.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, THRUST_BODY_SET, (1.0, 0, 0, 0),
                                               5.0, 0.0, 0.0, 0.6, (0.0, 0.0, -2.0)))
        assert _wait(lambda: len(h.vehicle.called("set_attitude_target")) == 1)
        _, q, thrust, extra = h.vehicle.called("set_attitude_target")[0]
        assert thrust == pytest.approx(0.6) and extra == {}       # rates/thrust_body ignored
        assert h.gcs.rejected_targets == 0
        c.close()
    finally:
        h.stop()


# -- the real Commander: what the controller gets --------------------------------------------------
@pytest.fixture
def ch(tmp_path):
    h = CommanderHarness(tmp_path, "biotetra")
    yield h
    h.stop()


@pytest.fixture
def cc(ch):
    c = _client(ch.port())
    ch.hover()
    yield c
    c.close()


def _traj(t0, p0, v0, a):
    def at(t):
        dt = t - t0
        return (tuple(p0[i] + v0[i] * dt + 0.5 * a[i] * dt * dt for i in range(3)),
                tuple(v0[i] + a[i] * dt for i in range(3)))
    return at


def _stream(c, ch, traj, a, seconds, q=None, stamp=lambda c, ch: _our_time_ms(c)):
    """Send samples of `traj` stamped with our time_boot_ms as the client last heard it."""
    end = time.monotonic() + seconds
    n = 0
    while time.monotonic() < end:
        t_ms = stamp(c, ch)
        p, v = traj(t_ms / 1000.0)
        _pva(c, t_ms, p, v, a)
        if q is not None:
            _att(c, q, t_ms=t_ms)
        n += 1
        time.sleep(0.02)
    return n


def test_streamed_trajectory_reaches_the_controller_exactly(cc, ch):
    """Constant-acceleration trajectory: whatever sample the commander last got and however late
    it came, the extrapolated setpoint is the trajectory itself (no shaper, no latency)."""
    t0 = _our_time_ms(cc) / 1000.0
    p0 = ch.pos
    v0, a = (0.5, 0.2, -0.1), (0.2, -0.1, 0.05)
    traj = _traj(t0, p0, v0, a)
    p, v = traj(t0)
    _pva(cc, t0 * 1000, p, v, a)
    assert _wait(lambda: ch.commander._pva is not None)
    t_start = ch.t
    n = _stream(cc, ch, traj, a, 1.0)
    t_end = ch.t
    sps = [sp for sp in ch.since(t_start) if sp.time_s <= t_end]
    assert n >= 10 and len(sps) > 200
    for sp in sps:
        p, v = traj(sp.time_s)
        assert sp.kind == SetpointKind.POSITION
        assert math.dist(sp.pos_ned_m, p) < 2e-4, (sp.time_s, sp.pos_ned_m, p)
        assert math.dist(sp.vel_ned_m_s, v) < 1e-5
        assert sp.accel_ned_m_s2 == pytest.approx(tuple(f32(x) for x in a), abs=1e-9)
    assert ch.gcs.rejected_targets == 0


def test_attitude_and_position_streams_combine_then_time_out(cc, ch):
    q = euler_to_quat(math.radians(15), math.radians(-60), math.radians(30))
    q32 = tuple(f32(x) for x in q)
    n32 = math.sqrt(sum(x * x for x in q32))
    t0 = _our_time_ms(cc) / 1000.0
    a = (0.0, 0.0, 0.0)
    traj = _traj(t0, ch.pos, (0.3, 0.0, 0.0), a)
    p, v = traj(t0)
    _pva(cc, t0 * 1000, p, v, a)
    _att(cc, q)
    assert _wait(lambda: ch.commander._pva is not None and ch.commander._pose_att is not None)
    t_start = ch.t
    _stream(cc, ch, traj, a, 0.6, q=q)
    sps = ch.since(t_start)
    assert len(sps) > 100
    for sp in sps:
        assert sp.q_ned_frd == pytest.approx(tuple(x / n32 for x in q32), abs=1e-9)
        assert math.dist(sp.pos_ned_m, traj(sp.time_s)[0]) < 2e-4
    # both streams stop: GUID_TIMEOUT (wall) later, level and holding, with STATUSTEXTs
    ch.wall_offset += 3.5
    texts = set()
    end = time.monotonic() + 3.0
    while time.monotonic() < end and len(texts) < 2:
        st = recv(cc, "STATUSTEXT", 0.5, cond=lambda m: "stream lost" in m.text)
        if st is not None:
            texts.add(st.text.split(":")[1].strip().split()[0])
    assert texts == {"position", "attitude"}
    t = ch.t
    assert _wait(lambda: ch.t > t + 4.0, timeout=10.0)              # 4 s of sim time later
    sp = ch.setpoints[-1]
    yaw = sp.yaw_rad
    assert sp.q_ned_frd == pytest.approx(euler_to_quat(0.0, 0.0, yaw), abs=1e-9)
    assert math.hypot(*ch.vel[:2]) < 0.05                             # holding position
    assert ch.commander._pva is None and ch.commander._pose_att is None


def test_attitude_target_rejected_outside_guided_and_bad_quaternion(cc, ch):
    _att(cc, (0.0, 0.0, 0.0, 0.0))
    _att(cc, (NAN, 0.0, 0.0, 1.0))
    assert _wait(lambda: ch.gcs.rejected_targets == 2)
    cc.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, int(CopterMode.LOITER))
    assert _wait(lambda: ch.commander.mode == CopterMode.LOITER)
    _att(cc, euler_to_quat(0.0, 0.5, 0.0))
    assert _wait(lambda: ch.gcs.rejected_targets == 3)
    assert ch.commander._pose_att is None
    sp = ch.setpoints[-1]
    assert sp.q_ned_frd == pytest.approx(euler_to_quat(0.0, 0.0, sp.yaw_rad), abs=1e-9)


def test_thrust_body_becomes_the_body_force(cc, ch):
    cc.mav.send(SetAttitudeTargetThrustBody(0, SYSID, 1, ATT_ONLY | THRUST_BODY_SET,
                                            (1.0, 0.0, 0.0, 0.0), 0, 0, 0, 0,
                                            (0.0, 0.25, -0.5)))
    assert _wait(lambda: ch.setpoints[-1].force_frd_n is not None)
    fmax = ch.af.max_thrust_n()
    assert ch.setpoints[-1].force_frd_n == pytest.approx((0.0, 0.25 * fmax, -0.5 * fmax))


def test_os4_setpoints_never_carry_an_attitude(tmp_path):
    h = CommanderHarness(tmp_path, "os4")
    try:
        c = _client(h.port())
        h.hover()
        _att(c, euler_to_quat(0.1, 0.0, 0.0), mask=7, thrust=0.5)
        assert _wait(lambda: h.setpoints[-1].kind == SetpointKind.ATTITUDE_ALT)
        assert all(sp.q_ned_frd is None for sp in list(h.setpoints))
        c.close()
    finally:
        h.stop()


# -- motor failures end to end: SYS_STATUS, STATUSTEXT, actuator_failures --------------------------
def test_motor_failure_reported_in_sys_status(cc, ch):
    bit = M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    ok, why = ch.params.set("SIM_FAULT_ENABLE", 1, persist=False)
    assert ok, why
    cc.mav.command_long_send(SYSID, 1, M.MAV_CMD_INJECT_FAILURE, 0,
                             M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 3, 0, 0, 0, 0)
    ack = recv(cc, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_INJECT_FAILURE)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
    st = recv(cc, "STATUSTEXT", cond=lambda m: "motor 3" in m.text)
    assert st is not None and st.severity == M.MAV_SEVERITY_CRITICAL
    assert ch.commander.actuator_failures == frozenset({2})
    assert ch.sent[-1] == {"fault": {"motor": {"instance": 3, "mode": "off"}}}
    sys = recv(cc, "SYS_STATUS", 3.0, cond=lambda m: not m.onboard_control_sensors_health & bit)
    assert sys is not None and sys.onboard_control_sensors_present & bit
    cc.mav.command_long_send(SYSID, 1, M.MAV_CMD_INJECT_FAILURE, 0,
                             M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OK, 0, 0, 0, 0, 0)
    ack = recv(cc, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_INJECT_FAILURE)
    assert ack is not None and ack.result == M.MAV_RESULT_ACCEPTED
    assert recv(cc, "SYS_STATUS", 3.0, cond=lambda m: m.onboard_control_sensors_health & bit)
    assert ch.commander.actuator_failures == frozenset()


# -- mission upload: DO_MOUNT_CONTROL ------------------------------------------------------------
def _attitude_mission(pitch=30.0, roll=-10.0, yaw=NAN):
    return [wp(0, frame=M.MAV_FRAME_GLOBAL, alt=584.0, current=1),
            wp(1, cmd=M.MAV_CMD_NAV_TAKEOFF, x=0, y=0, alt=5.0),
            wp(2, cmd=M.MAV_CMD_DO_MOUNT_CONTROL, frame=M.MAV_FRAME_MISSION,
               p=(pitch, roll, yaw, 0.0), x=0, y=0, alt=float(M.MAV_MOUNT_MODE_MAVLINK_TARGETING)),
            wp(3, alt=5.0),
            wp(4, cmd=M.MAV_CMD_NAV_LAND, x=0, y=0, alt=0.0)]


@pytest.mark.parametrize("airframe, kw, result", [
    ("biotetra", {}, M.MAV_MISSION_ACCEPTED),
    ("biotetra", {"yaw": 90.0}, M.MAV_MISSION_ACCEPTED),
    ("biotetra", {"pitch": NAN, "roll": NAN}, M.MAV_MISSION_ACCEPTED),
    ("biotetra", {"pitch": 400.0}, M.MAV_MISSION_INVALID_PARAM1),
    ("biotetra", {"roll": -361.0}, M.MAV_MISSION_INVALID_PARAM2),
    ("biotetra", {"yaw": math.inf}, M.MAV_MISSION_INVALID_PARAM3),
    ("os4", {}, M.MAV_MISSION_UNSUPPORTED)])
def test_mission_attitude_item_upload(tmp_path, airframe, kw, result):
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path, airframe=airframe)
    try:
        c = gcs_client(h.port())
        items = _attitude_mission(**kw)
        ack, _ = upload(c, items)
        assert ack is not None and ack.type == result
        stored = h.store.items(0)
        if result == M.MAV_MISSION_ACCEPTED:
            assert len(stored) == len(items) and stored[2].command == 205
        else:
            assert stored == ()                                   # nothing half-stored
        c.close()
    finally:
        h.stop()


def test_mission_attitude_item_legacy_upload_biotetra(tmp_path):
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path, airframe="biotetra")
    try:
        c = gcs_client(h.port())
        ack, _ = upload(c, _attitude_mission(yaw=45.0), legacy=True)
        assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
        it = h.store.items(0)[2]
        assert (it.param1, it.param2, it.param3) == (30.0, -10.0, 45.0)
        c.close()
    finally:
        h.stop()


@pytest.mark.parametrize("name", ["biotetra_attitude.plan", "biotetra_attitude.waypoints"])
@pytest.mark.parametrize("airframe, result", [("biotetra", M.MAV_MISSION_ACCEPTED),
                                              ("os4", M.MAV_MISSION_UNSUPPORTED)])
def test_example_attitude_missions_upload(tmp_path, name, airframe, result):
    from pathlib import Path
    from autopilot.mission.items import MissionItem
    from gcs_scripts.plan_files import read_any
    repo = Path(__file__).resolve().parents[2]
    plan = read_any(repo / "gcs_scripts" / "examples" / name)[0]
    items = [MissionItem(i.seq, i.frame, i.command, i.current, i.autocontinue, *i.params, i.x,
                         i.y, i.z) for i in plan]
    assert [i.command for i in items].count(M.MAV_CMD_DO_MOUNT_CONTROL) == 3
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path, airframe=airframe)
    try:
        c = gcs_client(h.port())
        ack, _ = upload(c, items)
        assert ack is not None and ack.type == result
        c.close()
    finally:
        h.stop()
