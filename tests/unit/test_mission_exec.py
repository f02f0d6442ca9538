"""AUTO mission execution in closed loop (one process): the items of the issue's list."""
import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.commander import mission_exec as mx
from autopilot.mission.items import (FRAME_GLOBAL_RELATIVE_ALT_INT, FRAME_MISSION, MissionItem)
from autopilot.vehicle_api import CopterMode, MavResult
from sitl.airframe import load_airframe
from sitl.geo import ned_to_geodetic

NAN = math.nan


def _items(loop, spec):
    """spec: list of (command, (n, e, alt_rel) or None, p1, p2, p3, p4)."""
    o = loop.ap.origin
    out = [MissionItem(0, 0, 16, 1, 1, 0, 0, 0, 0, int(o.lat_deg * 1e7), int(o.lon_deg * 1e7),
                       o.alt_amsl_m)]
    for i, (cmd, pos, p1, p2, p3, p4) in enumerate(spec, 1):
        if pos is None:
            out.append(MissionItem(i, FRAME_MISSION, cmd, 0, 1, p1, p2, p3, p4, 0, 0, 0.0))
        else:
            lat, lon, _ = ned_to_geodetic(o, pos[0], pos[1], 0.0)
            out.append(MissionItem(i, FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, p1, p2, p3, p4,
                                   int(round(lat * 1e7)), int(round(lon * 1e7)), pos[2]))
    return out


@pytest.fixture()
def loop():
    L = OfflineLoop(load_airframe("os4"))
    L.run_for(0.5)
    return L


def _fly(loop, spec, seconds, track=None):
    loop.ap.missions.replace(0, _items(loop, spec))
    c = loop.commander
    assert c.set_mode(CopterMode.GUIDED).result == MavResult.ACCEPTED
    assert c.arm().result == MavResult.ACCEPTED
    assert c.mission_start(0, 0).result == MavResult.ACCEPTED
    assert c.mode == CopterMode.AUTO
    reached = []

    def each(f, L):
        reached.extend(L.commander.drain_mission_reached())
        if track is not None:
            track.append((f.time_s, f.pos_ned_m, L.commander.mission.seq))
    loop.run_for(seconds, each)
    return reached


def test_takeoff_waypoints_and_land_complete_the_mission(loop):
    spec = [(22, None, 0, 0, 0, NAN),                       # takeoff to z (alt in item z)
            (16, (20.0, 0.0, 6.0), 0, 0, 0, NAN),            # pass-through waypoint
            (16, (20.0, 15.0, 8.0), 2.0, 1.0, 0, NAN),       # hold 2 s, radius 1 m
            (21, (0.0, 15.0, 0.0), 0, 0, 0, NAN)]            # land there
    items = _items(loop, spec)
    items[1] = MissionItem(1, FRAME_GLOBAL_RELATIVE_ALT_INT, 22, 0, 1, 0, 0, 0, NAN, 0, 0, 6.0)
    loop.ap.missions.replace(0, items)
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    assert c.mission_start(0, 0).result == 0
    reached, track = [], []
    loop.run_for(80.0, lambda f, L: (reached.extend(c.drain_mission_reached()),
                                     track.append(f.pos_ned_m)))
    assert reached == [1, 2, 3, 4]
    assert c.mission.state == mx.COMPLETE and not c.armed
    f = loop.frame
    assert math.hypot(f.pos_ned_m[0] - 0.0, f.pos_ned_m[1] - 15.0) < 0.5
    assert max(-p[2] for p in track) == pytest.approx(8.09, abs=0.3)


def test_jump_loiter_turns_speed_and_rtl(loop):
    spec = [(22, None, 0, 0, 0, NAN),
            (178, None, 1, 2.0, -1, 0),                      # DO_CHANGE_SPEED 2 m/s
            (16, (10.0, 0.0, 5.0), 0, 0, 0, NAN),
            (177, None, 3, 1, 0, 0),                         # DO_JUMP to 3, once more
            (18, (10.0, 10.0, 5.0), 1, 0, 4.0, 0),           # 1 turn, radius 4 m
            (20, None, 0, 0, 0, 0)]                          # RTL
    items = _items(loop, spec)
    items[1] = MissionItem(1, FRAME_GLOBAL_RELATIVE_ALT_INT, 22, 0, 1, 0, 0, 0, NAN, 0, 0, 5.0)
    loop.ap.missions.replace(0, items)
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.mission_start(0, 0)
    reached, speeds, dists = [], [], []

    def each(f, L):
        reached.extend(c.drain_mission_reached())
        if c.mission.seq == 5 and c.mission.leg is not None and c.mission.leg.arrived_t:
            dists.append(math.hypot(f.pos_ned_m[0] - 10.0, f.pos_ned_m[1] - 10.0))
        if c.mission.seq == 3:
            speeds.append(math.hypot(*f.vel_ned_m_s[:2]))
    loop.run_for(150.0, each)
    assert reached.count(3) == 2                              # the jump repeated item 3 once
    assert max(speeds) < 2.0 * 1.05                           # DO_CHANGE_SPEED applied
    assert dists and max(abs(d - 4.0) for d in dists) < 0.5   # flew the 4 m circle
    assert c.mission.state == mx.COMPLETE and not c.armed
    assert math.hypot(*loop.frame.pos_ned_m[:2]) < 0.5        # RTL brought it home


def test_mode_change_pauses_and_auto_resumes(loop):
    spec = [(22, None, 0, 0, 0, NAN), (16, (30.0, 0.0, 5.0), 0, 0, 0, NAN),
            (19, (30.0, 0.0, 5.0), 3.0, 0, 0, NAN)]
    items = _items(loop, spec)
    items[1] = MissionItem(1, FRAME_GLOBAL_RELATIVE_ALT_INT, 22, 0, 1, 0, 0, 0, NAN, 0, 0, 5.0)
    loop.ap.missions.replace(0, items)
    c = loop.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    c.mission_start(0, 0)
    loop.run_for(8.0)
    assert c.mission.seq == 2
    c.set_mode(CopterMode.LOITER)
    assert c.mission.state == mx.PAUSED
    x_pause = loop.frame.pos_ned_m[0]
    loop.run_for(5.0)
    assert abs(loop.frame.pos_ned_m[0] - x_pause) < 6.0       # braked to a stop (v^2/2a = 5 m)
    assert c.set_mode(CopterMode.AUTO).result == 0
    assert c.mission.state == mx.ACTIVE
    loop.run_for(25.0)
    assert c.mission.state == mx.COMPLETE
    assert abs(loop.frame.pos_ned_m[0] - 30.0) < 0.5


def test_set_current_and_bad_requests(loop):
    loop.ap.missions.replace(0, _items(loop, [(16, (5.0, 0.0, 5.0), 0, 0, 0, NAN)]))
    c = loop.commander
    assert c.mission_set_current(1).result == 0
    assert c.mission_set_current(7).result == MavResult.DENIED
    assert c.mission_set_current(NAN).result == MavResult.DENIED
    assert c.mission_start(9, 0).result == MavResult.DENIED
    loop.ap.missions.clear(0)
    assert c.set_mode(CopterMode.AUTO).result == MavResult.DENIED
    assert c.mission.state == mx.NO_MISSION


def test_biotetra_flies_the_example_attitude_mission():
    """gcs_scripts/examples/biotetra_attitude.plan in closed loop (full-pose controller, tilt
    allocator, simbridge physics): DO_MOUNT_CONTROL sets the body attitude per waypoint."""
    from pathlib import Path
    from gcs_scripts.plan_files import read_any
    from sitl.geometry import quat_to_euler
    repo = Path(__file__).resolve().parents[2]
    plan = read_any(repo / "gcs_scripts" / "examples" / "biotetra_attitude.plan")[0]
    L = OfflineLoop(load_airframe("biotetra"))
    L.run_for(0.5)
    L.ap.missions.replace(0, [MissionItem(i.seq, i.frame, i.command, i.current,
                                          i.autocontinue, *i.params, i.x, i.y, i.z)
                              for i in plan])
    c = L.commander
    c.set_mode(CopterMode.GUIDED)
    c.arm()
    assert c.mission_start(0, 0).result == MavResult.ACCEPTED
    reached, last_in = [], {}

    def each(f, L):
        reached.extend(c.drain_mission_reached())
        last_in[c.mission.seq] = (f.pos_ned_m, quat_to_euler(f.q_ned_frd))
    L.run_for(60.0, each)
    assert reached == list(range(1, 8)) and c.mission.state == mx.COMPLETE and not c.armed
    deg = [math.degrees(a) for a in last_in[3][1]]             # end of the 5 s hold, 10 m N
    assert deg[:2] == pytest.approx([0.0, 30.0], abs=1.0)
    assert abs(deg[2]) < 5.0                     # faces the waypoint (from where the leg began)
    assert math.dist(last_in[3][0][:2], (10.0, 0.0)) < 0.3
    deg = [math.degrees(a) for a in last_in[5][1]]             # 10 m N, 10 m E
    assert deg == pytest.approx([-45.0, 0.0, 90.0], abs=1.0)
    assert math.dist(last_in[5][0][:2], (10.0, 10.0)) < 0.3
    r, p, _ = quat_to_euler(L.frame.q_ned_frd)                  # landed level at home
    assert abs(math.degrees(r)) < 2.0 and abs(math.degrees(p)) < 2.0
    assert math.hypot(*L.frame.pos_ned_m[:2]) < 0.5
