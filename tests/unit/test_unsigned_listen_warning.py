"""Issue #15 item 5: a listening link (udpin, tcpin) reachable from other machines and without a
signing key gets one warning line in the banner; loopback listeners, udpout links and signed
links get none. Each vehicle of `sitl --count` is judged by its own links and state dir."""
from pathlib import Path

import pytest

from autopilot.mavlink.signing import SigningStore
from sitl import launcher as L


@pytest.mark.parametrize("url", ["udpin:0.0.0.0:14560", "tcpin:0.0.0.0:5760"])
def test_every_interface_unsigned_warns(tmp_path, url):
    w = L.unsigned_listen_warning(url, tmp_path)
    assert w is not None and "\n" not in w
    assert w.startswith(f"WARNING: {url} listens on every interface without signing")


@pytest.mark.parametrize("url", ["udpin:127.0.0.1:14560", "tcpin:localhost:5760",
                                 "udpout:0.0.0.0:14550", "udpout:127.0.0.1:14550"])
def test_loopback_or_outgoing_is_quiet(tmp_path, url):
    assert L.unsigned_listen_warning(url, tmp_path) is None


def test_a_stored_key_silences_it_for_that_link_only(tmp_path):
    url, other = "tcpin:0.0.0.0:5760", "udpin:0.0.0.0:14560"
    SigningStore(tmp_path).set(url, bytes(range(32)))
    assert L.unsigned_listen_warning(url, tmp_path) is None
    assert L.unsigned_listen_warning(other, tmp_path) is not None
    assert L.unsigned_listen_warning(url, None) is not None          # no state dir: no key


class _Pair:
    def __init__(self, urls, state_dir):
        self.urls, self.state_dir = urls, Path(state_dir)


def test_per_vehicle_warnings_use_its_own_links_and_keys(tmp_path):
    base = ["udpout:127.0.0.1:14550", "udpin:0.0.0.0:14560", "udpin:127.0.0.1:14570"]
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    ua, ub = L.vehicle_urls(base, 0), L.vehicle_urls(base, 1)
    SigningStore(b).set(ub[1], bytes(32))                  # vehicle 1 signed its listener
    assert [w.split()[1] for w in L._warnings(_Pair(ua, a))] == ["udpin:0.0.0.0:14560"]
    assert L._warnings(_Pair(ub, b)) == []
