"""`sitl --count`'s rules (issue #14 item 1), without processes: homes along the offset line,
each vehicle's links, the instance block chosen, and the slot block a test claims."""
import math
import socket

import pytest

from sitl import launcher as L
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.jsonlink import physics_port
from sitl.slots import claim_instances


@pytest.mark.parametrize("bearing,dist", [(90.0, 5.0), (0.0, 12.0), (225.0, 3.0)])
def test_vehicle_k_starts_k_dist_along_the_bearing(bearing, dist):
    line = L.parse_offset_line(f"{bearing},{dist}")
    for k in range(4):
        h = L.vehicle_home(DEFAULT_HOME, k, line)
        n, e, d = geodetic_to_ned(DEFAULT_HOME, h.lat_deg, h.lon_deg, h.alt_amsl_m)
        b = math.radians(bearing)
        assert n == pytest.approx(k * dist * math.cos(b), abs=1e-6)
        assert e == pytest.approx(k * dist * math.sin(b), abs=1e-6)
        assert d == 0.0


@pytest.mark.parametrize("text", ["90", "90,5,1", "x,5", "90,-1", "90,nan", "90,5000"])
def test_bad_offset_line(text):
    with pytest.raises(ValueError):
        L.parse_offset_line(text)


def test_shared_udpout_and_listening_ports_ten_apart():
    urls = ["udpout:127.0.0.1:14550", "udpin:0.0.0.0:14560", "tcpin:0.0.0.0:5760"]
    assert L.vehicle_urls(urls, 0) == urls
    assert L.vehicle_urls(urls, 2) == ["udpout:127.0.0.1:14550", "udpin:0.0.0.0:14580",
                                       "tcpin:0.0.0.0:5780"]


def test_instance_block_skips_a_taken_physics_port():
    base = 150
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as hold:
        hold.bind(("127.0.0.1", physics_port(base + 1)))
        with pytest.raises(ValueError, match=f"instance {base + 1}"):
            L._choose_instance(base, count=3)
        # none asked: the first block of 3 from 0 that is free (here, below or above `base`)
        n = L._choose_instance(None, count=3)
        assert not n <= base + 1 <= n + 2


def test_claimed_block_is_consecutive_and_exclusive(tmp_path, monkeypatch):
    monkeypatch.setattr("sitl.slots.SLOT_DIR", tmp_path)
    a = claim_instances(160, 170, 3)
    try:
        assert [s.instance for s in a] == [160, 161, 162]
        b = claim_instances(160, 170, 3)
        try:
            assert [s.instance for s in b] == [163, 164, 165]
        finally:
            for s in b:
                s.release()
    finally:
        for s in a:
            s.release()
