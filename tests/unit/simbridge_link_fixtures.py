"""Fixtures shared by the simbridge link tests: a PhysicsServer in a thread and a UDP client."""
import socket
import threading

import pytest

from sitl.airframe import load_airframe
from simbridge.link.server import PhysicsServer
from simbridge.simulator import Simulator


@pytest.fixture()
def server():
    srv = PhysicsServer(Simulator(load_airframe("os4")), "127.0.0.1", 0, logger=lambda m: None)
    th = threading.Thread(target=srv.serve_forever, kwargs={"poll_timeout_s": 0.05}, daemon=True)
    th.start()
    yield srv
    srv.stop()
    th.join(2.0)
    srv.close()
    assert not th.is_alive()


@pytest.fixture()
def client():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.settimeout(1.0)
    yield s
    s.close()


def exchange(client, addr, data, timeout=1.0):
    client.settimeout(timeout)
    client.sendto(data, addr)
    try:
        return client.recv(65536)
    except socket.timeout:
        return None
