"""A 50-item mission up and down through a proxy that drops 25 % of datagrams both ways."""
from __future__ import annotations

import time

from gcs_harness import connect
from test_mission_helpers import (M, MissionHarness, download, payload_u32, same_item,
                                  sample_fence, sample_mission, upload)
from tests.tools.lossy_proxy import LossyProxy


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
