"""A 50-item mission up and down through a proxy that drops 25 % of datagrams both ways."""
from __future__ import annotations

import time

from gcs_harness import connect
from test_mission_helpers import (M, MissionHarness, download, drain, payload_u32, same_item,
                                  sample_fence, sample_mission, sample_rally, upload)
from tests.tools.lossy_proxy import LossyProxy

RETRY_S = 0.01          # the client's retry: fast, the link is loopback (a radio would want ~1 s)


def _client_via(proxy):
    c = connect(proxy.port)
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline:                 # heartbeats are lossy too
        c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        if c.wait_heartbeat(timeout=0.3) is not None:
            return c
    raise AssertionError("no heartbeat through the proxy")


def test_proxy_drops_about_a_quarter_both_ways(tmp_path):
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path)
    try:
        with LossyProxy(("127.0.0.1", h.port()), drop=0.25, seed=3, lifetime_s=20) as p:
            c = _client_via(p)
            for _ in range(400):
                c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            time.sleep(1.0)
            c.close()
            s = dict(p.stats)
        assert 0.18 < s["up_dropped"] / s["up"] < 0.32, s
        assert s["down"] > 20 and 0.1 < s["down_dropped"] / s["down"] < 0.4, s
    finally:
        h.stop()


def test_50_item_mission_through_lossy_link(tmp_path):
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path)
    try:
        with LossyProxy(("127.0.0.1", h.port()), drop=0.25, seed=11, lifetime_s=60) as p:
            c = _client_via(p)
            try:
                items = sample_mission(50)
                t0 = time.monotonic()
                ack, reqs = upload(c, items, timeout=30.0, retry_s=0.1)
                t_up = time.monotonic() - t0
                assert ack is not None, f"upload did not finish ({len(reqs)} requests)"
                assert ack.type == M.MAV_MISSION_ACCEPTED
                stored = h.store.items(0)
                assert len(stored) == 50 and all(same_item(s, w) for s, w in zip(stored, items))
                assert payload_u32(ack, 4) == h.store.plan_id(0)
                t0 = time.monotonic()
                count, got = download(c, 0, timeout=30.0, retry_s=0.1)
                t_down = time.monotonic() - t0
                assert count is not None and count.count == 50
                assert all(same_item(g, w) for g, w in zip(got[1:], items[1:]))
                fence = sample_fence()
                ack, _ = upload(c, fence, 1, timeout=20.0, retry_s=0.1)
                assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
                assert h.store.count(1) == len(fence)
                print(f"lossy 25 %: upload {t_up:.2f} s, download {t_down:.2f} s, {p.stats}")
            finally:
                c.close()
        assert h.gcs.errors == 0, h.gcs.last_error
    finally:
        h.stop()


def _variant(k: int, n: int = 50):
    """sample_mission(n) with altitudes depending on k, so each upload differs from the last."""
    import dataclasses
    return [dataclasses.replace(it, z=it.z + k) if it.frame != M.MAV_FRAME_MISSION else it
            for it in sample_mission(n)]


def _uploads_in_a_row(tmp_path, drop: float, rounds: int, seed: int):
    """`rounds` uploads of 50 items (mission, with a fence and a rally plan every 5th round)
    through a `drop` proxy, each read back over the same link: (upload times, download times)."""
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path)
    t_up, t_down = [], []
    try:
        with LossyProxy(("127.0.0.1", h.port()), drop=drop, seed=seed, lifetime_s=600) as p:
            c = _client_via(p)
            try:
                for k in range(rounds):
                    items = _variant(k)
                    t0 = time.monotonic()
                    ack, reqs = upload(c, items, timeout=60.0, retry_s=RETRY_S)
                    t_up.append(time.monotonic() - t0)
                    assert ack is not None, f"round {k}: no final ACK ({len(reqs)} requests)"
                    assert ack.type == M.MAV_MISSION_ACCEPTED, f"round {k}: {ack}"
                    stored = h.store.items(0)
                    assert len(stored) == 50 and all(same_item(s, w)
                                                     for s, w in zip(stored, items)), k
                    drain(c, 0.05)
                    t0 = time.monotonic()
                    count, got = download(c, 0, timeout=60.0, retry_s=RETRY_S)
                    t_down.append(time.monotonic() - t0)
                    assert count is not None and count.count == 50, f"round {k}: download"
                    assert all(same_item(g, w) for g, w in zip(got[1:], items[1:])), k
                    if k % 5 == 4:
                        for mtype, plan in ((1, sample_fence()), (2, sample_rally())):
                            drain(c, 0.05)
                            ack, _ = upload(c, plan, mtype, timeout=30.0, retry_s=RETRY_S)
                            assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED
                            assert len(h.store.items(mtype)) == len(plan)
                            drain(c, 0.05)
                            count, got = download(c, mtype, timeout=30.0, retry_s=RETRY_S)
                            assert count is not None and count.count == len(plan)
                            assert all(same_item(g, w) for g, w in zip(got, plan))
                    drain(c, 0.05)
            finally:
                c.close()
            stats = dict(p.stats)
        assert h.gcs.errors == 0, h.gcs.last_error
        mp = h.gcs.mission_protocol
        assert mp.uploads_failed == 0
    finally:
        h.stop()
    print(f"\nlossy {drop:.0%}: {rounds} uploads of 50 items, upload s/each mean "
          f"{sum(t_up) / len(t_up):.2f} max {max(t_up):.2f}; download mean "
          f"{sum(t_down) / len(t_down):.2f} max {max(t_down):.2f}; proxy {stats}")
    return t_up, t_down


def test_20_uploads_in_a_row_through_25pct_loss(tmp_path):
    _uploads_in_a_row(tmp_path, 0.25, 20, seed=25)


def test_10_uploads_in_a_row_through_40pct_loss(tmp_path):
    _uploads_in_a_row(tmp_path, 0.40, 10, seed=40)


def test_vehicle_retries_carry_a_slow_client(tmp_path):
    """A client that repeats itself only once a second (QGC-like): the vehicle's own
    re-requests, judged by progress, carry the upload through 40 % loss (with the old
    5 quick re-requests most such uploads were cancelled)."""
    (tmp_path / "missions").mkdir()
    h = MissionHarness(["udpin:127.0.0.1:0"], tmp_path)
    try:
        with LossyProxy(("127.0.0.1", h.port()), drop=0.40, seed=7, lifetime_s=120) as p:
            c = _client_via(p)
            try:
                items = _variant(3, 15)
                t0 = time.monotonic()
                ack, reqs = upload(c, items, timeout=60.0, retry_s=1.0)
                dt = time.monotonic() - t0
                assert ack is not None and ack.type == M.MAV_MISSION_ACCEPTED, ack
                assert all(same_item(s, w) for s, w in zip(h.store.items(0), items))
                # counted where they are sent: the proxy drops 40 % of them on the way back,
                # and how many the client then sees depends on the two sides' timing
                sent = h.gcs.mission_protocol.rerequests
                repeats = len(reqs) - len({r[1] for r in reqs})
                assert sent > 3, f"the vehicle re-requested {sent} times"
                print(f"\nslow client, 40 %: 15 items in {dt:.1f} s, {sent} re-requests sent, "
                      f"{repeats} seen")
            finally:
                c.close()
        assert h.gcs.mission_protocol.uploads_failed == 0
    finally:
        h.stop()
