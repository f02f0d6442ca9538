"""MAVSDK-Python MissionRaw against sitl: upload/download of an ArduPilot-style mission (home at
seq 0: MAVSDK's Mission plugin has no home handling for ArduPilot, MissionRaw is the way) and
flying it in AUTO: take-off, two waypoints, RTL, landed and disarmed at home."""
import math

import pytest

pytest.importorskip("mavsdk")
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw  # noqa: E402
from mavsdk.plugins.telemetry import LandedState  # noqa: E402

from tests.clients.helpers import M, horiz_dist_m, offset_latlon  # noqa: E402

pytestmark = pytest.mark.sitl

REL = M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
WPS = [(15.0, 0.0), (15.0, 15.0)]        # north, east metres from home
ALT = 5.0


def _mission(home) -> list:
    """seq 0 = home (ArduPilot keeps it there), take-off, two waypoints, RTL."""
    def item(seq, frame, cmd, x=0, y=0, z=0.0, current=0, p1=0.0):
        return MissionItem(seq, frame, cmd, current, 1, p1, 0.0, 0.0, 0.0, x, y, z,
                           M.MAV_MISSION_TYPE_MISSION)
    items = [item(0, M.MAV_FRAME_GLOBAL, M.MAV_CMD_NAV_WAYPOINT, int(home.latitude_deg * 1e7),
                  int(home.longitude_deg * 1e7), home.absolute_altitude_m, current=1),
             item(1, REL, M.MAV_CMD_NAV_TAKEOFF, int(home.latitude_deg * 1e7),
                  int(home.longitude_deg * 1e7), ALT)]
    for n, e in WPS:
        lat, lon = offset_latlon(home.latitude_deg, home.longitude_deg, n, e)
        items.append(item(len(items), REL, M.MAV_CMD_NAV_WAYPOINT, round(lat * 1e7),
                          round(lon * 1e7), ALT))
    items.append(item(len(items), M.MAV_FRAME_MISSION, M.MAV_CMD_NAV_RETURN_TO_LAUNCH))
    return items


def test_mission_raw_upload_and_download_round_trip(drone):
    drone.wait_ready()
    mr = MissionRaw(drone.system)
    items = _mission(drone.telemetry.home())
    mr.upload_mission(items)
    got = mr.download_mission()
    assert len(got) == len(items)
    for a, b in zip(items[1:], got[1:]):              # seq 0 is the vehicle's own home
        assert (b.seq, b.command, b.frame) == (a.seq, a.command, a.frame)
        assert abs(b.x - a.x) <= 1 and abs(b.y - a.y) <= 1 and b.z == pytest.approx(a.z, abs=0.01)
    assert got[0].command == M.MAV_CMD_NAV_WAYPOINT
    assert drone.rig.stop() == 0


def test_mission_raw_fly_auto_and_rtl(drone):
    drone.wait_ready()
    drone.param.set_param_float("RTL_ALT", 600.0)
    drone.param.set_param_int("RTL_LOIT_TIME", 1000)
    mr = MissionRaw(drone.system)
    home = drone.telemetry.home()
    mr.upload_mission(_mission(home))
    drone.action.arm()
    mr.start_mission()
    drone.wait(lambda: drone.obs.mode() == 3, "AUTO", wall_s=10)
    targets = [offset_latlon(home.latitude_deg, home.longitude_deg, n, e) for n, e in WPS]
    closest = [math.inf] * len(targets)

    def track():
        p = drone.telemetry.position()
        for i, (lat, lon) in enumerate(targets):
            closest[i] = min(closest[i], horiz_dist_m(lat, lon, p.latitude_deg, p.longitude_deg))
        return all(c < 2.0 for c in closest)
    drone.wait(track, "both waypoints passed within 2 m", sim_s=120)
    drone.wait(lambda: not drone.telemetry.armed()
               and drone.telemetry.landed_state() == LandedState.ON_GROUND,
               "mission RTL landed and disarmed", sim_s=120)
    assert mr.is_mission_finished()
    prog = mr.mission_progress()
    assert prog.total == len(WPS) + 3 and prog.current == prog.total
    p = drone.telemetry.position()
    assert horiz_dist_m(home.latitude_deg, home.longitude_deg, p.latitude_deg,
                        p.longitude_deg) < 1.5
    assert drone.rig.stop() == 0
