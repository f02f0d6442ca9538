"""MAVProxy 1.8 (interactive, commands typed into its stdin) flying sitl: mode changes, arm,
take-off and land, parameters. A passive pymavlink observer on a second --mavlink link checks
what the vehicle really did."""
import re

import pytest

from tests.clients.helpers import M, wait_for

pytestmark = pytest.mark.sitl

STABILIZE, ALT_HOLD, GUIDED, LOITER, LAND = 0, 2, 4, 5, 9


def _started(rig, mavproxy_factory):
    mp = mavproxy_factory(rig)
    mp.expect(rf"Detected vehicle {rig.sitl.sysid}:1", timeout=30)
    return mp


def test_mavproxy_modes_arm_takeoff_and_land(rig_factory, mavproxy_factory):
    rig = rig_factory(speedup=0)
    obs = rig.obs
    mp = _started(rig, mavproxy_factory)
    wait_for(obs.prearm_ok, "pre-arm checks pass", obs=obs, sim_s=120, wall_s=60)

    for name, number in (("GUIDED", GUIDED), ("LOITER", LOITER), ("ALT_HOLD", ALT_HOLD),
                         ("GUIDED", GUIDED)):
        mark = mp.send(f"mode {name}")
        mp.expect(r"DO_SET_MODE: ACCEPTED", mark)
        mp.expect(rf"^Mode {name}$", mark)          # MAVProxy's own line, from the heartbeat
        wait_for(lambda: obs.mode() == number, f"heartbeat custom_mode {number}", obs=obs,
                 wall_s=10)
    mp.expect(r"AP: Mode GUIDED")                      # the vehicle's STATUSTEXT, relayed
    #                                                  (may come after MAVProxy's own line)

    mark = mp.send("arm throttle")
    mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", mark)
    mp.expect(r"^ARMED$", mark)
    wait_for(obs.armed, "armed heartbeat", obs=obs, wall_s=10)

    mark = mp.send("takeoff 5")
    mp.expect(r"NAV_TAKEOFF: ACCEPTED", mark)
    wait_for(lambda: abs(obs.rel_alt() - 5.0) < 0.3
             and obs.landed_state() == M.MAV_LANDED_STATE_IN_AIR,
             "relative altitude 5 m (observer)", obs=obs, sim_s=40, wall_s=60)
    wait_for(lambda: abs(-obs.pos()[2] - 5.0) < 0.3, "LOCAL_POSITION_NED z", obs=obs, sim_s=5)

    mark = mp.send("mode LAND")
    mp.expect(r"^Mode LAND$", mark)
    wait_for(lambda: obs.mode() == LAND, "LAND", obs=obs, wall_s=10)
    wait_for(lambda: not obs.armed() and obs.landed_state() == M.MAV_LANDED_STATE_ON_GROUND,
             "landed and auto-disarmed", obs=obs, sim_s=60, wall_s=60)
    mp.expect(r"^DISARMED$", mark, timeout=10)
    assert abs(obs.rel_alt()) < 0.5

    mp.close()
    assert not mp.group_alive(), "MAVProxy's process group survived"
    assert (mp.cwd / "mav.tlog").stat().st_size > 0     # MAVProxy wrote into its cwd
    assert rig.stop() == 0


def test_mavproxy_param_show_set_and_refused_set(rig_factory, mavproxy_factory):
    rig = rig_factory(speedup=0)
    obs = rig.obs
    mp = _started(rig, mavproxy_factory)
    m = mp.expect(r"Received (\d+) parameters", timeout=45)
    assert int(m.group(1)) > 40

    mark = mp.send("param show WPNAV_SPEED")
    mp.expect(r"^WPNAV_SPEED\s+500(\.0+)?\s*$", mark)

    mark = mp.send("param set WPNAV_SPEED 600")
    wait_for(lambda: obs.read_param("WPNAV_SPEED") == 600.0, "vehicle WPNAV_SPEED 600", obs=obs,
             wall_s=10)
    mark = mp.send("param show WPNAV_SPEED")
    mp.expect(r"^WPNAV_SPEED\s+600(\.0+)?\s*$", mark)

    mark = mp.send("param set ANGLE_MAX 99999")
    mp.expect(r"AP: Param: ANGLE_MAX.*out of range", mark)         # the vehicle's STATUSTEXT
    mp.expect(r"Failed to set ANGLE_MAX", mark)                     # MAVProxy saw it refused
    assert obs.read_param("ANGLE_MAX") == 3000.0
    mark = mp.send("param show ANGLE_MAX")
    mp.expect(r"^ANGLE_MAX\s+3000(\.0+)?\s*$", mark)

    mp.close()
    assert not mp.group_alive()
    parm = list(mp.cwd.glob("mav_*_1.parm")) + list(mp.cwd.glob("mav.parm"))  # mav.parm: sysid 1
    assert parm and re.search(r"^WPNAV_SPEED\s+500", parm[0].read_text(), re.M)  # fetch-time copy
    assert rig.stop() == 0
    text = (rig.sitl.state_dir / "params.parm").read_text()
    assert re.search(r"^WPNAV_SPEED\s+600\b", text, re.M)
    assert re.search(r"^ANGLE_MAX\s+3000\b", text, re.M) or "ANGLE_MAX" not in text
