"""simbridge UDP lockstep server and command line (sitl.jsonlink contract)."""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import pytest

from sitl.airframe import load_airframe
from sitl.jsonlink import MAGIC_16, MAGIC_32, MAGIC_FLOAT16, decode_state, pack_servo
from simbridge.link.server import PhysicsServer
from simbridge.simulator import Simulator
from tests.unit.simbridge_link_fixtures import client, exchange, server  # noqa: F401

PWM = [1100.0, 1100.0, 1100.0, 1100.0]




def test_reply_keys_and_frame_rules(server, client):
    addr = server.address
    r1 = exchange(client, addr, pack_servo(250, 1, PWM))
    s1 = decode_state(r1)
    assert r1.startswith(b"\n") and r1.endswith(b"\n") and b": " not in r1
    for key in ("timestamp", "imu", "position", "velocity", "quaternion", "frame_count",
                "battery", "rpm", "on_ground", "wind", "sensors"):
        assert key in s1
    assert s1["frame_count"] == 1 and s1["timestamp"] == pytest.approx(0.004)

    dup = exchange(client, addr, pack_servo(250, 1, PWM))      # duplicate: cached, no step
    assert dup == r1
    s2 = decode_state(exchange(client, addr, pack_servo(250, 2, PWM)))
    assert s2["frame_count"] == 2 and s2["timestamp"] == pytest.approx(0.008)
    s5 = decode_state(exchange(client, addr, pack_servo(250, 5, PWM)))   # a gap is fine
    assert s5["frame_count"] == 5 and s5["timestamp"] == pytest.approx(0.012)

    assert exchange(client, addr, pack_servo(250, 3, PWM), timeout=0.2) is None  # old: refused
    assert server.stats["refused"] == 1 and server.stats["duplicates"] == 1

    for junk in (b"", b"xx", b"\x00" * 40, pack_servo(250, 6, PWM)[:-1]):
        assert exchange(client, addr, junk, timeout=0.1) is None
    assert server.stats["malformed"] == 4
    s6 = decode_state(exchange(client, addr, pack_servo(250, 6, PWM)))   # still answering
    assert s6["frame_count"] == 6 and s6["timestamp"] == pytest.approx(0.016)

    s0 = decode_state(exchange(client, addr, pack_servo(250, 0, PWM)))   # autopilot restart
    assert s0["frame_count"] == 0 and s0["timestamp"] == pytest.approx(0.020)
    assert server.stats["restarts"] == 1
    s1b = decode_state(exchange(client, addr, pack_servo(250, 1, PWM)))
    assert s1b["timestamp"] == pytest.approx(0.024)


def test_all_three_packet_variants(server, client):
    addr = server.address
    for fc, magic in enumerate((MAGIC_16, MAGIC_32, MAGIC_FLOAT16), start=1):
        s = decode_state(exchange(client, addr, pack_servo(400, fc, PWM, magic=magic)))
        assert s["frame_count"] == fc
        assert s["timestamp"] == pytest.approx(fc / 400)
        assert s["rpm"][0] > 0


def test_restart_after_silence_accepts_lower_count(client):
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0,
                        restart_silence_s=0.05, logger=lambda m: None)
    try:
        assert srv.handle(pack_servo(250, 10, PWM)) is not None
        assert srv.handle(pack_servo(250, 5, PWM)) is None         # too soon: refused
        time.sleep(0.1)
        assert decode_state(srv.handle(pack_servo(250, 5, PWM)))["frame_count"] == 5
        assert srv.stats == {"stepped": 2, "duplicates": 0, "refused": 1, "malformed": 0,
                             "restarts": 1, "foreign": 0}
    finally:
        srv.close()


def test_a_second_sender_is_ignored_and_named(client):
    """Another program sending servo packets to the port (a second sitl's autopilot) does not
    step the physics nor pass for an autopilot restart; simbridge says so once, with its address;
    frame 0 from the served peer is still a restart."""
    said = []
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0, logger=said.append)
    ours, other = ("127.0.0.1", 40001), ("127.0.0.1", 40002)
    try:
        for fc in range(1, 50):
            assert srv.handle(pack_servo(250, fc, PWM), ours) is not None
        for fc in range(0, 20):                                    # the intruder, from frame 0
            assert srv.handle(pack_servo(250, fc, PWM), other) is None
        assert srv.stats["foreign"] == 20 and srv.stats["restarts"] == 0
        assert srv.stats["stepped"] == 49 and srv.peer == ours
        texts = [m for m in said if "ignoring" in m]
        assert texts == ["ignoring servo packets from 127.0.0.1:40002: serving the autopilot at "
                         "127.0.0.1:40001 (1 ignored so far; another autopilot or a second sitl "
                         "sending to this port? give it its own --instance)"]
        assert decode_state(srv.handle(pack_servo(250, 50, PWM), ours))["frame_count"] == 50
        assert decode_state(srv.handle(pack_servo(250, 0, PWM), ours))["frame_count"] == 0
        assert srv.stats["restarts"] == 1 and srv.stats["stepped"] == 51
        assert not any("restart" in m for m in said[:-1])
    finally:
        srv.close()


def test_a_new_socket_after_the_peer_went_silent_is_the_restarted_autopilot(client):
    """A reboot re-executes the autopilot: its frame 0 comes from a new port once the old one
    has been silent for restart_silence_s; it becomes the peer."""
    said = []
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0,
                        restart_silence_s=0.05, logger=said.append)
    old, new = ("127.0.0.1", 40001), ("127.0.0.1", 40003)
    try:
        for fc in range(1, 10):
            srv.handle(pack_servo(250, fc, PWM), old)
        assert srv.handle(pack_servo(250, 0, PWM), new) is None    # the old one just spoke
        time.sleep(0.1)
        assert decode_state(srv.handle(pack_servo(250, 0, PWM), new))["frame_count"] == 0
        assert srv.peer == new and srv.stats["restarts"] == 1
        assert any(m.startswith("autopilot now at 127.0.0.1:40003") for m in said)
        assert srv.handle(pack_servo(250, 10, PWM), old) is None
    finally:
        srv.close()


def _start_cli(*args):
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "simbridge", *args], stderr=subprocess.PIPE,
                         stdout=subprocess.DEVNULL, text=True, env=env)
    line = p.stderr.readline()
    return p, line


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_cli_ready_line_serves_and_exits_on_signal(sig, client):
    p, line = _start_cli("--port", "0", "--seed", "3", "--wind", "1,0,0")
    try:
        m = re.fullmatch(r"simbridge: os4 listening on udp 127\.0\.0\.1:(\d+)\n", line)
        assert m, line
        s = decode_state(exchange(client, ("127.0.0.1", int(m.group(1))), pack_servo(250, 1, PWM)))
        assert s["frame_count"] == 1 and s["wind"] == [1.0, 0.0, 0.0]
        t0 = time.monotonic()
        p.send_signal(sig)
        assert p.wait(5) == 0
        assert time.monotonic() - t0 < 1.0
    finally:
        p.kill()
        p.wait()
        p.stderr.close()


@pytest.mark.parametrize("args, word", [(["--airframe", "nope"], "unknown airframe"),
                                        (["--home", "1,2"], "home"),
                                        (["--wind", "a,b,c"], "wind"),
                                        (["--physics-rate", "0"], "physics-rate")])
def test_cli_bad_args_exit_nonzero_with_one_line(args, word):
    r = subprocess.run([sys.executable, "-m", "simbridge", *args], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode != 0
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and word in lines[0], r.stderr


def test_a_bad_host_names_the_url():
    """Issue #17 item 7: the autopilot's error names the URL at fault."""
    from autopilot.mavlink.links import LinkOpenError, open_link
    with pytest.raises(LinkOpenError, match=r"MAVLink link udpin:999\.1\.1\.1:14550: unknown "
                                            r"host '999\.1\.1\.1'"):
        open_link("udpin:999.1.1.1:14550", 1)
    with pytest.raises(LinkOpenError, match=r"MAVLink link udpout:no\.such\.host\.invalid:14550"):
        open_link("udpout:no.such.host.invalid:14550", 1)
