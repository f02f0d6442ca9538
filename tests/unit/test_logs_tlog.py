"""The .tlog is MAVProxy's format: pymavlink reads it back (timestamps and message types)."""
from __future__ import annotations

import os
import struct
import time

os.environ.setdefault("MAVLINK20", "1")

from autopilot.logs import TlogWriter, open_logs, read_tlog  # noqa: E402
from autopilot.mavlink.dialect import mavlink as M  # noqa: E402
from autopilot.mavlink.links import open_link  # noqa: E402


def _hb():
    return M.MAVLink_heartbeat_message(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA, 0, 0,
                                       M.MAV_STATE_STANDBY, 3)


def test_tlog_round_trip_through_links_and_pymavlink(tmp_path):
    from pymavlink import mavutil
    tl = TlogWriter(tmp_path / "001.tlog")
    server = open_link("udpin:127.0.0.1:0", 1)
    port = server.local_address()[1]
    client = open_link(f"udpout:127.0.0.1:{port}", 255)
    server.tap = tl.tap
    t0 = time.time()
    client.send(_hb())                         # the GCS speaks first: server learns the peer
    got = []
    for _ in range(100):
        got += server.poll()
        if got:
            break
        time.sleep(0.01)
    assert got and got[0].get_type() == "HEARTBEAT"
    assert server.send(M.MAVLink_system_time_message(int(t0 * 1e6), 1234))
    assert server.send(M.MAVLink_statustext_message(6, b"hello tlog"))
    tl.close()
    server.close()
    client.close()
    t1 = time.time()
    raw = (tmp_path / "001.tlog").read_bytes()
    ts = struct.unpack(">Q", raw[:8])[0] / 1e6
    assert t0 - 1 <= ts <= t1 + 1
    m = mavutil.mavlink_connection(str(tmp_path / "001.tlog"))
    msgs = []
    while (msg := m.recv_msg()) is not None:
        msgs.append(msg)
    m.close()
    types = [x.get_type() for x in msgs]
    assert types == ["HEARTBEAT", "SYSTEM_TIME", "STATUSTEXT"]
    assert msgs[0].get_srcSystem() == 255 and msgs[1].get_srcSystem() == 1   # both directions
    assert all(t0 - 1 <= x._timestamp <= t1 + 1 for x in msgs)
    assert msgs[2].text == "hello tlog"
    assert [t for t, _ in read_tlog(tmp_path / "001.tlog")] == [x._timestamp for x in msgs]


def test_gcs_service_hands_the_tlog_to_its_links(tmp_path):
    from autopilot.app.offline import OfflineLoop
    from autopilot.mavlink.gcs import GcsService
    from sitl.airframe import load_airframe
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(0.1)
    logs = open_logs(tmp_path)
    g = GcsService(["udpout:127.0.0.1:9"], 1, L.ap.af, L.ap.params, L.commander, tlog=logs.tlog)
    assert all(ln.tap == logs.tlog.tap for ln in g.links)
    g.service(L.commander.status())            # the first service sends a HEARTBEAT
    g.close()
    logs.close()
    types = [m.get_type() for _, m in read_tlog(logs.paths()["tlog"])]
    assert "HEARTBEAT" in types


def test_log_numbers_increment_per_run(tmp_path):
    a = open_logs(tmp_path)
    a.close()
    b = open_logs(tmp_path)
    b.close()
    assert (a.number, b.number) == (1, 2)
    assert (tmp_path / "logs" / "LASTLOG.TXT").read_text().strip() == "2"
    assert sorted(p.name for p in (tmp_path / "logs").iterdir()) == [
        "001.flight", "001.sensors.jsonl", "001.tlog", "002.flight", "002.sensors.jsonl",
        "002.tlog", "LASTLOG.TXT"]
    (tmp_path / "logs" / "LASTLOG.TXT").unlink()      # lost counter: never reuse a number
    c = open_logs(tmp_path)
    c.close()
    assert c.number == 3
