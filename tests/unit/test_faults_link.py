"""Fault control datagrams on simbridge's lockstep port, PhysicsLink.send_control, `--fault`."""
from __future__ import annotations

import os
import re
import subprocess
import sys

import orjson
import pytest

from autopilot.app.physics_link import PhysicsLink
from sitl.airframe import load_airframe
from sitl.jsonlink import decode_state, pack_servo
from simbridge.cli import parse_args
from simbridge.link.server import PhysicsServer
from simbridge.simulator import Simulator
from tests.unit.simbridge_link_fixtures import client, exchange, server  # noqa: F401

PWM = [1100.0] * 4




def control(client, addr, obj, timeout=1.0):
    raw = exchange(client, addr, orjson.dumps(obj), timeout)
    return None if raw is None else decode_state(raw)


def test_control_interleaved_with_frames(server, client):
    addr = server.address
    s1 = decode_state(exchange(client, addr, pack_servo(250, 1, PWM)))
    assert s1["frame_count"] == 1 and s1["timestamp"] == pytest.approx(0.004)
    ack = control(client, addr, {"fault": {"gps": {"mode": "lost"}}})
    assert "frame_count" not in ack and ack["fault_ack"]["gps"]["mode"] == "lost"
    assert ack["fault_ack"]["active"] == ["gps"]
    assert ack["fault_ack"]["time_s"] == pytest.approx(0.004)          # clock not advanced
    assert server.sim.time_s == pytest.approx(0.004)
    assert server.stats["stepped"] == 1 and server.last_frame == 1
    # the duplicate of frame 1 still gets the cached reply, frame 2 is the next step
    assert decode_state(exchange(client, addr, pack_servo(250, 1, PWM))) == s1
    s2 = decode_state(exchange(client, addr, pack_servo(250, 2, PWM)))
    assert s2["frame_count"] == 2 and s2["timestamp"] == pytest.approx(0.008)
    for fc in range(3, 300):                                        # > 1 s: GPS would be due
        s = decode_state(exchange(client, addr, pack_servo(250, fc, PWM)))
        assert s["frame_count"] == fc and "gps" not in s["sensors"]
    q = control(client, addr, {"fault": {}})                        # a query changes nothing
    assert q["fault_ack"]["active"] == ["gps"]
    control(client, addr, {"fault": {"clear": True}})
    got = [decode_state(exchange(client, addr, pack_servo(250, fc, PWM))) for fc in range(300, 400)]
    assert any("gps" in s["sensors"] for s in got)
    assert server.stats == {"stepped": 399, "duplicates": 1, "refused": 0, "malformed": 0,
                            "restarts": 0, "foreign": 0}
    assert server.control_stats == {"applied": 3, "rejected": 0, "malformed": 0}


def test_malformed_and_rejected_control_is_ignored(server, client):
    addr = server.address
    s1 = decode_state(exchange(client, addr, pack_servo(250, 1, PWM)))
    for junk in (b"{", b"{not json}", b'{"fault": ', b"[1, 2]", b'{"gps": {"mode": "lost"}}',
                 b"{\xff\xfe}", b'{"fault": 1' + b"]" * 5000):
        assert exchange(client, addr, junk, timeout=0.1) is None
    assert server.control_stats["malformed"] == 6           # "[1, 2]" is not a control datagram
    assert server.stats["malformed"] == 1                    # ... but a malformed servo packet
    bad = control(client, addr, {"fault": {"gps": {"mode": "exploded"}}})
    assert "gps.mode" in bad["error"] and bad["fault_ack"]["active"] == []
    bad = control(client, addr, {"fault": [1]})
    assert "object" in bad["error"]
    assert server.control_stats == {"applied": 0, "rejected": 2, "malformed": 6}
    assert server.sim.faults.active() == []
    # frame state untouched: 1 is still a duplicate, 2 steps by exactly one frame
    assert decode_state(exchange(client, addr, pack_servo(250, 1, PWM))) == s1
    s2 = decode_state(exchange(client, addr, pack_servo(250, 2, PWM)))
    assert s2["frame_count"] == 2 and s2["timestamp"] == pytest.approx(0.008)
    assert server.stats["malformed"] == 1 and server.stats["stepped"] == 2


def test_handle_control_directly_never_steps():
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0, logger=lambda m: None)
    try:
        srv.handle(pack_servo(250, 5, PWM))
        cached, t = srv.cached, srv.sim.time_s
        for _ in range(50):
            srv.handle(b'{"fault": {"baro": {"drift_m_per_s": 1.0}}}')
        assert srv.sim.time_s == t and srv.cached is cached and srv.last_frame == 5
        assert srv.sim.faults.baro.since_s == pytest.approx(t)
    finally:
        srv.close()


def test_physics_link_send_control_ack_is_skipped(server):
    host, port = server.address
    link = PhysicsLink(host, port, 250)
    try:
        s0 = link.exchange(PWM, give_up_s=2.0)
        assert s0["frame_count"] == 0
        link.send_control({"fault": {"mag": {"disturbance_gauss": [0.3, 0.0, 0.0]}}})
        link.send_control({"fault": {"gps": {"mode": "nope"}}})      # rejected: ack with error
        for k in range(1, 60):
            s = link.exchange(PWM, give_up_s=2.0)
            assert s["frame_count"] == k and "fault_ack" not in s
        assert link.last_fault_ack is not None
        assert link.last_fault_ack["fault_ack"]["active"] == ["mag"]
        assert "gps.mode" in link.last_fault_ack["error"]
        assert link.control_sent == 2 and link.refused == 0
        assert server.sim.faults.mag.disturbance_gauss == (0.3, 0.0, 0.0)
        with pytest.raises(TypeError):
            link.send_control(["fault"])
    finally:
        link.close()


def test_fault_ack_only_datagram_is_not_a_state(server):
    """An ack arriving while exchange() waits is skipped; the state for the frame is returned."""
    host, port = server.address
    link = PhysicsLink(host, port, 250)
    try:
        link.exchange(PWM, give_up_s=2.0)
        link.sock.sendto(b'\n{"fault_ack": {}}\n', link.sock.getsockname())   # stray ack
        s = link.exchange(PWM, give_up_s=2.0)
        assert s["frame_count"] == 1 and link.last_fault_ack == {"fault_ack": {}}
    finally:
        link.close()


# -- command line ---------------------------------------------------------------------------------
def test_cli_fault_option_parses_in_order():
    a = parse_args(["--fault", "gps.mode=lost@30", "--fault", "gps.mode=ok@50",
                    "--fault", "mag.disturbance_gauss=0.3,0,0@10", "--fault", "clear@60"])
    assert a.fault == [(30.0, {"gps": {"mode": "lost"}}), (50.0, {"gps": {"mode": "ok"}}),
                       (10.0, {"mag": {"disturbance_gauss": [0.3, 0.0, 0.0]}}),
                       (60.0, {"clear": True})]
    assert parse_args([]).fault == []


@pytest.mark.parametrize("spec, word", [("gps.mode=lost", "@TIME"), ("gps.mode=gone@3", "gps.mode"),
                                        ("imu.gyro_bias_step_rad_s=1,2@3", "3 numbers"),
                                        ("wind.x=1@2", "unknown fault key"),
                                        ("gps.mode=lost@-4", ">= 0")])
def test_cli_bad_fault_exits_2_with_one_line(spec, word):
    r = subprocess.run([sys.executable, "-m", "simbridge", "--fault", spec], capture_output=True,
                       text=True, timeout=30)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("simbridge: error:") and word in lines[0], r.stderr


def test_cli_scripted_fault_runs(client):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "simbridge", "--port", "0",
                          "--fault", "gps.mode=lost@0", "--fault", "gps.mode=ok@0.5"],
                         stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=env)
    try:
        m = re.fullmatch(r"simbridge: os4 listening on udp 127\.0\.0\.1:(\d+)\n", p.stderr.readline())
        assert m
        addr = ("127.0.0.1", int(m.group(1)))
        got = [decode_state(exchange(client, addr, pack_servo(250, fc, PWM)))
               for fc in range(1, 250)]
        assert not any("gps" in s["sensors"] for s in got if s["timestamp"] < 0.5)
        assert any("gps" in s["sensors"] for s in got if s["timestamp"] >= 0.5)
        st = control(client, addr, {"fault": {}})["fault_ack"]
        assert st["applied"] == 3 and st["scheduled"] == 0      # 2 scheduled + this query and st["active"] == []
    finally:
        p.terminate()
        p.wait(5)
        p.stderr.close()
