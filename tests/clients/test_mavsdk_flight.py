"""MAVSDK-Python 4.x (ctypes binding to the C++ core) flying sitl: connection and identity,
health flags, arm, take-off, goto_location, return_to_launch, land, offboard position control.

MAVSDK talks to us as to ArduPilot: takeoff/goto/offboard switch to GUIDED first, its
FlightMode decodes GUIDED as OFFBOARD and LOITER as HOLD (MAVLINK_COMPAT §2.5, §2.7)."""
import math

import pytest

pytest.importorskip("mavsdk")
from mavsdk import Autopilot, Vehicle  # noqa: E402
from mavsdk.plugins.offboard import Offboard, PositionNedYaw  # noqa: E402
from mavsdk.plugins.telemetry import FlightMode, LandedState  # noqa: E402

from tests.clients.helpers import M, horiz_dist_m, offset_latlon  # noqa: E402

pytestmark = pytest.mark.sitl

COPTER_GUIDED, COPTER_LOITER, COPTER_RTL, COPTER_LAND, COPTER_BRAKE = 4, 5, 6, 9, 17


def _on_ground_disarmed(d) -> bool:
    t = d.telemetry
    return (not t.armed() and t.landed_state() == LandedState.ON_GROUND
            and not d.obs.armed())


def test_connect_identity_and_all_health_flags(drone):
    s = drone.system
    assert s.is_connected() and s.has_autopilot()
    assert s.autopilot_type() == Autopilot.ARDUPILOT
    assert s.vehicle_type() == Vehicle.MULTICOPTER
    assert s.get_system_id() == drone.rig.sitl.sysid
    drone.wait_ready()
    h = drone.telemetry.health()
    assert all([h.is_gyrometer_calibration_ok, h.is_accelerometer_calibration_ok,
                h.is_magnetometer_calibration_ok, h.is_local_position_ok,
                h.is_global_position_ok, h.is_home_position_ok, h.is_armable])
    assert drone.telemetry.flight_mode() == FlightMode.STABILIZED     # ArduCopter STABILIZE
    assert not drone.telemetry.armed() and not drone.telemetry.in_air()
    drone.wait(lambda: not math.isnan(drone.telemetry.position().latitude_deg)
               and not math.isnan(drone.telemetry.home().latitude_deg), "position and home",
               wall_s=10)
    home, pos = drone.telemetry.home(), drone.telemetry.position()
    assert horiz_dist_m(home.latitude_deg, home.longitude_deg, pos.latitude_deg,
                        pos.longitude_deg) < 0.5
    assert abs(pos.relative_altitude_m) < 0.3
    assert drone.rig.stop() == 0


def test_takeoff_goto_location_and_return_to_launch(drone):
    drone.wait_ready()
    # RTL climbs to RTL_ALT (default 15 m) before it returns: keep the flight short
    drone.param.set_param_float("RTL_ALT", 800.0)
    drone.param.set_param_int("RTL_LOIT_TIME", 1000)
    drone.obs.pump()
    home_n, home_e, _ = drone.obs.pos()
    drone.action.set_takeoff_altitude(5.0)
    assert drone.action.get_takeoff_altitude() == pytest.approx(5.0)
    drone.action.arm()
    drone.wait(lambda: drone.telemetry.armed() and drone.obs.armed(), "armed", wall_s=10)
    drone.action.takeoff()
    drone.wait(lambda: abs(drone.telemetry.position().relative_altitude_m - 5.0) < 0.3
               and drone.telemetry.in_air(), "take-off to 5 m", sim_s=40)
    assert drone.telemetry.flight_mode() == FlightMode.OFFBOARD       # = ArduCopter GUIDED
    # the observer's own link: its copy of the heartbeat may come a moment after MAVSDK's
    drone.wait(lambda: drone.obs.mode() == COPTER_GUIDED, "GUIDED seen by the observer", wall_s=5)
    assert abs(drone.obs.rel_alt() - 5.0) < 0.4                        # the vehicle agrees

    home = drone.telemetry.home()
    lat, lon = offset_latlon(home.latitude_deg, home.longitude_deg, 20.0, 10.0)
    amsl = home.absolute_altitude_m + 7.0
    drone.action.goto_location(lat, lon, amsl, math.nan)

    def arrived():
        p = drone.telemetry.position()
        return (horiz_dist_m(lat, lon, p.latitude_deg, p.longitude_deg) < 1.0
                and abs(p.absolute_altitude_m - amsl) < 1.0)
    drone.wait(arrived, "goto_location arrival within 1 m", sim_s=60)
    n, e, _ = drone.obs.pos()
    assert math.hypot(n - home_n - 20.0, e - home_e - 10.0) < 1.5   # LOCAL_POSITION_NED agrees

    drone.action.return_to_launch()
    drone.wait(lambda: drone.telemetry.flight_mode() == FlightMode.RETURN_TO_LAUNCH,
               "RTL mode", wall_s=10)
    # the observer's own link: its copy of the heartbeat may come a moment after MAVSDK's
    drone.wait(lambda: drone.obs.mode() == COPTER_RTL, "RTL seen by the observer", wall_s=5)
    drone.wait(lambda: _on_ground_disarmed(drone), "RTL landed and disarmed", sim_s=120)
    p = drone.telemetry.position()
    assert horiz_dist_m(home.latitude_deg, home.longitude_deg, p.latitude_deg,
                        p.longitude_deg) < 1.0
    assert abs(p.relative_altitude_m) < 0.5
    assert drone.rig.stop() == 0


def test_land_from_a_hover(drone):
    drone.takeoff(4.0)
    drone.action.land()
    drone.wait(lambda: drone.telemetry.flight_mode() == FlightMode.LAND, "LAND mode", wall_s=10)
    # the observer's own link: its copy of the heartbeat may come a moment after MAVSDK's
    drone.wait(lambda: drone.obs.mode() == COPTER_LAND, "LAND seen by the observer", wall_s=5)
    drone.wait(lambda: drone.telemetry.landed_state() in (LandedState.LANDING,
                                                          LandedState.ON_GROUND),
               "landing", wall_s=10)
    drone.wait(lambda: _on_ground_disarmed(drone), "landed and auto-disarmed", sim_s=60)
    assert abs(drone.telemetry.position().relative_altitude_m) < 0.5
    assert drone.rig.stop() == 0


def test_offboard_position_ned_moves_10_m_and_stops_in_hold(drone):
    drone.takeoff(5.0)
    off = Offboard(drone.system)
    pv = drone.telemetry.position_velocity_ned().position
    yaw = drone.telemetry.attitude_euler().yaw_deg
    n0, e0, d0 = pv.north_m, pv.east_m, pv.down_m
    off.set_position_ned(PositionNedYaw(n0, e0, d0, yaw))       # a setpoint before start()
    off.start()
    assert off.is_active()
    drone.wait(lambda: drone.obs.mode() == COPTER_GUIDED, "GUIDED (MAVSDK offboard)", wall_s=10)
    assert drone.telemetry.flight_mode() == FlightMode.OFFBOARD

    target = (n0 + 10.0, e0, d0)
    off.set_position_ned(PositionNedYaw(*target, yaw))

    def arrived():
        p = drone.telemetry.position_velocity_ned().position
        return math.dist((p.north_m, p.east_m, p.down_m), target) < 1.0
    drone.wait(arrived, "offboard arrival within 1 m", sim_s=40)
    # the vehicle's own LOCAL_POSITION_NED agrees, and it stays there
    drone.wait(lambda: math.dist(drone.obs.pos(), target) < 0.3, "settled on target", sim_s=20)

    off.stop()
    assert not off.is_active()
    drone.wait(lambda: drone.telemetry.flight_mode() == FlightMode.HOLD, "HOLD after stop",
               wall_s=10)
    # MAVSDK 4 puts an ArduCopter into BRAKE for "Hold" (observed); older cores used LOITER
    # (the observer listens on another link: its heartbeat may arrive a moment after MAVSDK's)
    drone.wait(lambda: drone.obs.mode() in (COPTER_BRAKE, COPTER_LOITER), "BRAKE/LOITER seen by"
               " the observer", wall_s=5)
    drone.wait(lambda: math.dist(drone.obs.pos(), target) < 1.0, "holding position", sim_s=3)
    drone.action.land()
    drone.wait(lambda: _on_ground_disarmed(drone), "landed", sim_s=60)
    assert drone.rig.stop() == 0


def test_goto_location_yaw(drone):
    drone.takeoff(5.0)
    home = drone.telemetry.home()
    lat, lon = offset_latlon(home.latitude_deg, home.longitude_deg, 0.0, 10.0)
    drone.action.goto_location(lat, lon, home.absolute_altitude_m + 5.0, 90.0)
    drone.wait(lambda: horiz_dist_m(lat, lon, drone.telemetry.position().latitude_deg,
                                    drone.telemetry.position().longitude_deg) < 1.0,
               "goto arrival", sim_s=40)
    drone.wait(lambda: abs(drone.obs.last["ATTITUDE"].yaw - math.radians(90.0)) < math.radians(5),
               "yaw 90 deg (vehicle ATTITUDE)", sim_s=10)
    assert abs(drone.telemetry.attitude_euler().yaw_deg - 90.0) < 5.0
    assert drone.rig.stop() == 0
