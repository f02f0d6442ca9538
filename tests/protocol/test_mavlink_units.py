"""Socket-free checks: builders, scheduling, chunking, and the cost of an idle service() call."""
from __future__ import annotations

import math
import time

from pymavlink import mavutil

from autopilot.mavlink import telemetry as T
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.gcs import GcsService
from autopilot.mavlink.streams import LinkStreams
from autopilot.params.store import ParamMeta, ParamStore, load_schema
from gcs_harness import SYSID, Harness, connect
from fake_vehicle import FakeVehicle
from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME

IDENT = T.Identity(SYSID, 2)


def test_builders_scale_and_pack():
    v = FakeVehicle()
    v.pos = (100.0, -50.0, -20.0)
    v.yaw = math.radians(270)
    st = v.status()
    enc = M.MAVLink(None, 1, 1)
    for mid, build in T.BUILDERS.items():
        msg = build(st, IDENT)
        assert msg is not None, mid
        msg.pack(enc)                                   # every builder packs cleanly
    gp = T.global_position_int(st, IDENT)
    assert gp.lat > DEFAULT_HOME.lat_deg * 1e7 and gp.lon < DEFAULT_HOME.lon_deg * 1e7
    assert gp.relative_alt == 20000 and gp.alt == int(round((DEFAULT_HOME.alt_amsl_m + 20) * 1000))
    assert (gp.vx, gp.vy, gp.vz) == (100, -200, 50) and gp.hdg == 27000
    att = T.attitude(st, IDENT)
    assert abs(att.yaw + math.pi / 2) < 1e-9 and abs(att.roll) < 1e-12
    ss = T.sys_status(st, IDENT)
    for bit in (M.MAV_SYS_STATUS_SENSOR_3D_GYRO, M.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                M.MAV_SYS_STATUS_SENSOR_3D_MAG, M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
                M.MAV_SYS_STATUS_SENSOR_GPS, M.MAV_SYS_STATUS_PREARM_CHECK,
                M.MAV_SYS_STATUS_SENSOR_BATTERY, M.MAV_SYS_STATUS_AHRS):
        assert ss.onboard_control_sensors_present & bit and ss.onboard_control_sensors_health & bit
    assert ss.voltage_battery == 16200 and ss.current_battery == 1250
    v.prearm_failures = ("x",)
    ss = T.sys_status(v.status(), IDENT)
    assert ss.onboard_control_sensors_enabled & M.MAV_SYS_STATUS_PREARM_CHECK
    assert not ss.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK
    ss, sm = T.simstate(st, IDENT), T.sim_state(st, IDENT)     # the simulator's truth
    assert abs(ss.yaw + math.pi / 2) < 1e-6 and ss.zacc == -9.8 and ss.xgyro == 0.01
    assert ss.lat == gp.lat and ss.lng == gp.lon and (sm.lat_int, sm.lon_int) == (gp.lat, gp.lon)
    assert abs(sm.lat - gp.lat * 1e-7) < 1e-6 and abs(sm.alt - gp.alt / 1000.0) < 1e-3
    assert (sm.vn, sm.ve, sm.vd) == (2.0, -2.0, 0.5)
    assert abs(sm.q1 - math.cos(3 * math.pi / 4)) < 1e-6
    aoa = T.aoa_ssa(st, IDENT)                          # the airspeed stage's angles [deg]
    assert abs(aoa.AOA - math.degrees(math.atan2(1.0, 10.0))) < 1e-4 and aoa.SSA == 0.0
    v.home = None
    assert T.home_position(v.status(), IDENT) is None


def test_builders_survive_absurd_status():
    v = FakeVehicle()
    v.pos = (1e12, float("nan"), float("inf"))
    st = v.status()
    enc = M.MAVLink(None, 1, 1)
    for build in T.BUILDERS.values():
        msg = build(st, IDENT)
        if msg is not None:
            msg.pack(enc)


def test_statustext_chunking():
    short = T.statustext_chunks(4, "PreArm: ok", 7)
    assert len(short) == 1 and short[0].id == 0
    long_text = "x" * 120
    parts = T.statustext_chunks(4, long_text, 7)
    assert [p.chunk_seq for p in parts] == [0, 1, 2] and {p.id for p in parts} == {7}
    assert "".join(p.text for p in parts) == long_text
    exact = T.statustext_chunks(4, "y" * 100, 8)
    assert len(exact) == 3 and exact[-1].text == ""


def test_streams_in_sim_time_heartbeat_in_wall_time():
    s = LinkStreams()
    sent = {}
    t = 0.0
    for _ in range(10_000):                              # 10 simulated seconds at 1 kHz
        for mid in s.due(t):
            sent[mid] = sent.get(mid, 0) + 1
        t += 0.001
    assert 99 <= sent[M.MAVLINK_MSG_ID_ATTITUDE] <= 101
    assert 9 <= sent[M.MAVLINK_MSG_ID_SYS_STATUS] <= 11
    assert 4 <= sent[M.MAVLINK_MSG_ID_HOME_POSITION] <= 6
    assert s.heartbeat_due(100.0) and not s.heartbeat_due(100.5) and s.heartbeat_due(101.0)
    s.force_heartbeat()
    assert s.heartbeat_due(101.1)


def test_heartbeat_follows_wall_clock_not_sim(tmp_path):
    wall = [1000.0]
    v = FakeVehicle(clock=lambda: 0.0)                   # sim time frozen (paused sim)
    gcs = GcsService(["udpout:127.0.0.1:9"], SYSID, load_airframe("os4"),
                     ParamStore(load_schema()), v, wall_clock=lambda: wall[0])
    try:
        st = v.status()
        n0 = gcs.links[0].tx_msgs
        gcs.service(st)
        for _ in range(50):
            wall[0] += 0.1
            gcs.service(st)
        hb_sent = gcs.links[0].tx_msgs - n0
        # 1 Hz heartbeat over 5 s wall + one-off first sends of due streams at t=0
        assert 5 <= hb_sent <= 6 + len(gcs.links[0].streams.intervals)
    finally:
        gcs.close()


def _idle_cost_us(gcs, status, n=20000) -> float:
    gcs.service(status)
    t0 = time.perf_counter()
    for _ in range(n):
        gcs.service(status)
    return (time.perf_counter() - t0) / n * 1e6


def test_idle_service_cost():
    v = FakeVehicle(clock=lambda: 5.0)
    gcs = GcsService(["udpin:127.0.0.1:0", "udpout:127.0.0.1:9"], SYSID, load_airframe("os4"),
                     ParamStore(load_schema()), v)
    c = connect(gcs.links[0].local_address()[1])
    try:
        c.mav.heartbeat_send(6, 8, 0, 0, 0)              # the udpin link has a peer
        time.sleep(0.05)
        st = v.status()
        cost = min(_idle_cost_us(gcs, st) for _ in range(3))
        print(f"idle service(): {cost:.1f} us (2 links)")
        assert gcs.links[0].has_peer
        assert cost < 40.0, cost
    finally:
        c.close()
        gcs.close()


def _big_store(n: int) -> ParamStore:
    metas = {}
    for i in range(n):
        name = f"TEST_P{i:05d}"
        t = "float" if i % 2 else "int32"
        metas[name] = ParamMeta(name, t, float(i), -1e6, 1e6, "", "")
    return ParamStore(metas)


def test_param_download_rate_large_store(tmp_path):
    n = 2000
    h = Harness(["udpin:127.0.0.1:0"], tmp_path, params=_big_store(n))
    c = connect(h.port())
    try:
        c.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert c.wait_heartbeat(timeout=3)
        t0 = time.monotonic()
        c.mav.param_request_list_send(SYSID, 1)
        got, counts = set(), set()
        while time.monotonic() - t0 < 10 and len(got) < n:
            m = c.recv_match(type="PARAM_VALUE", blocking=True, timeout=1.0)
            if m is not None:
                got.add(m.param_index)
                counts.add(m.param_count)
        dt = time.monotonic() - t0
        print(f"param download: {n} params in {dt:.2f} s = {n / dt:.0f}/s")
        assert got == set(range(n)) and counts == {n}
        assert n / dt > 2000
    finally:
        c.close()
        h.stop()


def test_mavlink2_env_set():
    assert mavutil.mavlink.WIRE_PROTOCOL_VERSION == "2.0"


def test_battery_status_reports_current_charge_energy_and_remaining():
    """BATTERY_STATUS and SYS_STATUS carry the battery in MAVLink's units: cA, mAh, hJ, %, mV."""
    import dataclasses
    st = dataclasses.replace(FakeVehicle().status(), battery_voltage_v=15.3, battery_current_a=24.37,
                             battery_consumed_mah=1234.4, battery_energy_j=68_123.0,
                             battery_remaining_pct=75)
    b = T.battery_status(st, IDENT)
    assert (b.voltages[0], b.current_battery, b.current_consumed) == (15300, 2437, 1234)
    assert b.energy_consumed == 681 and b.battery_remaining == 75
    ss = T.sys_status(st, IDENT)
    assert (ss.voltage_battery, ss.current_battery, ss.battery_remaining) == (15300, 2437, 75)
    b.pack(M.MAVLink(None, 1, 1))
