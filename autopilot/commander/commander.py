"""The commander: arming, flight modes, take-off/landing, guided targets -> one Setpoint per step.

Implements `VehicleApi` for the MAVLink layer. Flight logic runs in simulated time; only the
staleness of pilot sticks (a ground station's traffic) is judged in wall-clock time.

Modes (ArduCopter numbers and behaviour):
  STABILIZE  sticks -> lean angles, yaw rate, collective thrust
  ALT_HOLD   sticks -> lean angles, yaw rate; throttle stick -> climb rate, centred = hold height
  LOITER / POSHOLD  sticks -> horizontal velocity in the heading frame; centred = hold position
  GUIDED     take-off, go-to (DO_REPOSITION), streamed position/velocity/acceleration targets
             (position+velocity samples pass through unshaped: commander/full_pose.py),
             attitude targets (omnidirectional airframes: full attitude, independent of position)
  LAND       descend (LAND_SPEED below LAND_ALT_LOW), hold x/y, disarm on touchdown
  RTL        climb to RTL_ALT, return home at WPNAV_SPEED, loiter RTL_LOIT_TIME, land, disarm
  BRAKE      stop and hold position
  AUTO       fly the stored mission (commander/mission_exec.py)
"""
from __future__ import annotations

import math
import time
from collections import deque

from autopilot.commander import geofence as gf
from autopilot.commander import mission_exec as mx
from autopilot.commander.auto_mode import ACCEL_LEAD_S, AutoMixin
from autopilot.commander.failsafe_actions import FailsafeMixin
from autopilot.commander.full_pose import FullPoseMixin
from autopilot.commander.failsafe import FailsafeState
from autopilot.commander.land_detector import LandDetector
from autopilot.commander.prearm import POSITION_MODES, prearm_failures
from autopilot.commander.trajectory import ShaperLimits, TargetShaper
from autopilot.control.attitude_math import quat_to_euler, wrap_pi
from autopilot.types import (Estimate, GpsSample, LandedState, SensorFrame, Setpoint,
                             SetpointKind, Vec3)
from autopilot.vehicle_api import (CommandResult, CopterMode, MavResult, SensorHealth,
                                   VehicleStatus)
from sitl.airframe import Airframe
from sitl.geo import GeoOrigin, geodetic_to_ned, ned_to_geodetic

G = 9.80665
SUPPORTED_MODES = {CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.LOITER,
                   CopterMode.POSHOLD, CopterMode.GUIDED, CopterMode.LAND, CopterMode.RTL,
                   CopterMode.BRAKE, CopterMode.AUTO}
MAV_STATE_BOOT, MAV_STATE_STANDBY, MAV_STATE_ACTIVE, MAV_STATE_CRITICAL = 1, 3, 4, 5
STICK_TIMEOUT_WALL_S = 1.0


def _sensor_health(fence_on: bool, breached: bool, have_frame: bool, have_baro: bool,
                   gps_3d: bool, ahrs_ok: bool, prearm_ok: bool,
                   motors_ok: bool = True) -> SensorHealth:
    """SYS_STATUS sensor sets (present = enabled) for one combination of conditions."""
    present = {"GYRO", "ACCEL", "MAG", "ABS_PRESSURE", "GPS", "MOTOR_OUTPUTS", "BATTERY", "AHRS",
               "PREARM_CHECK"}
    if fence_on:
        present.add("GEOFENCE")
    healthy = set() if breached else {"GEOFENCE"}        # ArduPilot: set unless breached
    if have_frame:
        healthy |= {"GYRO", "ACCEL", "MOTOR_OUTPUTS", "BATTERY", "MAG"}
        if not motors_ok:                              # a motor failed (injected)
            healthy.discard("MOTOR_OUTPUTS")
        if have_baro:
            healthy.add("ABS_PRESSURE")
    if gps_3d:
        healthy.add("GPS")
    if ahrs_ok:
        healthy.add("AHRS")
    if prearm_ok:
        healthy.add("PREARM_CHECK")
    return SensorHealth(frozenset(present), frozenset(present), frozenset(healthy))


def _finite(*v) -> bool:
    return all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)


class Commander(FullPoseMixin, FailsafeMixin, AutoMixin):
    def __init__(self, airframe: Airframe, params, origin: GeoOrigin, estimator_name: str,
                 wall_clock=time.monotonic, missions=None):
        self.af = airframe
        self.p = params
        self.origin = origin
        self.estimator_name = estimator_name
        self.wall = wall_clock
        self.messages: deque[tuple[int, str]] = deque(maxlen=64)   # (MAV_SEVERITY, text)
        self.armed = False
        self.mode = CopterMode.STABILIZE
        self.landed = True
        self.landed_state = LandedState.ON_GROUND
        self.home: GeoOrigin | None = None
        self.home_ned: Vec3 = (0.0, 0.0, 0.0)
        self.home_locked = False          # set by DO_SET_HOME: arming keeps it (ArduPilot's lock)
        self._home_sigma_h = math.inf     # estimator's horizontal 1-sigma when home was taken
        self.shaper = TargetShaper()
        self.land_detector = LandDetector()
        self.time_s = 0.0
        self.est: Estimate | None = None
        self.est_health = {"attitude": False, "position": False, "gps": False}
        self.frame: SensorFrame | None = None
        self.last_gps: GpsSample | None = None
        self.baro = (None, None, None)
        self._sticks: tuple[float, float, float, float] | None = None
        self._sticks_wall = -1e9
        self._yaw_sp = 0.0
        self._hold_z = 0.0
        self._armed_at = 0.0
        self._landed_since = 0.0
        self._takeoff_alt_ned: float | None = None   # NED z of the pending take-off target
        self._guided_vel: tuple[Vec3, Vec3 | None, float] | None = None  # vel, acc, stamp
        self._guided_yaw_rate = 0.0
        self._rtl_phase = ""
        self._rtl_phase_t = 0.0
        self._speed_xy_override: float | None = None
        self._thrust_frac = 0.0
        self._consumed_mah = 0.0
        self.throttle_pct = 0
        self.last_pwm: tuple[float, ...] = ()
        self.last_rotor: tuple[float, ...] = ()
        self.link_up = False
        self._last_sp: Setpoint | None = None
        self.arm_count = 0
        self.mission = mx.MissionRunner()
        self.missions = missions
        self.fence = gf.FenceShapes()
        if missions is not None:
            self.mission.load(missions.items(0))
            self.fence = gf.build_fence(missions.items(1), origin)
            missions.on_change(self._plan_changed)
        self.fs = FailsafeState()
        self._health_cache: dict[tuple, SensorHealth] = {}
        self.reboot_requested = False
        self.estimator_report = lambda: None        # set by the loop: Estimator.report
        self.attitude_target = lambda: None         # set by the loop: the controller's target
        # (q_ned_frd, body-rate feed-forward, thrust 0..1), read lazily by telemetry
        self.physics_control = None                  # set by the loop: PhysicsLink.send_control
        self._ekf_fs = False                         # EKF failsafe latched
        self._pos_lost_since: float | None = None
        self.gcs_heartbeat_wall = lambda: None     # set by the loop: GcsService's last GCS beat
        self._guided_att: tuple | None = None       # (q, climb m/s, wall stamp) attitude target
        self._target_wall = -1e9                    # wall time of the last streamed target
        self._pva = None                            # full_pose.PvaTarget: passthrough sample
        self._pose_att = None                       # full_pose.PoseAttitude (omnidirectional)
        self._att_rp = (0.0, 0.0)                   # omni roll/pitch reference
        self.actuator_failures: frozenset[int] = frozenset()   # 0-based motors failed (injected)
        self.detected_actuator_failures: frozenset[int] = frozenset()  # found by the allocator
        self._alloc_failed: frozenset[int] = frozenset()   # rotors out of the allocation
        self._fs_check_t = 0.0

    # ------------------------------------------------------------------ helpers
    def say(self, severity: int, text: str) -> None:
        self.messages.append((severity, text))

    def _limits(self) -> ShaperLimits:
        sp = self._speed_xy_override or self.p["WPNAV_SPEED"] / 100.0
        return ShaperLimits(speed_xy=sp, speed_up=self.p["WPNAV_SPEED_UP"] / 100.0,
                            speed_dn=self.p["WPNAV_SPEED_DN"] / 100.0,
                            accel_xy=self.p["WPNAV_ACCEL"] / 100.0, accel_z=2.5)

    def _pos(self) -> Vec3:
        return self.est.pos_ned_m if self.est else (0.0, 0.0, 0.0)

    def _yaw(self) -> float:
        return quat_to_euler(self.est.q_ned_frd)[2] if self.est else 0.0

    def _sticks_now(self):
        if self._sticks is None or self.wall() - self._sticks_wall > STICK_TIMEOUT_WALL_S:
            return None
        return self._sticks

    def _enter_position_hold(self) -> None:
        """Start shaping from where the vehicle is (and how fast it moves) to a stop there."""
        if self.est is None:
            return
        self.shaper.reset(self.est.pos_ned_m, self.est.vel_ned_m_s)
        p, v = self.est.pos_ned_m, self.est.vel_ned_m_s
        a = max(self.p["WPNAV_ACCEL"] / 100.0, 0.5)
        # brake to a stop: goal = where the shaper would stop given current velocity
        sx = v[0] * abs(v[0]) / (2 * a)
        sy = v[1] * abs(v[1]) / (2 * a)
        self.shaper.set_goal((p[0] + sx, p[1] + sy, p[2]))
        if not self._omni:              # omni: the attitude reference (yaw included) continues
            self._yaw_sp = self._yaw()
        self._guided_vel = None
        self._pva = None

    def _mode_name(self, m: int) -> str:
        return CopterMode(m).name if m in CopterMode._value2member_map_ else str(m)

    # ------------------------------------------------------------------ VehicleApi
    def arm(self, force: bool = False) -> CommandResult:
        if self.armed:
            return CommandResult.ok()
        fails = self.prearm_failures()
        if force:
            fails = [f for f in fails if "simulator" in f]
        if fails:
            return CommandResult(MavResult.FAILED if not force else MavResult.DENIED,
                                 fails[0].replace("PreArm:", "Arm:") if force else fails[0])
        self.armed = True
        self.arm_count += 1
        self._armed_at = self.time_s
        self._landed_since = self.time_s
        self.landed = True
        self.land_detector.reset()
        self._yaw_sp = self._yaw()
        self._hold_z = self._pos()[2]
        self._takeoff_alt_ned = None
        if not self.home_locked:
            self._set_home_here()                # ... and again on arming, unless a GCS set it
        self.say(6, "Arming motors")
        return CommandResult.ok()

    def disarm(self, force: bool = False) -> CommandResult:
        if not self.armed:
            return CommandResult.ok()
        if not self.landed and not force:
            return CommandResult(MavResult.DENIED, "Disarm: vehicle is flying (use force)")
        self._disarm("Disarming motors")
        return CommandResult.ok()

    def _disarm(self, why: str) -> None:
        self.armed = False
        self.landed = True
        self.landed_state = LandedState.ON_GROUND
        self._takeoff_alt_ned = None
        self.say(6, why)

    def set_mode(self, custom_mode: int) -> CommandResult:
        try:
            m = CopterMode(int(custom_mode))
        except (ValueError, TypeError, OverflowError):
            return CommandResult(MavResult.DENIED, f"Mode change failed: unknown mode {custom_mode}")
        if m not in SUPPORTED_MODES:
            return CommandResult(MavResult.DENIED, f"Mode change to {m.name} failed: not implemented")
        if m == CopterMode.AUTO and not self.mission.has_mission():
            return CommandResult(MavResult.DENIED, "Mode change to AUTO failed: no mission")
        if m in POSITION_MODES and not self.est_health.get("position", False):
            return CommandResult(MavResult.DENIED, f"Mode change to {m.name} failed: requires position")
        if m == CopterMode.RTL and self.home is None:
            return CommandResult(MavResult.DENIED, "Mode change to RTL failed: no home")
        if m == self.mode:
            return CommandResult.ok()
        self._enter_mode(m)
        return CommandResult.ok()

    def _enter_mode(self, m: CopterMode) -> None:
        if self.mode == CopterMode.AUTO and m != CopterMode.AUTO:
            self.mission.pause()
        self.mode = m
        self._rtl_phase = ""
        self._speed_xy_override = None
        self._hold_z = self._pos()[2]
        if self._omni:
            self._release_pose_attitude()           # the reference continues from the target
        else:
            self._yaw_sp = self._yaw()
        self._enter_position_hold()
        if m == CopterMode.RTL:
            self._rtl_phase, self._rtl_phase_t = "climb", self.time_s
            z_rtl = self._rtl_z()
            p = self._pos()
            self.shaper.set_goal((p[0], p[1], min(p[2], z_rtl)))
        if m == CopterMode.LAND:
            self.land_detector.reset()
        if m not in (CopterMode.GUIDED, CopterMode.AUTO):
            self._takeoff_alt_ned = None
        if m == CopterMode.AUTO:
            if self.mission.state == mx.NOT_STARTED:
                self.mission.start()
            else:
                self.mission.resume()
        self.say(6, f"Mode {m.name}")

    def takeoff(self, alt_rel_m: float) -> CommandResult:
        if not _finite(alt_rel_m):
            alt_rel_m = 0.0
        if alt_rel_m <= 0:
            alt_rel_m = self.p["PILOT_TKOFF_ALT"] / 100.0
        if alt_rel_m <= 0 or alt_rel_m > 1000:
            return CommandResult(MavResult.DENIED, f"Takeoff: altitude {alt_rel_m:g} m out of range")
        if self.mode != CopterMode.GUIDED:
            return CommandResult(MavResult.DENIED, "Takeoff: needs GUIDED mode")
        if not self.armed:
            return CommandResult(MavResult.DENIED, "Takeoff: vehicle not armed")
        if not self.landed:
            return CommandResult(MavResult.FAILED, "Takeoff: already flying")
        p = self._pos()
        z = self.home_ned[2] - alt_rel_m
        self._takeoff_alt_ned = z
        self.shaper.reset(p)
        self.shaper.set_goal((p[0], p[1], z))
        self._guided_vel = None
        self._pva = None
        self.say(6, f"Takeoff to {alt_rel_m:.1f} m")
        return CommandResult.ok()

    def land(self) -> CommandResult:
        if not self.est_health.get("attitude", False):
            return CommandResult(MavResult.DENIED, "Land: no attitude estimate")
        if self.mode != CopterMode.LAND:
            self._enter_mode(CopterMode.LAND)
        return CommandResult.ok()

    def return_to_launch(self) -> CommandResult:
        return self.set_mode(CopterMode.RTL)

    def reposition(self, pos_ned_m: Vec3, yaw_rad: float | None, change_mode: bool) -> CommandResult:
        if len(pos_ned_m) != 3 or not all(isinstance(v, float) or isinstance(v, int) for v in pos_ned_m):
            return CommandResult(MavResult.DENIED, "Reposition: bad position")
        if self.mode != CopterMode.GUIDED:
            if not change_mode:
                return CommandResult(MavResult.DENIED, "Reposition: not in GUIDED")
            r = self.set_mode(CopterMode.GUIDED)
            if r.result != MavResult.ACCEPTED:
                return r
        if not self.armed or self.landed:
            return CommandResult(MavResult.DENIED, "Reposition: vehicle is not flying")
        cur = self.shaper.goal
        goal = tuple(cur[i] if math.isnan(pos_ned_m[i]) else float(pos_ned_m[i]) for i in range(3))
        if not _finite(*goal) or math.dist(goal, self._pos()) > 50_000:
            return CommandResult(MavResult.DENIED, "Reposition: target out of range")
        if goal[2] > self.home_ned[2] + 0.5:
            return CommandResult(MavResult.DENIED, "Reposition: target below home")
        self._guided_vel = None
        self._pva = None
        self.shaper.set_goal(goal)
        if yaw_rad is not None and _finite(yaw_rad):
            self._yaw_sp = wrap_pi(yaw_rad)
        return CommandResult.ok()

    def set_guided_target(self, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                          yaw_rate_rad_s, sample_time_s: float | None = None) -> CommandResult:
        if self.mode != CopterMode.GUIDED:
            return CommandResult(MavResult.DENIED, "Target ignored: not in GUIDED")
        for v in (pos_ned_m, vel_ned_m_s, accel_ned_m_s2):
            if v is not None and (len(v) != 3 or not _finite(*v)):
                return CommandResult(MavResult.DENIED, "Target ignored: not finite")
        if yaw_rad is not None and not _finite(yaw_rad):
            return CommandResult(MavResult.DENIED, "Target ignored: bad yaw")
        if not self.armed or (self.landed and self._takeoff_alt_ned is None):
            return CommandResult(MavResult.DENIED, "Target ignored: vehicle is not flying")
        self._guided_att = None
        if pos_ned_m is not None:
            if math.dist(pos_ned_m, self._pos()) > 50_000:
                return CommandResult(MavResult.DENIED, "Target ignored: out of range")
            if vel_ned_m_s is None and accel_ned_m_s2 is None:
                self._guided_vel = None
                self._pva = None
                self.shaper.set_goal(pos_ned_m)
            elif vel_ned_m_s is not None:
                # a trajectory sample: passthrough, extrapolated to now (full_pose.py)
                self._set_pva_target(pos_ned_m, vel_ned_m_s, accel_ned_m_s2, sample_time_s)
            else:
                self._guided_vel = None
                self._pva = None
                self.shaper.reset(pos_ned_m, (0.0, 0.0, 0.0))
        elif vel_ned_m_s is not None or accel_ned_m_s2 is not None:
            self._guided_vel = (vel_ned_m_s or (0.0, 0.0, 0.0), accel_ned_m_s2, self.wall())
            self._guided_att = None
            self._pva = None
        if yaw_rad is not None:
            self._yaw_sp = wrap_pi(yaw_rad)
            self._guided_yaw_rate = 0.0
        elif yaw_rate_rad_s is not None and _finite(yaw_rate_rad_s):
            self._guided_yaw_rate = max(-10.0, min(10.0, yaw_rate_rad_s))
        return CommandResult.ok()

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        if not _finite(x, y, z, r):
            return
        c = lambda v, lo, hi: max(lo, min(hi, float(v)))
        self._sticks = (c(x, -1, 1), c(y, -1, 1), c(z, 0, 1), c(r, -1, 1))
        self._sticks_wall = self.wall()

    def set_home(self, home: GeoOrigin | None, lock: bool = True) -> CommandResult:
        """DO_SET_HOME. A ground station's home is locked (arming keeps it); a mission item's
        is not (ArduCopter: set_home(loc, lock) with lock only for the command)."""
        if home is None:
            if self.est is None:
                return CommandResult(MavResult.FAILED, "Home: no position yet")
            self._set_home_here()
            self.home_locked = self.home_locked or lock
            return CommandResult.ok()
        if not (_finite(home.lat_deg, home.lon_deg, home.alt_amsl_m) and abs(home.lat_deg) <= 90
                and abs(home.lon_deg) <= 180 and -500 < home.alt_amsl_m < 10000):
            return CommandResult(MavResult.DENIED, "Home: location invalid")
        ned = geodetic_to_ned(self.origin, home.lat_deg, home.lon_deg, home.alt_amsl_m)
        if math.hypot(ned[0], ned[1]) > 50_000:
            return CommandResult(MavResult.DENIED, "Home: too far from origin")
        self.home, self.home_ned = home, ned
        self.home_locked = self.home_locked or lock
        return CommandResult.ok()

    def _update_home_disarmed(self) -> None:
        """Home at the first trusted position, then, while disarmed, taken again each time the
        estimator's horizontal 1-sigma has shrunk by a fifth since. A filter's first trusted
        fix is still rough (EKF on 0.3 m GPS: sigma 0.63 m and 0.4 m off at 0.3 s), so a home
        taken once would stay that far from where the vehicle stands. Refinement stops by
        itself within seconds, once sigma stops shrinking (EKF: 0.09 m). Home is pushed to the
        links on every change (gcs.py), as ArduPilot does. Estimators without covariance
        (truth, complementary) keep the first home."""
        if self.home is None:
            self._set_home_here()
            self._home_sigma_h = self._sigma_h()
            return
        if self._home_sigma_h == math.inf:
            return
        s = self._sigma_h()
        if s < 0.8 * self._home_sigma_h:
            self._set_home_here()
            self._home_sigma_h = s

    def _sigma_h(self) -> float:
        rep = self.estimator_report()
        sig = rep.get("sigma") if rep else None
        if not sig or not sig.get("pos"):
            return math.inf
        sn, se = sig["pos"][0], sig["pos"][1]
        return math.hypot(sn, se) if math.isfinite(sn) and math.isfinite(se) else math.inf

    def _set_home_here(self) -> None:
        p = self._pos()
        self.home_ned = p
        self.home = GeoOrigin(*ned_to_geodetic(self.origin, *p))

    def change_speed(self, speed_m_s: float) -> CommandResult:
        if not _finite(speed_m_s) or speed_m_s < -1:
            return CommandResult(MavResult.DENIED, "Change speed: invalid")
        if speed_m_s < 0:     # -1: no change (spec)
            return CommandResult.ok()
        if speed_m_s > 50:
            return CommandResult(MavResult.DENIED, "Change speed: too fast")
        self._speed_xy_override = max(0.2, speed_m_s)
        return CommandResult.ok()

    def condition_yaw(self, yaw_rad: float, rate_rad_s: float, relative: bool,
                      direction: int) -> CommandResult:
        if not _finite(yaw_rad):
            return CommandResult(MavResult.DENIED, "Condition yaw: invalid angle")
        if self.mode not in (CopterMode.GUIDED, CopterMode.AUTO) or not self.armed:
            return CommandResult(MavResult.DENIED, "Condition yaw: needs GUIDED and armed")
        if relative:
            sgn = -1.0 if direction == -1 else 1.0
            self._yaw_sp = wrap_pi(self._yaw_sp + sgn * yaw_rad)
        else:
            self._yaw_sp = wrap_pi(yaw_rad)
        return CommandResult.ok()

    # ------------------------------------------------------------------ status
    def prearm_failures(self) -> list[str]:
        needs_gps = self.estimator_name != "truth"
        sticks = self._sticks_now()
        v = self.frame.battery_voltage_v if self.frame else 0.0
        return prearm_failures(
            checks_enabled=int(self.p["ARMING_CHECK"]) != 0, mode=int(self.mode),
            est_health=self.est_health, have_gps_fix=self.last_gps is not None
            and self.last_gps.fix_type >= 3, needs_gps=needs_gps, battery_v=v,
            arm_volt=self.p["BATT_ARM_VOLT"], battery_enabled=int(self.p["BATT_MONITOR"]) != 0,
            throttle=sticks[2] if sticks else None, landed=self.landed, have_link=self.link_up)

    def status(self) -> VehicleStatus:
        est = self.est or Estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0),
                                   (0.0, 0.0, 0.0), valid_attitude=False, valid_position=False)
        fails = tuple(self.prearm_failures())
        key = (bool(int(self._opt("FENCE_ENABLE", 0))), bool(self.fs.fence_breach),
               self.frame is not None, self.baro[0] is not None,
               self.last_gps is not None and self.last_gps.fix_type >= 3,
               bool(self.est_health.get("attitude")), not fails,
               not (self.actuator_failures or self.detected_actuator_failures))
        sensors = self._health_cache.get(key)
        if sensors is None:
            sensors = self._health_cache[key] = _sensor_health(*key)
        fs = self.frame
        bat_v = fs.battery_voltage_v if fs else 0.0
        bat = self.af.battery
        span = bat.cells * (bat.cell_full_v - bat.cell_empty_v)
        cap = self.p["BATT_CAPACITY"]
        remaining = int(max(0.0, min(100.0, 100.0 * (1.0 - self._consumed_mah / cap)))) if cap > 0 else -1
        if self.armed and not self.landed:
            sysstat = MAV_STATE_ACTIVE
        else:
            sysstat = MAV_STATE_STANDBY if self.frame is not None else MAV_STATE_BOOT
        return VehicleStatus(
            time_s=self.time_s, armed=self.armed, custom_mode=int(self.mode),
            guided_active=self.mode in (CopterMode.GUIDED, CopterMode.AUTO, CopterMode.RTL,
                                        CopterMode.LOITER, CopterMode.LAND, CopterMode.POSHOLD,
                                        CopterMode.BRAKE),
            landed_state=self.landed_state, system_status=sysstat, estimate=est,
            origin=self.origin, home=self.home, home_ned_m=self.home_ned, gps=self.last_gps,
            baro_alt_m=self.baro[0], baro_pressure_pa=self.baro[1], baro_temperature_c=self.baro[2],
            battery_voltage_v=bat_v, battery_current_a=fs.battery_current_a if fs else 0.0,
            battery_remaining_pct=remaining, battery_consumed_mah=self._consumed_mah,
            throttle_pct=self.throttle_pct, rotor_speed_rad_s=self.last_rotor, pwm_us=self.last_pwm,
            sensors=sensors,
            prearm_ok=not fails, prearm_failures=fails,
            target_pos_ned_m=tuple(self.shaper.goal) if self.armed else None,
            mission_seq=min(self.mission.seq, max(0, len(self.mission.items) - 1)),
            mission_state=self.mission.state,
            fence_breached=self.fs.fence_breach,
            setpoint=self._last_sp if self.armed else None,
            attitude_target=self.attitude_target if self.armed else None,
            extra={"span_v": span, "ekf": self.estimator_report()})

    # ------------------------------------------------------------------ per step
    def update(self, frame: SensorFrame, est: Estimate, est_health: dict[str, bool],
               thrust_n: float, dt: float) -> Setpoint:
        """Run the mode logic for this step and return the controller's setpoint."""
        self.time_s = frame.time_s
        self.frame = frame
        self.est = est
        self.est_health = est_health
        self.link_up = True
        if frame.gps is not None:
            self.last_gps = frame.gps
        if frame.baro_alt_m is not None:
            self.baro = (frame.baro_alt_m, frame.baro_pressure_pa, frame.baro_temperature_c)
        self._consumed_mah += frame.battery_current_a * dt / 3.6
        weight = self.af.mass_kg * G
        self._thrust_frac = thrust_n / weight if weight > 0 else 0.0
        if (not self.armed and not self.home_locked and est_health.get("position")
                and est.valid_position):
            self._update_home_disarmed()   # ArduPilot: home at the first position fix ...
        if self.time_s - self._fs_check_t >= 0.1:         # failsafes and fence at 10 Hz
            self._fs_check_t = self.time_s
            self._check_failsafes()
        if not self.armed:
            self.landed_state = LandedState.ON_GROUND
            return self._with_attitude(Setpoint(frame.time_s, SetpointKind.IDLE), dt)
        sp = self._mode_setpoint(dt)
        self._update_landed(sp)
        if self.landed and not self._wants_to_fly(sp):
            if self.time_s - self._landed_since > self.p["DISARM_DELAY"] > 0:
                self._disarm("Disarming: landed")
            sp = Setpoint(frame.time_s, SetpointKind.IDLE)
        sp = self._with_attitude(sp, dt)       # omnidirectional: q_ned_frd (full_pose.py)
        self._last_sp = sp
        return sp

    def _wants_to_fly(self, sp: Setpoint) -> bool:
        if sp.kind == SetpointKind.ATTITUDE:
            return sp.thrust_norm * self.af.max_thrust_n() > 0.3 * self.af.mass_kg * G
        if sp.kind in (SetpointKind.POSITION, SetpointKind.ATTITUDE_ALT):
            z_now = self._pos()[2]
            return (sp.pos_ned_m[2] < z_now - 0.2 and sp.use_position_z) or sp.vel_ned_m_s[2] < -0.2
        return False

    def _update_landed(self, sp: Setpoint) -> None:
        est = self.est
        if self.landed:
            if self._wants_to_fly(sp):
                # lift-off once the vehicle leaves the ground
                if est.pos_ned_m[2] < self.home_ned[2] - 0.3 or est.vel_ned_m_s[2] < -0.3:
                    self.landed = False
                    self.landed_state = LandedState.TAKEOFF if self._takeoff_alt_ned is not None \
                        else LandedState.IN_AIR
                    self.land_detector.reset()
                    self.say(6, "Took off")
            else:
                self.landed_state = LandedState.ON_GROUND
            return
        descending = (sp.kind == SetpointKind.ATTITUDE and sp.thrust_norm < 0.3) or \
            sp.vel_ned_m_s[2] > 0.1 or (sp.use_position_z and sp.pos_ned_m[2] > est.pos_ned_m[2] + 0.5)
        if self.landed_state == LandedState.TAKEOFF and self._takeoff_alt_ned is not None \
                and est.pos_ned_m[2] < self._takeoff_alt_ned + 0.5:
            self.landed_state = LandedState.IN_AIR
            self._takeoff_alt_ned = None
        elif self.landed_state != LandedState.TAKEOFF:
            self.landed_state = LandedState.LANDING if (
                self.mode == CopterMode.LAND or self._rtl_phase == "land"
                or self._auto_landing()) else LandedState.IN_AIR
        if self.land_detector.update(self.time_s, est.vel_ned_m_s[2], est.accel_ned_m_s2[2],
                                     self._thrust_frac, descending):
            self.landed = True
            self.landed_state = LandedState.ON_GROUND
            self._landed_since = self.time_s
            self.say(6, "Landed")
            if self.mode in (CopterMode.LAND, CopterMode.RTL) or self._auto_landing():
                if self.mode == CopterMode.AUTO:
                    self.mission.finish_leg()
                    self.mission.begin_leg(self.time_s, self.origin, self.home_ned, self._pos(),
                                           self.p["WPNAV_RADIUS"] / 100.0)
                self._disarm("Disarming: land complete")

    def _mode_setpoint(self, dt: float) -> Setpoint:
        m = self.mode
        t = self.time_s
        sticks = self._sticks_now()
        angle_max = math.radians(self.p["ANGLE_MAX"] / 100.0)
        yaw_rate_max = math.radians(self.p["PILOT_Y_RATE"])
        x, y, z, r = sticks if sticks else (0.0, 0.0, None, 0.0)
        if m in (CopterMode.STABILIZE, CopterMode.ALT_HOLD, CopterMode.LOITER, CopterMode.POSHOLD):
            yr = r * yaw_rate_max if abs(r) > 0.05 else 0.0
            self._yaw_sp = wrap_pi(self._yaw_sp + yr * dt)
        else:
            yr = 0.0
        if m == CopterMode.STABILIZE:
            thr = z if z is not None else 0.0
            hover = self.af.mass_kg * G / self.af.max_thrust_n()
            tn = 2 * thr * hover if thr <= 0.5 else hover + (thr - 0.5) * 2 * (1 - hover)
            return Setpoint(t, SetpointKind.ATTITUDE, roll_rad=y * angle_max,
                            pitch_rad=-x * angle_max, yaw_rad=self._yaw_sp, yaw_rate_rad_s=yr,
                            thrust_norm=tn)
        if m in (CopterMode.ALT_HOLD, CopterMode.LOITER, CopterMode.POSHOLD):
            thr = z if z is not None else 0.5
            climb = 0.0
            if thr > 0.55:
                climb = (thr - 0.55) / 0.45 * self.p["PILOT_SPEED_UP"] / 100.0
            elif thr < 0.45:
                climb = -(0.45 - thr) / 0.45 * self.p["PILOT_SPEED_DN"] / 100.0
            if self.landed and climb <= 0:
                self._hold_z = self._pos()[2]
            self._hold_z -= climb * dt
            if m == CopterMode.ALT_HOLD:
                return Setpoint(t, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, self._hold_z),
                                vel_ned_m_s=(0.0, 0.0, -climb), roll_rad=y * angle_max,
                                pitch_rad=-x * angle_max, yaw_rad=self._yaw_sp, yaw_rate_rad_s=yr)
            # LOITER / POSHOLD: sticks -> velocity in the heading frame
            vmax = self.p["LOIT_SPEED"] / 100.0
            if abs(x) > 0.05 or abs(y) > 0.05:
                yaw = self._yaw()
                vf, vr = x * vmax, y * vmax
                vn = math.cos(yaw) * vf - math.sin(yaw) * vr
                ve = math.sin(yaw) * vf + math.cos(yaw) * vr
                p = self._pos()
                self.shaper.reset((p[0], p[1], self._hold_z), (vn, ve, 0.0))
                self._loiter_moving = True
                return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(p[0], p[1], self._hold_z),
                                vel_ned_m_s=(vn, ve, -climb), yaw_rad=self._yaw_sp,
                                yaw_rate_rad_s=yr, use_position_xy=False)
            if getattr(self, "_loiter_moving", False):
                self._loiter_moving = False
                self._enter_position_hold()
            g = self.shaper.goal
            self.shaper.set_goal((g[0], g[1], self._hold_z))
            pos, vel = self.shaper.step(dt, self._limits())
            return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(pos[0], pos[1], self._hold_z),
                            vel_ned_m_s=(vel[0], vel[1], -climb), yaw_rad=self._yaw_sp,
                            yaw_rate_rad_s=yr)
        if m == CopterMode.LAND or (m == CopterMode.RTL and self._rtl_phase == "land"):
            return self._land_setpoint(dt)
        if m == CopterMode.RTL:
            return self._rtl_setpoint(dt)
        if m == CopterMode.AUTO:
            return self._auto_setpoint(dt)
        # GUIDED, BRAKE
        if m == CopterMode.GUIDED and self._guided_att is not None:
            q, climb, stamp = self._guided_att
            if self.wall() - stamp > self._guid_timeout():
                self.say(4, "Guided: attitude target stream lost, holding position")
                self._guided_att = None
                self._enter_position_hold()
            else:
                roll, pitch, yaw = quat_to_euler(q)
                self._hold_z -= climb * dt
                return Setpoint(t, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, self._hold_z),
                                vel_ned_m_s=(0.0, 0.0, -climb), roll_rad=roll, pitch_rad=pitch,
                                yaw_rad=yaw)
        if m == CopterMode.GUIDED and self._pva is not None:
            sp = self._pva_setpoint(dt)          # None: the stream was lost (now holding)
            if sp is not None:
                return sp
        if m == CopterMode.GUIDED and self._guided_vel is not None:
            vel, acc, stamp = self._guided_vel
            if self.wall() - stamp > self._guid_timeout():
                self.say(4, "Guided: velocity target stream lost, holding position")
                self._enter_position_hold()
            else:
                p = self._pos()
                self.shaper.reset(p, vel)
                self._yaw_sp = wrap_pi(self._yaw_sp + self._guided_yaw_rate * dt)
                return Setpoint(t, SetpointKind.POSITION, pos_ned_m=p, vel_ned_m_s=tuple(vel),
                                accel_ned_m_s2=tuple(acc) if acc else (0.0, 0.0, 0.0),
                                yaw_rad=self._yaw_sp, yaw_rate_rad_s=self._guided_yaw_rate,
                                use_position_xy=False, use_position_z=False)
        if self.landed and self._takeoff_alt_ned is None:
            p = self._pos()
            self.shaper.reset(p)
            return Setpoint(t, SetpointKind.POSITION, pos_ned_m=p, yaw_rad=self._yaw_sp)
        self._yaw_sp = wrap_pi(self._yaw_sp + self._guided_yaw_rate * dt)
        if m == CopterMode.GUIDED:
            self._pose_climb(dt)                 # omni attitude target's ArduCopter thrust
        pos, vel = self.shaper.step(dt, self._limits())
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=self.shaper.accel_ff(ACCEL_LEAD_S), yaw_rad=self._yaw_sp,
                        yaw_rate_rad_s=self._guided_yaw_rate)

    def _land_setpoint(self, dt: float) -> Setpoint:
        p = self._pos()
        if not self.est_health.get("position", False):
            # no position: level, hold heading, descend at LAND_SPEED (ArduPilot LAND without GPS)
            return Setpoint(self.time_s, SetpointKind.ATTITUDE_ALT, pos_ned_m=(0.0, 0.0, p[2]),
                            vel_ned_m_s=(0.0, 0.0, self.p["LAND_SPEED"] / 100.0),
                            yaw_rad=self._yaw_sp, use_position_z=False)
        alt = self.home_ned[2] - p[2]
        low = self.p["LAND_ALT_LOW"] / 100.0
        high_speed = self.p["LAND_SPEED_HIGH"] / 100.0 or self.p["WPNAV_SPEED_DN"] / 100.0
        speed = high_speed if alt > low else self.p["LAND_SPEED"] / 100.0
        g = self.shaper.goal
        self.shaper.set_goal((g[0], g[1], p[2]))
        pos, vel = self.shaper.step(dt, self._limits())
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=(pos[0], pos[1], p[2]),
                        vel_ned_m_s=(vel[0], vel[1], speed), yaw_rad=self._yaw_sp,
                        use_position_z=False)

    def _rtl_setpoint(self, dt: float) -> Setpoint:
        lim = self._limits()
        if self.p["RTL_SPEED"] > 0:
            lim = ShaperLimits(self.p["RTL_SPEED"] / 100.0, lim.speed_up, lim.speed_dn,
                               lim.accel_xy, lim.accel_z)
        pos, vel = self.shaper.step(dt, lim)
        acc = self.shaper.accel_ff(ACCEL_LEAD_S)
        if self.shaper.reached(0.3):
            if self._rtl_phase == "climb":
                self._rtl_phase, self._rtl_phase_t = "return", self.time_s
                self.shaper.set_goal((self.home_ned[0], self.home_ned[1], self.shaper.goal[2]))
            elif self._rtl_phase == "return":
                self._rtl_phase, self._rtl_phase_t = "loiter", self.time_s
            elif self._rtl_phase == "loiter" and \
                    self.time_s - self._rtl_phase_t >= self.p["RTL_LOIT_TIME"] / 1000.0:
                self._rtl_phase = "land"
                self.land_detector.reset()
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=acc, yaw_rad=self._yaw_sp)

    def note_allocation(self, out, status) -> None:
        """The allocation's ActuatorCommand and AllocatorStatus of this step: telemetry, the
        motor-output health and the motor-failure messages."""
        self.last_pwm, self.last_rotor = out.pwm_us, out.rotor_speed_rad_s
        self.throttle_pct = status.throttle_pct
        self.detected_actuator_failures = status.detected
        if status.failed != self._alloc_failed:
            before, self._alloc_failed = self._alloc_failed, status.failed
            for i in sorted(status.failed - before):
                self.say(2, f"Motor {i + 1} failed: allocating over the other rotors")
            for i in sorted(before - status.failed):
                self.say(5, f"Motor {i + 1} back in the allocation")
