"""sitl.testing: instance allocation skips busy physics ports; a SitlProcess's command line."""
from __future__ import annotations

import socket

import sitl.testing as st
from sitl.jsonlink import physics_port


def test_next_instance_skips_a_busy_physics_port(monkeypatch):
    start = st.next_instance()                 # a free one; the next candidate is start + 1
    monkeypatch.setattr(st, "_next", start)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", physics_port(start)))
        got = st.next_instance()
    assert got != start and st.FIRST_INSTANCE <= got <= st.LAST_INSTANCE
    assert st.udp_port_free(physics_port(got))


def test_next_instance_wraps_round_the_range(monkeypatch):
    monkeypatch.setattr(st, "_next", st.LAST_INSTANCE)
    a, b = st.next_instance(), st.next_instance()
    assert a != b and all(st.FIRST_INSTANCE <= n <= st.LAST_INSTANCE for n in (a, b))


def test_free_udp_ports_differ():
    ports = {st.free_udp_port() for _ in range(5)}
    assert len(ports) >= 4 and all(st.udp_port_free(p) for p in ports)
