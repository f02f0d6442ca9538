"""Signing that holds (issue #15 item 5): on a link with signing enabled, every message class
that changes the vehicle (a command, a parameter write, a mission write, a position target) is
rejected when unsigned, signed with a wrong key, or replayed (the same signed packet twice, or an
old timestamp), and accepted with the right key; a second link without signing is unaffected.

The MAVLink signing spec's acceptance rules (and ArduPilot's): a signed packet is accepted when its
signature matches the link's key and its timestamp is above the last one of its stream (link id,
system, component), a new stream being at most a minute behind; unsigned packets are dropped except
RADIO_STATUS. Every hostile packet is built by pymavlink (an encoder of its own, with or without a
key) and written raw through one keyless client, which sees every reply the vehicle sends back."""
import hashlib
import time

import pytest
from gcs_harness import Harness, connect, recv
from pymavlink.dialects.v20 import ardupilotmega as M

from autopilot.mavlink import signing

KEY = hashlib.sha256(b"correct horse battery staple").digest()
WRONG = hashlib.sha256(b"Tr0ub4dor&3").digest()
MASK_POS = 0b110111111000
KINDS = ("command", "param", "mission", "target")
ANSWER = {"command": ["COMMAND_ACK"], "param": ["PARAM_VALUE"],
          "mission": ["MISSION_ACK"], "target": None}


def encoder(key, sysid=255, link_id=0, ts=None):
    mav = M.MAVLink(None, srcSystem=sysid, srcComponent=190)
    if key is not None:
        mav.signing.secret_key = key
        mav.signing.sign_outgoing = True
        mav.signing.link_id = link_id
        mav.signing.timestamp = signing.now_timestamp() if ts is None else ts
    return mav


def packet(mav, kind, value=3.0) -> bytes:
    if kind == "command":
        arm = 0 if value == 4.0 else 1                  # the later packet disarms
        msg = mav.command_long_encode(1, 1, 400, 0, arm, 0, 0, 0, 0, 0, 0)
    elif kind == "param":
        msg = mav.param_set_encode(1, 1, b"SIM_WIND_SPD", value, M.MAV_PARAM_TYPE_REAL32)
    elif kind == "mission":
        # an upload of an empty mission: one packet, answered MISSION_ACK (no transfer left
        # open whose re-requests would look like answers to the next packet)
        msg = mav.mission_count_encode(1, 1, 0, M.MAV_MISSION_TYPE_MISSION)
    else:
        msg = mav.set_position_target_local_ned_encode(0, 1, 1, M.MAV_FRAME_LOCAL_NED, MASK_POS,
                                                       value, 2.0, -3.0, 0, 0, 0, 0, 0, 0, 0, 0)
    return msg.pack(mav)


def effect(h, kind):
    """What each class changes in the vehicle (a count or a value)."""
    if kind == "command":
        return len(h.vehicle.called("arm")) + len(h.vehicle.called("disarm"))
    if kind == "param":
        return h.params.get("SIM_WIND_SPD")
    if kind == "target":
        return len(h.vehicle.called("set_guided_target"))
    return None                                         # a mission write shows in its answer


@pytest.fixture
def signed_link(tmp_path):
    """Link 0 signed (SETUP_SIGNING from a client with KEY), link 1 without signing."""
    h = Harness(["udpin:127.0.0.1:0", "udpin:127.0.0.1:0"], tmp_path)
    try:
        a = connect(h.port(0))
        a.mav.heartbeat_send(6, 8, 0, 0, 0)
        assert recv(a, ["HEARTBEAT"], 3)
        a.mav.setup_signing_send(1, 1, list(KEY), signing.now_timestamp())
        time.sleep(0.2)
        a.setup_signing(KEY, sign_outgoing=True)
        assert recv(a, ["STATUSTEXT"], 2, lambda s: "Signing enabled" in s.text)
        u = connect(h.port(0), source_system=200)       # keyless: reads everything
        yield h, u
    finally:
        h.stop()


def _try(h, u, kind, buf, timeout=0.3, expect=False):
    """Write `buf`, return (answered, effect before, effect after). A rejection is waited for
    `timeout`; an expected acceptance returns as soon as it shows (at most 2 s)."""
    before = effect(h, kind)
    u.write(buf)
    types = ANSWER[kind]
    if types:
        got = recv(u, types, 2.0 if expect else timeout) is not None
    else:
        end = time.monotonic() + (2.0 if expect else timeout)
        while time.monotonic() < end and effect(h, kind) == before:
            time.sleep(0.01)
        got = False
    return got, before, effect(h, kind)


@pytest.mark.parametrize("kind", KINDS)
def test_signing_matrix(signed_link, kind):
    h, u = signed_link
    rows = {}
    rows["unsigned"] = _try(h, u, kind, packet(encoder(None), kind))
    rows["wrong key"] = _try(h, u, kind, packet(encoder(WRONG), kind))
    rows["old timestamp"] = None                        # filled after the stream exists
    good = encoder(KEY)
    first = packet(good, kind, 3.0)
    rows["right key"] = _try(h, u, kind, first, expect=True)
    fresh = packet(good, kind, 4.0)                     # a later packet of the same stream
    rows["right key, later"] = _try(h, u, kind, fresh, expect=True)
    rows["replay (same link id and timestamp)"] = _try(h, u, kind, first)
    old = encoder(KEY, ts=good.signing.timestamp - 10 * 100_000)          # 10 s behind
    rows["old timestamp"] = _try(h, u, kind, packet(old, kind, 5.0))
    for case in ("unsigned", "wrong key", "replay (same link id and timestamp)", "old timestamp"):
        answered, before, after = rows[case]
        assert not answered and before == after, (kind, case, rows[case])
    for case in ("right key", "right key, later"):
        answered, before, after = rows[case]
        if ANSWER[kind]:
            assert answered, (kind, case)
        if before is not None:
            assert after != before, (kind, case, rows[case])
    if kind == "param":
        assert h.params.get("SIM_WIND_SPD") == 4.0      # the replayed 3.0 and the old 5.0 lost
    # the other link has no signing: unsigned packets work there as before
    b = connect(h.port(1), source_system=201)
    answered, before, after = _try(h, b, kind, packet(encoder(None, sysid=201), kind, 3.0),
                                   expect=True)
    assert answered or ANSWER[kind] is None
    assert before is None or after != before


def test_radio_status_may_come_unsigned(signed_link):
    """The one exception of the spec (and ArduPilot): RADIO_STATUS from a radio that cannot
    sign is let through; it changes nothing but the link's statistics."""
    h, u = signed_link
    mav = encoder(None, sysid=51)
    u.write(mav.radio_status_encode(200, 190, 100, 90, 80, 0, 0).pack(mav))
    time.sleep(0.2)                                     # no crash, nothing to assert beyond it
    m2 = encoder(KEY, sysid=255, link_id=3)
    answered, _, _ = _try(h, u, "command", packet(m2, "command"), expect=True)
    assert answered
