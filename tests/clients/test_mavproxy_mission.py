"""MAVProxy `wp load` of a QGC WPL 110 file, `wp list`, and flying it in AUTO (armed in GUIDED,
then `mode AUTO`): take-off, two waypoints, RTL, landed and disarmed at home."""
import math

import pytest

from tests.clients.helpers import M, horiz_dist_m, offset_latlon, wait_for

pytestmark = pytest.mark.sitl

AUTO, GUIDED = 3, 4
WPS = [(15.0, 0.0), (15.0, 15.0)]
ALT = 5.0


def _write_wpl(path, lat0, lon0, alt0) -> int:
    """QGC WPL 110: seq current frame command p1 p2 p3 p4 x(lat) y(lon) z autocontinue."""
    rows = [(0, 1, M.MAV_FRAME_GLOBAL, M.MAV_CMD_NAV_WAYPOINT, lat0, lon0, alt0),
            (1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_TAKEOFF, 0.0, 0.0, ALT)]
    for n, e in WPS:
        lat, lon = offset_latlon(lat0, lon0, n, e)
        rows.append((len(rows), 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT,
                     lat, lon, ALT))
    rows.append((len(rows), 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_RETURN_TO_LAUNCH,
                 0.0, 0.0, 0.0))
    lines = ["QGC WPL 110"]
    for seq, cur, frame, cmd, lat, lon, alt in rows:
        lines.append("\t".join([str(seq), str(cur), str(frame), str(cmd), "0", "0", "0", "0",
                                f"{lat:.8f}", f"{lon:.8f}", f"{alt:.3f}", "1"]))
    path.write_text("\n".join(lines) + "\n")
    return len(rows)


def _home(obs):
    wait_for(lambda: "HOME_POSITION" in obs.last, "HOME_POSITION", obs=obs, sim_s=60, wall_s=30)
    h = obs.last["HOME_POSITION"]
    return h.latitude / 1e7, h.longitude / 1e7, h.altitude / 1000.0


def _load(rig, mavproxy_factory, tmp_path):
    obs = rig.obs
    mp = mavproxy_factory(rig)
    mp.expect(rf"Detected vehicle {rig.sitl.sysid}:1", timeout=30)
    mp.expect(r"Received \d+ parameters", timeout=45)
    lat0, lon0, alt0 = _home(obs)
    wpl = tmp_path / "mission.txt"
    n = _write_wpl(wpl, lat0, lon0, alt0)
    mark = mp.send(f"wp load {wpl}")
    mp.expect(rf"Loaded {n} waypoints from", mark)
    mp.expect(rf"Sent all {n} waypoints", mark, timeout=20)
    return mp, n, (lat0, lon0, alt0)


def test_mavproxy_wp_load_and_list(rig_factory, mavproxy_factory, tmp_path):
    rig = rig_factory(speedup=0)
    mp, n, _ = _load(rig, mavproxy_factory, tmp_path)
    mark = mp.send("wp list")
    mp.expect(rf"Saved {n} waypoints to", mark, timeout=20)
    # MAVProxy prints one "seq cur frame cmd ..." row per downloaded item
    out = mp.output(mark)
    assert f"{M.MAV_CMD_NAV_TAKEOFF}" in out and f"{M.MAV_CMD_NAV_RETURN_TO_LAUNCH}" in out
    mp.close()
    assert not mp.group_alive()
    assert rig.stop() == 0


def test_mavproxy_wp_load_and_fly_auto(rig_factory, mavproxy_factory, tmp_path):
    rig = rig_factory(speedup=0)
    obs = rig.obs
    mp, n, (lat0, lon0, _) = _load(rig, mavproxy_factory, tmp_path)
    mark = mp.send("param set RTL_ALT 600")
    mark = mp.send("param set RTL_LOIT_TIME 1000")
    wait_for(obs.prearm_ok, "pre-arm checks pass", obs=obs, sim_s=120, wall_s=60)
    mark = mp.send("mode GUIDED")
    wait_for(lambda: obs.mode() == GUIDED, "GUIDED", obs=obs, wall_s=10)
    mark = mp.send("arm throttle")
    wait_for(obs.armed, "armed", obs=obs, wall_s=10)
    mark = mp.send("mode AUTO")
    mp.expect(r"DO_SET_MODE: ACCEPTED", mark)
    wait_for(lambda: obs.mode() == AUTO, "AUTO", obs=obs, wall_s=10)

    targets = [offset_latlon(lat0, lon0, n_, e_) for n_, e_ in WPS]
    closest = [math.inf] * len(targets)

    def track():
        gp = obs.last["GLOBAL_POSITION_INT"]
        for i, (lat, lon) in enumerate(targets):
            closest[i] = min(closest[i], horiz_dist_m(lat, lon, gp.lat / 1e7, gp.lon / 1e7))
        return all(c < 2.0 for c in closest)
    wait_for(track, "both waypoints passed within 2 m", obs=obs, sim_s=120, wall_s=90)
    wait_for(lambda: not obs.armed() and obs.landed_state() == M.MAV_LANDED_STATE_ON_GROUND,
             "mission RTL landed and disarmed", obs=obs, sim_s=120, wall_s=90)
    gp = obs.last["GLOBAL_POSITION_INT"]
    assert horiz_dist_m(lat0, lon0, gp.lat / 1e7, gp.lon / 1e7) < 1.5
    mp.close()
    assert not mp.group_alive()
    assert rig.stop() == 0
