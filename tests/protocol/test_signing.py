"""MAVLink 2 signing, opt-in per link: SETUP_SIGNING, unsigned/replayed rejection, persistence."""
import hashlib
import time

from gcs_harness import Harness, connect, recv

from autopilot.mavlink import signing
from autopilot.mavlink.gcs import GcsService
from autopilot.params.store import ParamStore, load_schema
from sitl.airframe import load_airframe

KEY = hashlib.sha256(b"correct horse battery staple").digest()   # as QGC / MAVProxy derive it


def _ack(m, cmd, timeout=1.0):
    return recv(m, ["COMMAND_ACK"], timeout, lambda a: a.command == cmd)


def test_signing_setup_then_unsigned_is_dropped_and_signed_works(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    try:
        port = h.port()
        m = connect(port)
        m.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert recv(m, ["HEARTBEAT"], 3)
        m.mav.setup_signing_send(1, 1, list(KEY), signing.now_timestamp())
        # the vehicle signs from now on: a client without the key sees bad signatures
        time.sleep(0.2)
        m.setup_signing(KEY, sign_outgoing=True)
        assert recv(m, ["STATUSTEXT"], 2, lambda s: "Signing enabled" in s.text)
        m.mav.command_long_send(1, 1, 520, 0, 1, 0, 0, 0, 0, 0, 0)   # REQUEST_AUTOPILOT_CAPS
        assert _ack(m, 520) is not None
        # an unsigned client on the same link is ignored: its ARM gets no ACK and no effect
        u = connect(port, source_system=200)
        u.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        assert _ack(u, 400, 0.5) is None
        assert not [c for c in h.vehicle.calls if c[0] == "arm"]
        # a replayed packet (timestamp older than the stream's last) is rejected too
        m.mav.signing.timestamp -= 10_000_000
        m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        assert _ack(m, 400, 0.5) is None
        assert not [c for c in h.vehicle.calls if c[0] == "arm"]
        # and the signed client still works with a current timestamp
        m.mav.signing.timestamp = signing.now_timestamp() + 1_000_000
        m.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        assert _ack(m, 400) is not None
        assert [c for c in h.vehicle.calls if c[0] == "arm"]
    finally:
        h.stop()


def test_signing_key_persists_and_zero_key_disables(tmp_path):
    params = ParamStore(load_schema())
    url = "udpin:127.0.0.1:0"
    g = GcsService([url], 1, load_airframe("os4"), params, None, state_dir=tmp_path)
    g.signing_store.set(url, KEY)
    g.close()
    g2 = GcsService([url], 1, load_airframe("os4"), params, None, state_dir=tmp_path)
    assert g2.links[0].signing_key == KEY and g2.links[0].mav.signing.sign_outgoing
    g2.close()
    assert signing.SigningStore(tmp_path).get(url) == KEY
    st = signing.SigningStore(tmp_path)
    st.set(url, None)
    assert signing.SigningStore(tmp_path).get(url) is None


def test_corrupt_signing_file_is_ignored(tmp_path):
    (tmp_path / "signing.json").write_text("{not json")
    assert signing.SigningStore(tmp_path).keys == {}


def test_bad_setup_signing_refused_link_stays_open(tmp_path):
    """An all-zero key with a timestamp, a timestamp beyond 48 bits or a year ahead: refused
    with a STATUSTEXT, nothing stored, the link still takes unsigned packets."""
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    h.gcs.signing_store = signing.SigningStore(tmp_path)
    try:
        m = connect(h.port())
        m.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert recv(m, ["HEARTBEAT"], 3)
        now = signing.now_timestamp()
        for key, ts, why in ((bytes(32), now, "all-zero key"),
                             (KEY, 1 << 48, "out of range"),
                             (KEY, 2 ** 64 - 1, "out of range"),
                             (KEY, now + 400 * 86400 * 100_000, "future")):
            m.mav.setup_signing_send(1, 1, list(key), ts)
            st = recv(m, ["STATUSTEXT"], 2, lambda s: s.text.startswith("Signing"))
            assert st is not None and why in st.text, (ts, st and st.text)
            assert h.gcs.links[0].signing_key is None
        m.mav.command_long_send(1, 1, 520, 0, 1, 0, 0, 0, 0, 0, 0)
        assert _ack(m, 520) is not None
        assert not (tmp_path / "signing.json").exists()
    finally:
        h.stop()
