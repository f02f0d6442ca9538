"""Commander, full pose (issue #4): position/velocity/acceleration passthrough, the attitude
target of omnidirectional airframes, mission attitudes (DO_MOUNT_CONTROL), motor failures.

The commander runs on its own here: a kinematic stand-in for controller + physics makes the
estimate follow the setpoint exactly, so what is checked is the Setpoint itself (the full-pose
controller and the tilt allocator have their own tests)."""
from __future__ import annotations

import math

import pytest

from autopilot.commander import mission_exec as mx
from autopilot.commander.commander import Commander
from autopilot.commander.full_pose import ATT_SLEW_RAD_S, propagate
from sitl.geometry import euler_to_quat, quat_to_euler
from autopilot.mission.items import FRAME_GLOBAL_RELATIVE_ALT_INT, FRAME_MISSION, MissionItem
from autopilot.mission.store import MissionStore
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import Estimate, SensorFrame, SetpointKind
from autopilot.vehicle_api import CopterMode, MavResult
from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME, ned_to_geodetic
from sitl.geometry import G

DT = 1.0 / 250.0
NAN = math.nan


class Wall:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def qdist(a, b) -> float:
    """Rotation angle between two unit quaternions [rad]."""
    d = abs(sum(x * y for x, y in zip(a, b)))
    return 2.0 * math.acos(min(1.0, d))


class Kinematic:
    """Commander + a vehicle that is wherever the setpoint says (perfect tracking)."""

    def __init__(self, airframe: str = "biotetra"):
        self.af = load_airframe(airframe)
        self.params = ParamStore(load_schema(), self.af.parameters)
        self.wall = Wall()
        self.missions = MissionStore()
        self.c = Commander(self.af, self.params, DEFAULT_HOME, "truth", wall_clock=self.wall,
                           missions=self.missions)
        self.sent: list[dict] = []
        self.c.physics_control = self.sent.append
        self.t = 0.0
        self.n = 0
        self.pos, self.vel, self.q = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0)
        self.sp = None
        self.step(10)

    def step(self, n: int = 1, wall_dt: float = DT):
        for _ in range(n):
            self.t += DT
            self.n += 1
            self.wall.t += wall_dt
            f = SensorFrame(self.t, self.n, (0.0, 0.0, 0.0), (0.0, 0.0, -9.8), self.pos,
                            self.vel, self.q, (0.0, 0.0, 0.0), (0.0, 0.0, -9.8),
                            battery_voltage_v=16.4)
            est = Estimate(self.t, self.pos, self.vel, self.q, (0.0, 0.0, 0.0))
            self.sp = self.c.update(f, est, {"attitude": True, "position": True, "gps": True},
                                    self.af.mass_kg * G, DT)
            if self.sp.kind == SetpointKind.POSITION and not self.c.landed:
                self.pos, self.vel = self.sp.pos_ned_m, self.sp.vel_ned_m_s
            if self.sp.q_ned_frd is not None:
                self.q = self.sp.q_ned_frd
        return self.sp

    def hover(self, alt: float = 5.0):
        c = self.c
        assert c.set_mode(CopterMode.GUIDED).result == MavResult.ACCEPTED
        assert c.arm().result == MavResult.ACCEPTED
        assert c.takeoff(alt).result == MavResult.ACCEPTED
        self.step(int(1.0 / DT))                         # reference rises, vehicle still down
        self.pos, self.vel = (0.0, 0.0, -0.5), (0.0, 0.0, -0.5)
        self.step(int(8.0 / DT))
        assert not c.landed and abs(self.pos[2] + alt) < 0.01
        return self


@pytest.fixture()
def omni():
    return Kinematic("biotetra").hover()


@pytest.fixture()
def os4():
    return Kinematic("os4").hover()


# -- passthrough (every airframe) --------------------------------------------------------------
@pytest.mark.parametrize("airframe", ["biotetra", "os4"])
def test_pos_vel_acc_sample_passes_through_extrapolated_to_now(airframe):
    k = Kinematic(airframe).hover()
    p, v, a = (1.0, -2.0, -5.5), (0.5, 0.25, -0.1), (0.2, -0.1, 0.05)
    t0 = k.t - 0.3                                     # stamped 0.3 s ago (time_boot_ms)
    assert k.c.set_guided_target(p, v, a, None, None, sample_time_s=t0).result == 0
    for _ in range(100):                               # no new sample: the polynomial, exactly
        sp = k.step()
        dt = sp.time_s - t0
        for i in range(3):
            assert sp.pos_ned_m[i] == pytest.approx(p[i] + v[i] * dt + 0.5 * a[i] * dt * dt,
                                                    abs=1e-12)
            assert sp.vel_ned_m_s[i] == pytest.approx(v[i] + a[i] * dt, abs=1e-12)
        assert sp.accel_ned_m_s2 == a
        assert sp.use_position_xy and sp.use_position_z


def test_sample_time_none_means_now(omni):
    p, v = (0.0, 0.0, -5.0), (1.0, 0.0, 0.0)
    omni.c.set_guided_target(p, v, None, None, None)
    t0 = omni.t
    sp = omni.step()
    assert sp.pos_ned_m[0] == pytest.approx(v[0] * (sp.time_s - t0), abs=1e-12)
    assert sp.accel_ned_m_s2 == (0.0, 0.0, 0.0)


def test_position_only_target_is_still_shaped(os4):
    os4.c.set_guided_target((20.0, 0.0, -5.0), None, None, None, None)
    sp = os4.step()
    assert 0.0 <= sp.pos_ned_m[0] < 0.01                     # the shaper starts from here
    assert os4.c.shaper.goal[0] == 20.0


def test_lost_position_stream_holds_position(omni):
    k = omni
    k.c.set_guided_target((0.0, 0.0, -5.0), (1.0, 0.0, 0.0), None, None, None,
                          sample_time_s=k.t)
    k.step(int(1.0 / DT), wall_dt=0.0)               # wall time stands still: stream alive
    assert k.vel[0] == pytest.approx(1.0)
    k.wall.t += 3.1                                  # GUID_TIMEOUT (3 s, wall clock)
    k.step()
    assert any("position target stream lost" in m for _, m in k.c.messages)
    k.step(int(6.0 / DT))
    assert abs(k.vel[0]) < 1e-3 and k.c._pva is None


def test_sample_older_than_the_timeout_in_sim_time_is_lost(omni):
    omni.c.set_guided_target((0.0, 0.0, -5.0), (1.0, 0.0, 0.0), None, None, None,
                             sample_time_s=omni.t - 5.0)
    omni.step()
    assert any("position target stream lost" in m for _, m in omni.c.messages)


# -- omnidirectional attitude target --------------------------------------------------------------
def test_attitude_target_and_position_stream_both_reach_the_setpoint(omni):
    k = omni
    q = euler_to_quat(math.radians(20), math.radians(-35), math.radians(60))
    p, v = (2.0, 1.0, -6.0), (0.3, 0.0, 0.0)
    assert k.c.set_guided_target(p, v, None, None, None, sample_time_s=k.t).result == 0
    assert k.c.set_attitude_target(q, None, body_rates_frd_rad_s=(0.0, 0.1, 0.0)).result == 0
    t0 = k.t
    sp = k.step()
    assert sp.pos_ned_m[0] == pytest.approx(p[0] + v[0] * (sp.time_s - t0), abs=1e-12)
    # the attitude sample is turned on with its body rates to the setpoint's time
    assert sp.q_ned_frd == pytest.approx(propagate(q, (0.0, 0.1, 0.0), sp.time_s - t0),
                                         abs=1e-12)
    assert sp.omega_ff_frd_rad_s == (0.0, 0.1, 0.0) and sp.force_frd_n is None
    # the streams are independent: a new position sample keeps the attitude and vice versa
    k.c.set_guided_target((3.0, 1.0, -6.0), v, None, None, None, sample_time_s=k.t)
    sp = k.step()
    assert sp.q_ned_frd == pytest.approx(propagate(q, (0.0, 0.1, 0.0), sp.time_s - t0),
                                         abs=1e-12)
    q2 = euler_to_quat(0.0, math.radians(90), 0.0)
    k.c.set_attitude_target(q2, None)
    sp = k.step()
    assert sp.q_ned_frd == pytest.approx(q2, abs=1e-12) and sp.omega_ff_frd_rad_s is None
    assert sp.pos_ned_m[0] > 3.0


def test_attitude_target_alone_holds_position(omni):
    k = omni
    here = k.pos
    q = euler_to_quat(0.0, math.radians(170), math.radians(10))     # nearly upside down
    for _ in range(20):
        assert k.c.set_attitude_target(q, None).result == 0
        sp = k.step(25)
        assert sp.q_ned_frd == pytest.approx(q, abs=1e-12)
        assert math.dist(sp.pos_ned_m, here) < 1e-9 and sp.kind == SetpointKind.POSITION


def test_attitude_stream_lost_goes_back_to_level_smoothly(omni):
    k = omni
    q = euler_to_quat(math.radians(30), math.radians(40), math.radians(45))
    k.c.set_attitude_target(q, None)
    k.step(10, wall_dt=0.0)
    k.wall.t += 3.1
    sp = k.step()
    assert any("attitude target stream lost" in m for _, m in k.c.messages)
    assert qdist(sp.q_ned_frd, q) <= ATT_SLEW_RAD_S * DT * 1.01     # no step
    prev = sp.q_ned_frd
    for _ in range(int(2.0 / DT)):
        sp = k.step()
        assert qdist(sp.q_ned_frd, prev) <= ATT_SLEW_RAD_S * DT * 1.5
        prev = sp.q_ned_frd
    level = euler_to_quat(0.0, 0.0, quat_to_euler(q)[2])
    assert qdist(sp.q_ned_frd, level) < 1e-9
    assert sp.omega_ff_frd_rad_s is None


def test_thrust_body_is_a_body_force(omni):
    k = omni
    assert k.c.set_attitude_target((1.0, 0.0, 0.0, 0.0), None,
                                   thrust_body=(0.1, 0.0, -0.4)).result == 0
    sp = k.step()
    fmax = k.af.max_thrust_n()
    assert sp.force_frd_n == pytest.approx((0.1 * fmax, 0.0, -0.4 * fmax))
    k.wall.t += 3.1
    assert k.step().force_frd_n is None                               # timeout: no force


def test_thrust_climb_rate_moves_the_hold(omni):
    k = omni
    z0 = k.pos[2]
    for _ in range(10):
        k.c.set_attitude_target((1.0, 0.0, 0.0, 0.0), 1.0)        # full climb (ArduCopter)
        k.step(25)
    assert k.pos[2] < z0 - 0.5


@pytest.mark.parametrize("q, why", [
    ((NAN, 0.0, 0.0, 0.0), "bad quaternion"), ((0.0, 0.0, 0.0, 0.0), "not unit"),
    ((3.0, 0.0, 0.0, 0.0), "not unit"), ((1.0, 0.0, 0.0), "bad quaternion")])
def test_bad_quaternions_denied(omni, q, why):
    r = omni.c.set_attitude_target(q, None)
    assert r.result == MavResult.DENIED and why in r.reason
    assert omni.step().q_ned_frd == pytest.approx((1.0, 0.0, 0.0, 0.0), abs=1e-9)


def test_attitude_target_denied_outside_guided_and_with_bad_extras(omni):
    c = omni.c
    q = euler_to_quat(0.3, 0.0, 0.0)
    assert c.set_attitude_target(q, None, body_rates_frd_rad_s=(NAN, 0, 0)).result == 2
    assert c.set_attitude_target(q, None, body_rates_frd_rad_s=(99.0, 0, 0)).result == 2
    assert c.set_attitude_target(q, None, thrust_body=(0.0, 0.0, -1.5)).result == 2
    assert c.set_mode(CopterMode.LOITER).result == 0
    r = c.set_attitude_target(q, None)
    assert r.result == MavResult.DENIED and "not in GUIDED" in r.reason
    assert c._pose_att is None


def test_attitude_target_denied_on_the_ground():
    k = Kinematic("biotetra")
    k.c.set_mode(CopterMode.GUIDED)
    k.c.arm()
    r = k.c.set_attitude_target((1.0, 0.0, 0.0, 0.0), None)
    assert r.result == MavResult.DENIED and "not flying" in r.reason


def test_mode_change_drops_the_attitude_target_without_a_step(omni):
    k = omni
    q = euler_to_quat(0.0, math.radians(50), 0.0)
    k.c.set_attitude_target(q, None)
    k.step()
    k.c.set_mode(CopterMode.LOITER)
    sp = k.step()
    assert qdist(sp.q_ned_frd, q) <= ATT_SLEW_RAD_S * DT * 1.01
    sp = k.step(int(1.5 / DT))
    assert qdist(sp.q_ned_frd, (1.0, 0.0, 0.0, 0.0)) < 1e-9


@pytest.mark.parametrize("mode", [CopterMode.LOITER, CopterMode.RTL, CopterMode.LAND,
                                  CopterMode.BRAKE, CopterMode.GUIDED])
def test_other_modes_fly_level_at_the_mode_heading(omni, mode):
    k = omni
    k.c.set_mode(mode)
    for _ in range(50):
        sp = k.step(5)
        assert sp.q_ned_frd == pytest.approx(euler_to_quat(0.0, 0.0, sp.yaw_rad), abs=1e-12)


def test_idle_and_stabilize_have_an_attitude():
    k = Kinematic("biotetra")
    assert k.sp.kind == SetpointKind.IDLE and k.sp.q_ned_frd == (1.0, 0.0, 0.0, 0.0)
    k.c.arm()                                            # STABILIZE
    k.c.manual_control(0.5, 0.0, 0.5, 0.0)
    sp = k.step()
    if sp.kind != SetpointKind.IDLE:
        assert sp.q_ned_frd == pytest.approx(euler_to_quat(sp.roll_rad, sp.pitch_rad,
                                                           sp.yaw_rad), abs=1e-12)


def test_os4_keeps_arducopter_attitude_targets(os4):
    k = os4
    assert k.step().q_ned_frd is None
    q = euler_to_quat(math.radians(10), 0.0, 0.0)
    assert k.c.set_attitude_target(q, 0.5).result == 0
    sp = k.step()
    assert sp.kind == SetpointKind.ATTITUDE_ALT and sp.roll_rad == pytest.approx(math.radians(10))
    assert sp.q_ned_frd is None and sp.force_frd_n is None
    # a position+velocity sample replaces it (today's rule: the last stream wins)
    k.c.set_guided_target((0.0, 0.0, -5.0), (0.0, 0.0, 0.0), None, None, None)
    assert k.step().kind == SetpointKind.POSITION


# -- missions: DO_MOUNT_CONTROL = body attitude --------------------------------------------------
def _plan(k, spec):
    """spec: (command, (n, e, alt) | None, p1, p2, p3, p4)."""
    o = DEFAULT_HOME
    out = [MissionItem(0, 0, 16, 1, 1, 0, 0, 0, 0, int(o.lat_deg * 1e7), int(o.lon_deg * 1e7),
                       o.alt_amsl_m)]
    for i, (cmd, pos, p1, p2, p3, p4) in enumerate(spec, 1):
        if pos is None:
            out.append(MissionItem(i, FRAME_MISSION, cmd, 0, 1, p1, p2, p3, p4, 0, 0, 2.0))
        else:
            lat, lon, _ = ned_to_geodetic(o, pos[0], pos[1], 0.0)
            out.append(MissionItem(i, FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, p1, p2, p3, p4,
                                   int(round(lat * 1e7)), int(round(lon * 1e7)), pos[2]))
    k.missions.replace(0, out)


def test_mission_attitude_applies_from_its_item_until_changed(omni):
    k = omni
    _plan(k, [(16, (0.0, 0.0, 5.0), 1.0, 0, 0, NAN),                    # 1 hold 1 s
              (mx.DO_MOUNT_CONTROL, None, 30.0, -20.0, 90.0, 0),          # 2 pitch, roll, yaw
              (16, (0.0, 10.0, 5.0), 2.0, 0, 0, NAN),                     # 3
              (mx.DO_MOUNT_CONTROL, None, 0.0, 15.0, NAN, 0),             # 4 roll only
              (16, (10.0, 10.0, 5.0), 2.0, 0, 0, NAN),                    # 5 faces north
              (21, None, 0, 0, 0, NAN)])                                  # 6 land: level
    assert k.c.mission_start(0, 0).result == 0
    seen, prev = [], None
    for _ in range(int(40.0 / DT)):
        sp = k.step()
        e = quat_to_euler(sp.q_ned_frd)
        if prev is not None:            # roll/pitch rate-limited (yaw: the mission's heading)
            assert math.hypot(e[0] - prev[0], e[1] - prev[1]) <= ATT_SLEW_RAD_S * DT * 1.001
        prev = e
        seen.append((k.c.mission.seq, quat_to_euler(sp.q_ned_frd), sp))
        if k.c.mission.seq == 6:
            break
    at3 = [e for s, e, _ in seen if s == 3]
    r, p, y = at3[-1]
    assert (math.degrees(r), math.degrees(p), math.degrees(y)) == pytest.approx((-20, 30, 90),
                                                                                   abs=1e-6)
    at5 = [(e, sp) for s, e, sp in seen if s == 5]
    (r, p, y), sp = at5[-1]
    assert (math.degrees(r), math.degrees(p)) == pytest.approx((15, 0), abs=1e-6)
    assert y == pytest.approx(0.0, abs=1e-6)                  # NaN yaw: faces the waypoint
    at1 = [e for s, e, _ in seen if s == 1]
    assert at1[-1][:2] == pytest.approx((0.0, 0.0), abs=1e-12)


def test_mission_attitude_is_level_on_the_landing_leg(omni):
    k = omni
    _plan(k, [(mx.DO_MOUNT_CONTROL, None, 0.0, 25.0, NAN, 0),
              (16, (0.0, 0.0, 5.0), 2.0, 0, 0, NAN),
              (21, None, 0, 0, 0, NAN)])
    k.c.mission_start(0, 0)
    k.step(int(1.0 / DT))
    r, p, _ = quat_to_euler(k.sp.q_ned_frd)
    assert math.degrees(r) == pytest.approx(25.0, abs=1e-6) and k.c.mission.seq == 2
    k.step(int(2.5 / DT))
    assert k.c.mission.seq == 3
    r, p, _ = quat_to_euler(k.sp.q_ned_frd)
    assert abs(r) < 1e-9 and abs(p) < 1e-9


def test_mission_runner_attitude_state():
    r = mx.MissionRunner()
    items = [MissionItem(0, 0, 16, 0, 1, 0, 0, 0, 0, 0, 0, 0.0),
             MissionItem(1, FRAME_MISSION, mx.DO_MOUNT_CONTROL, 0, 1, 10.0, NAN, -45.0, 0, 0, 0,
                         NAN),
             MissionItem(2, FRAME_MISSION, mx.CONDITION_YAW, 0, 1, 90.0, 0, 1, 0, 0, 0, 0.0),
             MissionItem(3, FRAME_MISSION, mx.NAV_DELAY, 0, 1, 1.0, 0, 0, 0, 0, 0, 0.0)]
    r.load(items)
    r.start()
    r.begin_leg(0.0, DEFAULT_HOME, (0, 0, 0), (0, 0, -5), 2.0)
    assert r.leg.seq == 3
    assert r.attitude == pytest.approx((0.0, math.radians(10.0), None))   # yaw replaced
    r.start()
    assert r.attitude is None


# -- motor failures ---------------------------------------------------------------------------------
def test_motor_failure_recorded_forwarded_and_reported(omni):
    k = omni
    c = k.c
    assert "MOTOR_OUTPUTS" in c.status().sensors.healthy
    assert c.inject_fault({"motor": {"instance": 2, "mode": "off"}}).result == 0
    assert c.actuator_failures == frozenset({1})
    assert k.sent[-1] == {"fault": {"motor": {"instance": 2, "mode": "off"}}}
    assert any(sev <= 2 and "motor 2 off" in m for sev, m in c.messages)
    assert "MOTOR_OUTPUTS" not in c.status().sensors.healthy
    assert "MOTOR_OUTPUTS" in c.status().sensors.present
    c.inject_fault({"motor": {"instance": 4, "mode": "off"}})
    assert c.actuator_failures == frozenset({1, 3})
    c.inject_fault({"motor": {"instance": 2, "mode": "ok"}})
    assert c.actuator_failures == frozenset({3})
    c.inject_fault({"motor": {"instance": 0, "mode": "ok"}})
    assert c.actuator_failures == frozenset()
    assert "MOTOR_OUTPUTS" in c.status().sensors.healthy
    c.inject_fault({"motor": {"instance": 0, "mode": "off"}})
    assert c.actuator_failures == frozenset(range(4))


@pytest.mark.parametrize("spec", [{"motor": {"instance": 5, "mode": "off"}},
                                  {"motor": {"instance": -1, "mode": "off"}},
                                  {"motor": {"instance": 1.5, "mode": "off"}},
                                  {"motor": {"instance": True, "mode": "off"}},
                                  {"motor": {"instance": 1, "mode": "stuck"}}])
def test_bad_motor_failures_denied(omni, spec):
    n = len(omni.sent)
    r = omni.c.inject_fault(spec)
    assert r.result == MavResult.DENIED and r.reason
    assert omni.c.actuator_failures == frozenset() and len(omni.sent) == n


def test_motor_failure_without_physics_link_changes_nothing(omni):
    omni.c.physics_control = None
    r = omni.c.inject_fault({"motor": {"instance": 1, "mode": "off"}})
    assert r.result == MavResult.FAILED and omni.c.actuator_failures == frozenset()


def test_streamed_attitude_is_propagated_with_its_rates():
    """An attitude sample with body rates is turned on to the current time (no latency lag)."""
    import math as _m
    from autopilot.commander.full_pose import propagate
    q = propagate((1.0, 0.0, 0.0, 0.0), (0.0, 0.8, 0.0), 0.5)
    assert _m.isclose(q[0], _m.cos(0.2), abs_tol=1e-12) and _m.isclose(q[2], _m.sin(0.2),
                                                                      abs_tol=1e-12)
    # body rates compose on the right: about the already-turned body axis
    q0 = (_m.cos(0.25), 0.0, 0.0, _m.sin(0.25))           # yawed 0.5 rad
    q1 = propagate(q0, (0.0, 0.4, 0.0), 1.0)
    from sitl.geometry import quat_mul
    expect = quat_mul(q0, (_m.cos(0.2), 0.0, _m.sin(0.2), 0.0))
    assert all(_m.isclose(a, b, abs_tol=1e-12) for a, b in zip(q1, expect))
    assert propagate(q0, None, 0.3) == q0 and propagate(q0, (0.0, 1.0, 0.0), 2.0) == q0
