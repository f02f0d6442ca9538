"""Issue #10's plant in the whole SITL (two processes, MAVLink only): `hexarm_ideal` (truth
state, the hexarm controller) is a HEXAROTOR that arms on its tall gear with the arm hanging,
takes off in GUIDED, holds its hover with LOCAL_POSITION_NED (the system CoM) on the target,
the joint-torque channels (SERVO_OUTPUT_RAW 7, 8, 1-based) carrying the controller's torques
around 1500 us. (Landing is not part of it yet: the hexarm controller re-plans a rest-to-rest
profile for LAND's moving altitude target every step, so the descent crawls at ~2 mm/s; see
ARM_INTERFACE.md, arm-plant 23:45.)"""
import math

import pytest

from gcs_scripts.client import M

pytestmark = pytest.mark.sitl


def test_hexarm_ideal_arms_takes_off_and_holds_hover(sitl_factory):
    s, g = sitl_factory(airframe="hexarm_ideal")
    hb = g.heartbeat() or g.m.wait_heartbeat(timeout=10)
    assert hb.type == M.MAV_TYPE_HEXAROTOR
    g.set_rate(M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, 20)
    g.wait(lambda: "LOCAL_POSITION_NED" in g.last, sim_s=5, what="LOCAL_POSITION_NED")
    z0 = g.pos()[2]
    assert z0 == pytest.approx(-0.55, abs=0.02)          # the CoM on the ground, not the base
    g.takeoff(3.0, tol=0.1)            # NAV_TAKEOFF: 3 m above home (the CoM), passes 3 m up
    g.sleep_sim(4.0)                                      # settle (ARM_MOVE_T profile ends)
    errs, pwm = [], []
    t_end = g.t_sim + 5.0
    while g.t_sim < t_end:
        g.pump(0.05)
        p = g.pos()
        errs.append(math.dist(p, (0.0, 0.0, z0 - 3.0)))
        so = g.last.get("SERVO_OUTPUT_RAW")
        if so is not None:
            pwm.append((so.servo7_raw, so.servo8_raw))
    print(f"hexarm_ideal hover: max CoM error {max(errs) * 1000:.2f} mm over 5 s")
    assert max(errs) < 0.02
    assert pwm and all(1400 <= a <= 1600 and 1400 <= b <= 1600 for a, b in pwm)
