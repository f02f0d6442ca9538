"""Issue #10's plant in the whole SITL (two processes, MAVLink only): `hexarm_ideal` (truth
state, the hexarm controller) is a HEXAROTOR that arms on its tall gear with the arm hanging,
takes off in GUIDED, holds its hover with LOCAL_POSITION_NED (the system CoM) on the target,
the joint-torque channels (SERVO_OUTPUT_RAW 7, 8, 1-based) carrying the controller's torques
around 1500 us, then lands (NAV_LAND: LAND_SPEED, touchdown, disarm)."""
import math

import pytest

from gcs_scripts.client import M

pytestmark = pytest.mark.sitl


def test_hexarm_ideal_arms_takes_off_holds_hover_and_lands(sitl_factory):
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
    took = g.land(sim_s=30.0)          # 3 m at LAND_SPEED 0.5 m/s + blend + detector
    print(f"hexarm_ideal: landed and disarmed {took:.1f} s after NAV_LAND")
    assert g.pos()[2] == pytest.approx(z0, abs=0.03)
    assert took < 15.0


def test_hexarm_realistic_on_the_ekf_takes_off_hovers_and_lands(sitl_factory):
    """The realistic `hexarm` (EKF, 35 ms rotor lag, noise, 2 N m joints) over MAVLink: GUIDED
    take-off to 2 m, a 5 s hover at the GPS-EKF level (no flip), NAV_LAND (LAND_SPEED 30 cm/s)
    to disarm."""
    s, g = sitl_factory(airframe="hexarm")
    g.wait(lambda: "LOCAL_POSITION_NED" in g.last, sim_s=10, what="LOCAL_POSITION_NED")
    g.sleep_sim(2.0)
    z0 = g.pos()[2]
    g.takeoff(2.0, tol=0.3)
    g.sleep_sim(4.0)
    errs, att = [], []
    t_end = g.t_sim + 5.0
    while g.t_sim < t_end:
        g.pump(0.05)
        errs.append(math.dist(g.pos(), (0.0, 0.0, z0 - 2.0)))
        a = g.last.get("ATTITUDE")
        if a is not None:
            att.append(max(abs(a.roll), abs(a.pitch)))
    print(f"hexarm (EKF) hover: max CoM error {max(errs) * 1000:.0f} mm over 5 s, "
          f"max tilt {math.degrees(max(att)):.1f} deg")
    assert max(errs) < 0.3
    assert att and max(att) < math.radians(10.0)
    took = g.land(sim_s=30.0)
    print(f"hexarm (EKF): landed and disarmed {took:.1f} s after NAV_LAND")
    assert took < 15.0
