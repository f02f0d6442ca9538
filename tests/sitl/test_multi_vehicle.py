"""`sitl --count 3` (issue #14 item 1): three vehicle pairs from one launcher, system ids
I+1..I+3, homes 5 m apart eastwards, each with its own parameters, mission and state dir. One
pymavlink script flies two of them through their own listening links, MAVProxy (`vehicle N`)
flies the third over the link all three share (QGroundControl's 14550 in a default launch); a
passive observer on that shared link tells them apart by system id. Killing one vehicle's
autopilot is reported by its id while the others fly on; the launcher then exits 1."""
from __future__ import annotations

import math
import os
import signal
import time

import pytest

from gcs_scripts.client import M, Vehicle
from gcs_scripts.plan_files import PlanItem
from sitl.geo import DEFAULT_HOME, geodetic_to_ned
from sitl.slots import descendants, pids_alive
from sitl.testing import SitlProcess, claim_block, free_udp_port
from tests.clients.helpers import MavProxy, wait_for

pytestmark = pytest.mark.sitl

COUNT = 3
GUIDED = 4


def _mission(n_wp: int, lat0: float, lon0: float) -> list[PlanItem]:
    """Home, a take-off and n_wp waypoints north of (lat0, lon0)."""
    items = [PlanItem(0, M.MAV_FRAME_GLOBAL, M.MAV_CMD_NAV_WAYPOINT, 0, 1, (0, 0, 0, 0),
                      int(lat0 * 1e7), int(lon0 * 1e7), DEFAULT_HOME.alt_amsl_m),
             PlanItem(1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_TAKEOFF, 0, 1,
                      (0, 0, 0, 0), 0, 0, 5.0)]
    for i in range(n_wp):
        items.append(PlanItem(2 + i, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_WAYPOINT, 0,
                              1, (0, 0, 0, 0), int((lat0 + 1e-4 * (i + 1)) * 1e7),
                              int(lon0 * 1e7), 5.0 + i))
    return items


def _autopilot_pid(launcher_pid: int, instance: int) -> int:
    for pid in descendants(launcher_pid):
        try:
            cmd = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        if b"autopilot.cli" in cmd and cmd[cmd.index(b"--instance") + 1] == str(instance).encode():
            return pid
    raise AssertionError(f"no autopilot process of instance {instance}")


def test_count_three_vehicles_flown_by_one_script_and_mavproxy(tmp_path):
    slots = claim_block(COUNT)
    base = slots[0].instance
    sysids = [base + 1 + k for k in range(COUNT)]
    obs_port, mp_port = free_udp_port(), free_udp_port()
    obs = Vehicle(f"udpin:127.0.0.1:{obs_port}", source_system=251, source_component=191)
    # vehicle k listens on udpin P + 10 k: the k-th claimed slot's first ground-station port
    listen = slots[0].gcs_port(0)
    # paced: as fast as possible, three vehicles stream faster than one Python client per
    # vehicle parses on 2 busy cores; its socket overflows and drops heartbeats at random
    sitl = SitlProcess(tmp_path, instance=base, speedup=4, links=[obs_port, mp_port],
                       mavlink_urls=[f"udpin:127.0.0.1:{listen}"], extra=["--count", str(COUNT)])
    clients: list[Vehicle] = []
    mp = None
    children: list[int] = []
    try:
        sitl.wait_ready(timeout=90)
        children = descendants(sitl.proc.pid)
        assert len(children) >= 2 * COUNT          # a simbridge and an autopilot per vehicle
        out = sitl.output()
        assert f"sitl: {COUNT} x os4" in out
        for k, sid in enumerate(sysids):
            assert f"vehicle {sid}: instance {base + k}" in out

        # the shared link carries all three heartbeats (as QGroundControl on 14550 sees them)
        seen: dict[int, object] = {}
        t0 = time.monotonic()
        while len(seen) < COUNT and time.monotonic() - t0 < 30:
            hb = obs.m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None and hb.get_srcComponent() == 1:
                seen[hb.get_srcSystem()] = hb
        assert sorted(seen) == sysids

        # one script, one client per vehicle on its own listening link
        for k, sid in enumerate(sysids):
            v = Vehicle(f"udpout:127.0.0.1:{slots[k].gcs_port(0)}", source_system=250,
                        wall_timeout=90.0, diagnose=True)
            clients.append(v)
            assert v.connect(timeout=30, announce=True).get_srcSystem() == sid
            v.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
            v.set_rate(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, 10)

        # own parameters and missions
        for k, v in enumerate(clients):
            v.set_param("WPNAV_SPEED", 300.0 + 100.0 * k)
            v.upload_mission(_mission(k + 1, DEFAULT_HOME.lat_deg, DEFAULT_HOME.lon_deg))

        # homes placed apart: vehicle k k*5 m east of --home (the default --offset-line 90,5)
        for k, v in enumerate(clients):
            gp = v.wait(lambda v=v: v.last.get("GLOBAL_POSITION_INT"), what="position",
                        sim_s=120)
            n, e, _ = geodetic_to_ned(DEFAULT_HOME, gp.lat / 1e7, gp.lon / 1e7, 0.0)
            assert abs(n) < 1.0 and abs(e - 5.0 * k) < 1.0, (k, n, e)

        # the script flies vehicles 1 and 2, to different heights
        for k in (0, 1):
            v = clients[k]
            v.prepare_guided()
            v.arm()
            v.command(M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, 0, 0, 3.0 + k)

        # MAVProxy picks vehicle 3 on the shared link and flies it
        mp = MavProxy(tmp_path, mp_port)
        for sid in sysids:
            mp.expect(rf"Detected vehicle {sid}:1", timeout=30)
        third = clients[2]
        third.prepare_guided()
        mark = mp.send(f"vehicle {sysids[2]}")
        mp.expect(rf"Set vehicle {sysids[2]}", mark)
        mark = mp.send("param fetch")                    # this vehicle's own table
        mp.expect(r"Received \d+ parameters", mark, timeout=45)
        mp.send("param set WPNAV_SPEED 777")
        mark = mp.send("mode GUIDED")
        mp.expect(r"DO_SET_MODE: ACCEPTED", mark)
        mark = mp.send("arm throttle")
        mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", mark)
        wait_for(third.armed, "vehicle 3 armed by MAVProxy", obs=third, wall_s=30)
        mark = mp.send("takeoff 5")
        mp.expect(r"NAV_TAKEOFF: ACCEPTED", mark)

        for k, alt in enumerate((3.0, 4.0, 5.0)):
            v = clients[k]
            v.wait(lambda v=v, alt=alt: abs(-v.pos()[2] - alt) < 0.3, what=f"vehicle {k + 1} "
                   f"at {alt} m", sim_s=60)
        assert all(v.armed() for v in clients)

        # each kept its own parameters and mission
        for k, v in enumerate(clients):
            want = 777.0 if k == 2 else 300.0 + 100.0 * k
            wait_for(lambda v=v, want=want: v.read_param("WPNAV_SPEED") == want,
                     f"vehicle {k + 1} WPNAV_SPEED {want}", obs=v, wall_s=20)
            got = v.download_mission()
            assert len(got) == k + 3
            assert [it.z for it in got[2:]] == [5.0 + i for i in range(k + 1)]
        for k in range(COUNT):
            assert (sitl.state_dir / f"os4-{base + k}" / "params.parm").exists()

        # one vehicle dies: reported by id, the others fly on
        os.kill(_autopilot_pid(sitl.proc.pid, base + 1), signal.SIGKILL)
        wait_for(lambda: f"vehicle {sysids[1]} (instance {base + 1}): autopilot exited"
                 in sitl.output(), "the launcher names the dead vehicle", wall_s=20)
        assert sitl.running()
        for k in (0, 2):
            v = clients[k]
            v.forget("HEARTBEAT")
            v.wait(lambda v=v: "HEARTBEAT" in v.last and v.armed(), what="still flying",
                   sim_s=5)
            assert abs(-v.pos()[2] - (3.0 + k)) < 0.5
    finally:
        if mp is not None:
            mp.close()
        for v in clients + [obs]:
            v.close()
        code = sitl.stop()
        for s in slots:
            s.release()
    assert code == 1          # a vehicle died during the run
    assert not pids_alive(children), "a vehicle process outlived the launcher"
