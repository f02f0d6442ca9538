"""Mission protocol over loopback: uploads, downloads, clears, errors, retries, cancellation."""
from __future__ import annotations

import math
import socket
import random
import time

import pytest

import autopilot.mavlink.mission as mission_mod
from autopilot.mavlink.mission import ITEM_TIMEOUT_S
from autopilot.mission.store import MAX_ITEMS
from test_mission_helpers import mc, mh  # noqa: F401  (fixtures)
from test_mission_helpers import (M, NAN, SYSID, download, drain, gcs_client, item_msg,
                                  payload_u32, same_item, sample_fence, sample_mission,
                                  sample_rally, upload, wait_ack, wp)

PLANS = {0: lambda: sample_mission(8), 1: sample_fence, 2: sample_rally}


def _home_ok(item, vehicle):
    h = vehicle.home
    return (item.seq == 0 and item.frame == M.MAV_FRAME_GLOBAL
            and item.command == M.MAV_CMD_NAV_WAYPOINT
            and abs(item.x - round(h.lat_deg * 1e7)) <= 1
            and abs(item.y - round(h.lon_deg * 1e7)) <= 1
            and abs(item.z - h.alt_amsl_m) < 1e-3)


@pytest.mark.parametrize("mtype", [0, 1, 2])
def test_upload_download_roundtrip_int(mc, mh, mtype):
    items = PLANS[mtype]()
    ack, reqs = upload(mc, items, mtype)
    assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED and ack.mission_type == mtype
    assert [r[0] for r in reqs] == ["MISSION_REQUEST_INT"] * len(items)
    assert [r[1] for r in reqs] == list(range(len(items)))
    stored = mh.store.items(mtype)
    assert len(stored) == len(items) and all(same_item(s, w) for s, w in zip(stored, items))
    assert all(s.mission_type == mtype for s in stored)
    plan_id = mh.store.plan_id(mtype)
    assert plan_id != 0 and payload_u32(ack, 4) == plan_id             # MISSION_ACK.opaque_id
    count, got = download(mc, mtype)
    assert count.count == len(items) and payload_u32(count, 5) == plan_id   # COUNT.opaque_id
    start = 0
    if mtype == 0:                                                    # ArduPilot: home at 0
        assert _home_ok(got[0], mh.vehicle)
        start = 1
    for g, w in zip(got[start:], items[start:]):
        assert same_item(g, w), (g, w)
    assert mh.gcs.errors == 0, mh.gcs.last_error


@pytest.mark.parametrize("mtype", [0, 1, 2])
def test_upload_download_roundtrip_legacy(mc, mh, mtype):
    items = PLANS[mtype]()
    ack, reqs = upload(mc, items, mtype, legacy=True)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    stored = mh.store.items(mtype)
    assert all(same_item(s, w, xy_tol=200) for s, w in zip(stored, items))  # float32 degrees
    count, got = download(mc, mtype, legacy=True)
    assert [g.get_type() for g in got] == ["MISSION_ITEM"] * len(items)
    for g, w in zip(got[1 if mtype == 0 else 0:], items[1 if mtype == 0 else 0:]):
        assert same_item(g, w, xy_tol=200), (g, w)


def test_pymavlink_waypoint_helpers_legacy_only_client(mc, mh):
    """A script in the style of pymavlink's docs: waypoint_* wrappers, answers only the legacy
    MISSION_REQUEST with MISSION_ITEM (mavwp). The vehicle falls back to MISSION_REQUEST."""
    from pymavlink import mavwp
    loader = mavwp.MAVWPLoader(SYSID, 0)
    loader.add_latlonalt(-35.36, 149.16, 0.0)                         # home placeholder
    for i in range(4):
        loader.add_latlonalt(-35.36 + 1e-4 * i, 149.16, 15.0 + i)
    mc.waypoint_count_send(loader.count())
    sent = 0
    deadline = time.monotonic() + 6
    ack = None
    while time.monotonic() < deadline:
        m = mc.recv_match(type=["MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=0.1)
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            ack = m
            break
        mc.mav.send(loader.wp(m.seq))
        sent += 1
    assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
    assert mh.store.count(0) == 5 and abs(mh.store.items(0)[4].lat_deg - (-35.3597)) < 1e-5
    mc.waypoint_request_list_send()
    n = mc.recv_match(type="MISSION_COUNT", blocking=True, timeout=2).count
    assert n == 5
    mc.waypoint_request_send(3)
    it = mc.recv_match(type="MISSION_ITEM", blocking=True, timeout=2)
    assert it.seq == 3 and abs(it.x - (-35.3598)) < 1e-5 and abs(it.z - 17.0) < 1e-4
    mc.waypoint_clear_all_send()
    assert wait_ack(mc).type == M.MAV_MISSION_ACCEPTED and mh.store.count(0) == 0


def test_home_is_item_zero_even_for_empty_plan(mc, mh):
    for mtype, n in ((0, 1), (1, 0), (2, 0)):
        count, got = download(mc, mtype)
        assert count.count == n
    count, got = download(mc, 0)
    assert _home_ok(got[0], mh.vehicle)
    mh.vehicle.home = None                                            # home not known yet
    time.sleep(0.02)
    count, _ = download(mc, 0)
    assert count.count == 0


def test_download_home_follows_current_home(mc, mh):
    from sitl.geo import GeoOrigin
    upload(mc, sample_mission(5))
    mh.vehicle.home = GeoOrigin(47.0, 8.0, 400.0)
    time.sleep(0.02)
    _, got = download(mc, 0)
    assert got[0].x == 470000000 and got[0].y == 80000000 and abs(got[0].z - 400.0) < 1e-3
    assert mh.store.items(0)[0].x != 470000000                        # stored item 0 untouched


def test_nan_params_accepted_and_round_tripped(mc, mh):
    items = [wp(0, frame=M.MAV_FRAME_GLOBAL), wp(1, p=(NAN, NAN, NAN, NAN)),
             wp(2, cmd=M.MAV_CMD_DO_CHANGE_SPEED, frame=M.MAV_FRAME_MISSION, p=(1, 5.0, NAN, NAN),
                x=0, y=0, alt=NAN)]
    ack, _ = upload(mc, items)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    _, got = download(mc, 0)
    assert all(math.isnan(getattr(got[1], f"param{i}")) for i in range(1, 5))
    assert got[2].param2 == 5.0 and math.isnan(got[2].param3) and math.isnan(got[2].z)


def test_clear_all_per_type_and_all(mc, mh):
    for t, f in PLANS.items():
        assert upload(mc, f(), t)[0].type == M.MAV_MISSION_ACCEPTED
    mc.mav.mission_clear_all_send(SYSID, 1, 1)
    ack = wait_ack(mc)
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_ACCEPTED, 1)
    assert mh.store.count(1) == 0 and mh.store.count(0) == 8 and mh.store.count(2) == 3
    mc.mav.mission_clear_all_send(SYSID, 1, M.MAV_MISSION_TYPE_ALL)
    ack = wait_ack(mc)
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_ACCEPTED, M.MAV_MISSION_TYPE_ALL)
    assert [mh.store.count(t) for t in (0, 1, 2)] == [0, 0, 0]
    assert download(mc, 0)[0].count == 1                              # home only


def test_count_zero_clears(mc, mh):
    upload(mc, sample_rally(), 2)
    mc.mav.mission_count_send(SYSID, 1, 0, 2)
    ack = wait_ack(mc)
    assert ack.type == M.MAV_MISSION_ACCEPTED and ack.mission_type == 2 and mh.store.count(2) == 0
    assert payload_u32(ack, 4) == 0


# -- error ACKs ----------------------------------------------------------------------------------
def _bad(mtype, **kw):
    items = PLANS[mtype]()[:3] if mtype else sample_mission(6)[:3]
    items[2] = wp(2, mtype=mtype, **kw)
    return items


BAD_UPLOADS = [
    ("local frame", 0, dict(frame=M.MAV_FRAME_LOCAL_NED), M.MAV_MISSION_UNSUPPORTED_FRAME),
    ("fence frame MISSION", 1, dict(frame=M.MAV_FRAME_MISSION, p=(3, 0, 0, 0),
                                    cmd=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION),
     M.MAV_MISSION_UNSUPPORTED_FRAME),
    ("servo in mission", 0, dict(cmd=M.MAV_CMD_DO_SET_SERVO, frame=M.MAV_FRAME_MISSION),
     M.MAV_MISSION_UNSUPPORTED),
    ("waypoint in fence", 1, dict(), M.MAV_MISSION_UNSUPPORTED),
    ("vertex in rally", 2, dict(cmd=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, p=(3, 0, 0, 0)),
     M.MAV_MISSION_UNSUPPORTED),
    ("lat > 90", 0, dict(lat=91.0), M.MAV_MISSION_INVALID_PARAM5_X),
    ("lon > 180", 0, dict(lon=-181.0), M.MAV_MISSION_INVALID_PARAM6_Y),
    ("alt NaN", 0, dict(alt=NAN), M.MAV_MISSION_INVALID_PARAM7),
    ("rally alt inf", 2, dict(cmd=M.MAV_CMD_NAV_RALLY_POINT, alt=float("inf")),
     M.MAV_MISSION_INVALID_PARAM7),
    ("param1 inf", 0, dict(p=(float("inf"), 0, 0, 0)), M.MAV_MISSION_INVALID_PARAM1),
    ("param4 -inf", 0, dict(p=(0, 0, 0, float("-inf"))), M.MAV_MISSION_INVALID_PARAM4),
    ("jump NaN target", 0, dict(cmd=M.MAV_CMD_DO_JUMP, frame=M.MAV_FRAME_MISSION, x=0, y=0,
                                p=(NAN, 1, 0, 0)), M.MAV_MISSION_INVALID_PARAM1),
    ("jump beyond end", 0, dict(cmd=M.MAV_CMD_DO_JUMP, frame=M.MAV_FRAME_MISSION, x=0, y=0,
                                p=(7, 1, 0, 0)), M.MAV_MISSION_INVALID_PARAM1),
    ("polygon of 2", 1, dict(cmd=M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION,
                             frame=M.MAV_FRAME_GLOBAL, p=(2, 0, 0, 0)),
     M.MAV_MISSION_INVALID_PARAM1),
    ("circle radius 0", 1, dict(cmd=M.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION,
                                frame=M.MAV_FRAME_GLOBAL, p=(0, 0, 0, 0)),
     M.MAV_MISSION_INVALID_PARAM1),
]


@pytest.mark.parametrize("name,mtype,kw,result", BAD_UPLOADS, ids=[b[0] for b in BAD_UPLOADS])
def test_bad_item_rejected_and_old_plan_kept(mc, mh, name, mtype, kw, result):
    good = PLANS[mtype]()
    assert upload(mc, good, mtype)[0].type == M.MAV_MISSION_ACCEPTED
    before, before_id = mh.store.items(mtype), mh.store.plan_id(mtype)
    ack, reqs = upload(mc, _bad(mtype, **kw), mtype)
    assert ack is not None and (ack.type, ack.mission_type) == (result, mtype), name
    assert [r[1] for r in reqs] == [0, 1, 2]
    assert mh.store.items(mtype) == before and mh.store.plan_id(mtype) == before_id
    assert wait_ack(mc, timeout=ITEM_TIMEOUT_S * 2) is None          # transaction really over


def test_legacy_item_with_nan_latitude(mc, mh):
    items = sample_mission(6)
    mc.mav.mission_count_send(SYSID, 1, 6, 0)
    for seq in range(6):
        req = mc.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST"], blocking=True,
                            timeout=2)
        assert req.seq == seq
        msg = item_msg(items[seq], legacy=True)
        if seq == 2:
            msg.x = NAN
        mc.mav.send(msg)
        if seq == 2:
            break
    ack = wait_ack(mc)
    assert ack.type == M.MAV_MISSION_INVALID_PARAM5_X and mh.store.count(0) == 0


@pytest.mark.parametrize("count", [MAX_ITEMS + 1, 65535])
def test_no_space(mc, mh, count):
    mc.mav.mission_count_send(SYSID, 1, count, 0)
    ack = wait_ack(mc)
    assert (ack.type, ack.mission_type) == (M.MAV_MISSION_NO_SPACE, 0)
    assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=0.4) is None


def test_unknown_mission_type(mc, mh):
    for send in (lambda: mc.mav.mission_count_send(SYSID, 1, 3, 7),
                 lambda: mc.mav.mission_request_list_send(SYSID, 1, 7),
                 lambda: mc.mav.mission_request_int_send(SYSID, 1, 0, 7),
                 lambda: mc.mav.mission_clear_all_send(SYSID, 1, 7),
                 lambda: mc.mav.mission_count_send(SYSID, 1, 3, M.MAV_MISSION_TYPE_ALL)):
        send()
        ack = wait_ack(mc)
        assert ack.type == M.MAV_MISSION_UNSUPPORTED and ack.mission_type in (7, 255)
    mc.mav.mission_item_int_send(SYSID, 1, 0, 6, 16, 0, 1, 0, 0, 0, 0, 1, 1, 1, 7)  # no reply
    assert wait_ack(mc, timeout=0.3) is None


def test_download_out_of_range_seq(mc, mh):
    upload(mc, sample_rally(), 2)
    for seq in (3, 65535):
        mc.mav.mission_request_int_send(SYSID, 1, seq, 2)
        ack = wait_ack(mc)
        assert (ack.type, ack.mission_type) == (M.MAV_MISSION_INVALID_SEQUENCE, 2)
    mc.mav.mission_request_send(SYSID, 1, 1, 0)                       # beyond home-only plan
    assert wait_ack(mc).type == M.MAV_MISSION_INVALID_SEQUENCE


def test_item_ahead_of_sequence_is_not_fatal(mc, mh):
    items = sample_mission(5)
    got = []

    def skip_ahead(req):
        got.append(req.seq)
        if req.seq == 1 and got.count(1) == 1:
            mc.mav.send(item_msg(items[3]))                           # out of order
    ack, reqs = upload(mc, items, on_request=skip_ahead)
    assert ack.type == M.MAV_MISSION_ACCEPTED                         # the upload completes
    assert mh.store.count(0) == 5


def test_out_of_sequence_ack(mc, mh):
    mc.mav.mission_count_send(SYSID, 1, 3, 0)
    assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == 0
    mc.mav.send(item_msg(sample_mission(3)[2], seq=2))
    ack = wait_ack(mc)
    assert ack.type == M.MAV_MISSION_INVALID_SEQUENCE
    req = mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=1)
    assert req.seq == 0                                               # still wants item 0


def test_second_gcs_denied_during_upload(mh, mc):
    other = gcs_client(mh.port(), source_system=254, source_component=190)
    try:
        mc.mav.mission_count_send(SYSID, 1, 3, 0)
        assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == 0
        other.mav.mission_count_send(SYSID, 1, 2, 0)
        ack = wait_ack(other)
        assert ack.type == M.MAV_MISSION_DENIED
        other.mav.mission_clear_all_send(SYSID, 1, 0)
        assert wait_ack(other).type == M.MAV_MISSION_DENIED
        other.mav.mission_count_send(SYSID, 1, 2, 1)                  # another type is free
        req = other.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2)
        assert req.mission_type == 1
    finally:
        other.close()


def test_upload_accepted_in_auto(mc, mh):
    mh.vehicle.mode = 3
    mh.vehicle.mission_state = M.MISSION_STATE_ACTIVE
    assert upload(mc, sample_mission(5))[0].type == M.MAV_MISSION_ACCEPTED


# -- retries, cancellation, restart ----------------------------------------------------------
def test_retry_after_dropped_item(mc, mh):
    items = sample_mission(5)
    ack, reqs = upload(mc, items, skip_first={0, 3}, retry_s=5.0)
    assert ack.type == M.MAV_MISSION_ACCEPTED and mh.store.count(0) == 5
    seqs = [r[1] for r in reqs]
    assert seqs == [0, 0, 1, 2, 3, 3, 4]
    t0 = [r[2] for r in reqs if r[1] == 0]
    t3 = [r[2] for r in reqs if r[1] == 3]
    for a, b in (t0, t3):
        assert ITEM_TIMEOUT_S * 0.8 <= b - a <= ITEM_TIMEOUT_S + 0.25


def test_give_up_after_no_progress(mc, mh, monkeypatch):
    """Judged by progress (ArduPilot: 8 s without a new item); the timeout is shortened here."""
    assert mission_mod.UPLOAD_TIMEOUT_S == 8.0                       # ArduPilot's upload_timeout_ms
    monkeypatch.setattr(mission_mod, "UPLOAD_TIMEOUT_S", 1.5)
    upload(mc, sample_rally(), 2)
    before = mh.store.items(2)
    mc.mav.mission_count_send(SYSID, 1, 3, 2)
    t0 = time.monotonic()
    reqs, ack = [], None
    while time.monotonic() - t0 < 4:
        m = mc.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"],
                          blocking=True, timeout=0.1)
        if m is None:
            continue
        if m.get_type() == "MISSION_ACK":
            ack = m
            break
        reqs.append(m)
    dt = time.monotonic() - t0
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED and ack.mission_type == 2
    # re-requested every ITEM_TIMEOUT_S until the no-progress timeout
    n = int(1.5 / ITEM_TIMEOUT_S)
    assert n - 1 <= len(reqs) <= n + 2 and all(r.seq == 0 for r in reqs), len(reqs)
    # the request kind alternates while the peer's flavour is unknown (legacy-only scripts)
    assert {r.get_type() for r in reqs} == {"MISSION_REQUEST_INT", "MISSION_REQUEST"}
    assert 1.5 <= dt <= 1.5 + ITEM_TIMEOUT_S + 0.6
    assert mh.store.items(2) == before
    assert mh.gcs.mission_protocol.uploads_failed >= 1


def test_slow_upload_with_progress_is_not_cancelled(mc, mh, monkeypatch):
    """Total time far beyond the timeout, each item within it: completes. A re-sent old item is
    not progress: only a new one restarts the clock."""
    monkeypatch.setattr(mission_mod, "UPLOAD_TIMEOUT_S", 1.0)
    items = sample_mission(4)
    mc.mav.mission_count_send(SYSID, 1, 4, 0)
    t0 = time.monotonic()
    for seq in range(4):
        req = mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2,
                            condition=f"MISSION_REQUEST_INT.seq=={seq}")
        assert req is not None
        time.sleep(0.7)                       # re-requests of `seq` meanwhile: ignored
        mc.mav.send(item_msg(items[seq]))
    ack = wait_ack(mc, 0)
    assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
    assert time.monotonic() - t0 > 2.5 and mh.store.count(0) == 4
    # no progress: re-sending item 0 again and again does not keep the upload alive
    mc.mav.mission_count_send(SYSID, 1, 4, 0)
    assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == 0
    mc.mav.send(item_msg(items[0]))
    t1 = time.monotonic()
    ack = None
    while ack is None and time.monotonic() - t1 < 3:
        mc.mav.send(item_msg(items[0]))
        ack = wait_ack(mc, 0, timeout=0.2)
        while ack is not None and ack.type == M.MAV_MISSION_INVALID_SEQUENCE:
            ack = wait_ack(mc, 0, timeout=0.05)
    assert ack is not None and ack.type == M.MAV_MISSION_OPERATION_CANCELLED
    assert 0.9 <= time.monotonic() - t1 <= 1.0 + ITEM_TIMEOUT_S + 0.6


def test_gcs_cancels_mid_transfer(mc, mh):
    upload(mc, sample_mission(6))
    before = mh.store.items(0)
    items = sample_mission(8)
    mc.mav.mission_count_send(SYSID, 1, 8, 0)
    for seq in range(2):
        assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == seq
        mc.mav.send(item_msg(items[seq]))
    assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == 2
    mc.mav.mission_ack_send(SYSID, 1, M.MAV_MISSION_OPERATION_CANCELLED, 0)
    ack = wait_ack(mc)
    assert ack.type == M.MAV_MISSION_OPERATION_CANCELLED
    mc.mav.send(item_msg(items[2]))                                  # late item: ignored
    assert mc.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST"], blocking=True,
                         timeout=ITEM_TIMEOUT_S * 2) is None
    assert mh.store.items(0) == before


def test_second_count_restarts(mc, mh):
    items = sample_mission(4)
    mc.mav.mission_count_send(SYSID, 1, 6, 0)
    for seq in range(3):
        assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2).seq == seq
        mc.mav.send(item_msg(sample_mission(6)[seq]))
    drain(mc)
    ack, reqs = upload(mc, items)
    assert ack.type == M.MAV_MISSION_ACCEPTED and reqs[0][1] == 0
    assert mh.store.count(0) == 4 and all(same_item(s, w) for s, w in zip(mh.store.items(0), items))


def test_final_ack_resent_for_repeated_last_item(mc, mh):
    items = sample_rally()
    ack, _ = upload(mc, items, 2)
    mc.mav.send(item_msg(items[-1]))                                  # "our ACK was lost"
    again = wait_ack(mc)
    assert again.type == M.MAV_MISSION_ACCEPTED and payload_u32(again, 4) == payload_u32(ack, 4)


def test_duplicate_items_are_idempotent(mc, mh):
    items = sample_mission(5)

    def dup(req):
        if req.seq >= 1:
            mc.mav.send(item_msg(items[req.seq - 1]))                 # re-sent previous item
    ack, _ = upload(mc, items, on_request=dup)
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert all(same_item(s, w) for s, w in zip(mh.store.items(0), items))


def test_write_partial_list(mc, mh):
    items = sample_mission(6)
    upload(mc, items)
    new = [wp(2, -35.0, 149.0, 50.0), wp(3, -35.001, 149.0, 55.0)]
    mc.mav.mission_write_partial_list_send(SYSID, 1, 2, 3, 0)
    for it in new:
        req = mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=2)
        assert req.seq == it.seq
        mc.mav.send(item_msg(it))
    assert wait_ack(mc).type == M.MAV_MISSION_ACCEPTED
    st = mh.store.items(0)
    assert len(st) == 6 and same_item(st[2], new[0]) and same_item(st[3], new[1])
    assert same_item(st[4], items[4]) and same_item(st[1], items[1])
    mc.mav.mission_write_partial_list_send(SYSID, 1, 4, 9, 0)        # beyond the plan
    assert wait_ack(mc).type == M.MAV_MISSION_INVALID_SEQUENCE
    assert len(mh.store.items(0)) == 6


# -- hostile input ---------------------------------------------------------------------------------
def test_hostile_input_never_changes_the_plan(mc, mh):
    for t, f in PLANS.items():
        upload(mc, f(), t)
    before = {t: (mh.store.items(t), mh.store.plan_id(t)) for t in (0, 1, 2)}
    rng = random.Random(7)
    mav = mc.mav
    INF = float("inf")
    for i in range(200):
        t = rng.choice([0, 1, 2, 7, 255])
        k = i % 8
        if k == 0:
            mav.mission_count_send(SYSID, 1, rng.choice([0xFFFF, MAX_ITEMS + 1]), t)
        elif k == 1:
            mav.mission_item_int_send(SYSID, 1, rng.randrange(65536), rng.randrange(256),
                                      rng.randrange(65536), 0, 1, NAN, INF, -INF, NAN,
                                      rng.randrange(-2**31, 2**31), rng.randrange(-2**31, 2**31),
                                      NAN, t)
        elif k == 2:
            mav.mission_item_send(SYSID, 1, rng.randrange(65536), 3, 16, 0, 1, 0, 0, 0, 0, NAN,
                                  INF, 1e30, t)
        elif k == 3:
            mav.mission_request_int_send(SYSID, 1, rng.randrange(65536), t)
        elif k == 4:
            mav.mission_ack_send(SYSID, 1, rng.randrange(256), t)
        elif k == 5:
            mav.mission_write_partial_list_send(SYSID, 1, rng.randrange(-32768, 32768),
                                                rng.randrange(-32768, 32768), t)
        elif k == 6:
            mav.mission_set_current_send(SYSID, 1, rng.randrange(65536))
        else:
            mav.mission_request_partial_list_send(SYSID, 1, -5, 70, t)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.connect(("127.0.0.1", mh.port()))
    good = M.MAVLink_mission_count_message(SYSID, 1, 2, 0).pack(M.MAVLink(None, 255, 190))
    for _ in range(100):
        b = bytearray(good)
        b[rng.randrange(len(b))] ^= 0xFF
        s.send(bytes(b[:rng.randint(1, len(b))]))
    s.close()
    time.sleep(2.0)                                                   # any upload times out
    after = {t: (mh.store.items(t), mh.store.plan_id(t)) for t in (0, 1, 2)}
    assert after == before
    assert mh.gcs.errors == 0, mh.gcs.last_error
    drain(mc, 0.1)
    count, got = download(mc, 1)                                      # still answers
    assert count.count == len(sample_fence())


def test_targeted_at_someone_else_is_ignored(mc, mh):
    mc.mav.mission_count_send(SYSID + 1, 1, 3, 0)
    mc.mav.mission_clear_all_send(SYSID, 50, 0)
    assert wait_ack(mc, timeout=0.3) is None
    assert mc.recv_match(type="MISSION_REQUEST_INT", blocking=True, timeout=0.1) is None
