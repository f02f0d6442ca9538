"""The commander: arming, flight modes, take-off/landing, guided targets -> one Setpoint per step.

Implements `VehicleApi` for the MAVLink layer. Flight logic runs in simulated time; only the
staleness of pilot sticks (a ground station's traffic) is judged in wall-clock time.

Modes (ArduCopter numbers and behaviour):
  STABILIZE  sticks -> lean angles, yaw rate, collective thrust
  ALT_HOLD   sticks -> lean angles, yaw rate; throttle stick -> climb rate, centred = hold height
  LOITER / POSHOLD  sticks -> horizontal velocity in the heading frame; centred = hold position
  GUIDED     take-off, go-to (DO_REPOSITION), streamed position/velocity/acceleration targets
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
from autopilot.commander.failsafe import BRAKE_LAND, LAND, RTL, TERMINATE, FailsafeState
from autopilot.commander.land_detector import LandDetector
from autopilot.commander.prearm import ARMABLE_MODES, POSITION_MODES, prearm_failures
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
ACCEL_LEAD_S = 0.15           # jerk lead on the acceleration feed-forward (attitude loop lag)


def _sensor_health(fence_on: bool, breached: bool, have_frame: bool, have_baro: bool,
                   gps_3d: bool, ahrs_ok: bool, prearm_ok: bool) -> SensorHealth:
    """SYS_STATUS sensor sets (present = enabled) for one combination of conditions."""
    present = {"GYRO", "ACCEL", "MAG", "ABS_PRESSURE", "GPS", "MOTOR_OUTPUTS", "BATTERY", "AHRS",
               "PREARM_CHECK"}
    if fence_on:
        present.add("GEOFENCE")
    healthy = set() if breached else {"GEOFENCE"}        # ArduPilot: set unless breached
    if have_frame:
        healthy |= {"GYRO", "ACCEL", "MOTOR_OUTPUTS", "BATTERY", "MAG"}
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


class Commander:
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
        self.physics_control = None                  # set by the loop: PhysicsLink.send_control
        self._ekf_fs = False                         # EKF failsafe latched
        self._pos_lost_since: float | None = None
        self.gcs_heartbeat_wall = lambda: None     # set by the loop: GcsService's last GCS beat
        self._guided_att: tuple | None = None       # (q, climb m/s, wall stamp) attitude target
        self._target_wall = -1e9                    # wall time of the last streamed target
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
        self._yaw_sp = self._yaw()
        self._guided_vel = None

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
        self._set_home_here()                    # ... and again on arming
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
        self.shaper.set_goal(goal)
        if yaw_rad is not None and _finite(yaw_rad):
            self._yaw_sp = wrap_pi(yaw_rad)
        return CommandResult.ok()

    def set_guided_target(self, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                          yaw_rate_rad_s) -> CommandResult:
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
                self.shaper.set_goal(pos_ned_m)
            else:
                self._guided_vel = None
                self.shaper.reset(pos_ned_m, vel_ned_m_s or (0.0, 0.0, 0.0))
        elif vel_ned_m_s is not None or accel_ned_m_s2 is not None:
            self._guided_vel = (vel_ned_m_s or (0.0, 0.0, 0.0), accel_ned_m_s2, self.wall())
            self._guided_att = None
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

    def set_home(self, home: GeoOrigin | None) -> CommandResult:
        if home is None:
            if self.est is None:
                return CommandResult(MavResult.FAILED, "Home: no position yet")
            self._set_home_here()
            return CommandResult.ok()
        if not (_finite(home.lat_deg, home.lon_deg, home.alt_amsl_m) and abs(home.lat_deg) <= 90
                and abs(home.lon_deg) <= 180 and -500 < home.alt_amsl_m < 10000):
            return CommandResult(MavResult.DENIED, "Home: location invalid")
        ned = geodetic_to_ned(self.origin, home.lat_deg, home.lon_deg, home.alt_amsl_m)
        if math.hypot(ned[0], ned[1]) > 50_000:
            return CommandResult(MavResult.DENIED, "Home: too far from origin")
        self.home, self.home_ned = home, ned
        return CommandResult.ok()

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
               bool(self.est_health.get("attitude")), not fails)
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
        if self.home is None and est_health.get("position") and est.valid_position:
            self._set_home_here()          # ArduPilot: home at the first position fix ...
        if self.time_s - self._fs_check_t >= 0.1:         # failsafes and fence at 10 Hz
            self._fs_check_t = self.time_s
            self._check_failsafes()
        if not self.armed:
            self.landed_state = LandedState.ON_GROUND
            return Setpoint(frame.time_s, SetpointKind.IDLE)
        sp = self._mode_setpoint(dt)
        self._update_landed(sp)
        self._last_sp = sp
        if self.landed and not self._wants_to_fly(sp):
            if self.time_s - self._landed_since > self.p["DISARM_DELAY"] > 0:
                self._disarm("Disarming: landed")
            return Setpoint(frame.time_s, SetpointKind.IDLE)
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

    # ------------------------------------------------------------------ failsafes
    def _opt(self, name: str, default: float) -> float:
        return self.p[name] if name in self.p else default

    def _guid_timeout(self) -> float:
        return self._opt("GUID_TIMEOUT", 3.0)

    def _rtl_z(self) -> float:
        """NED z RTL climbs to: RTL_ALT above home, kept under an enabled altitude fence
        (ArduPilot constrains RTL_ALT the same way)."""
        alt = self.p["RTL_ALT"] / 100.0
        if int(self._opt("FENCE_ENABLE", 0)) and int(self._opt("FENCE_TYPE", 7)) & 1:
            alt = min(alt, self._opt("FENCE_ALT_MAX", 100.0) - 2 * self._opt("FENCE_MARGIN", 2.0))
        return self.home_ned[2] - max(alt, 1.0)

    def _flying(self) -> bool:
        return self.armed and not self.landed

    def _check_failsafes(self) -> None:
        """GCS loss, battery and geofence (commander/failsafe.py decides, this acts)."""
        action, msg = self.fs.gcs_check(int(self._opt("FS_GCS_ENABLE", 0)),
                                        self._opt("FS_GCS_TIMEOUT", 5.0),
                                        self.gcs_heartbeat_wall(), self.wall(), self._flying())
        if msg:
            self.say(2 if action else 4, msg)
        if action:
            self._failsafe(action, "GCS")
        if self.frame is not None and int(self.p["BATT_MONITOR"]) != 0:
            cap = self.p["BATT_CAPACITY"]
            level = self.fs.battery_check(
                self.time_s, self.frame.battery_voltage_v, cap - self._consumed_mah,
                self.p["BATT_LOW_VOLT"], self.p["BATT_CRT_VOLT"], self._opt("BATT_LOW_MAH", 0),
                self._opt("BATT_CRT_MAH", 0))
            if level:
                name = "critical" if level == 2 else "low"
                act = int(self._opt("BATT_FS_CRT_ACT" if level == 2 else "BATT_FS_LOW_ACT", 0))
                self.say(2, f"Battery {name}: {self.frame.battery_voltage_v:.2f} V, "
                            f"{max(0.0, cap - self._consumed_mah):.0f} mAh left")
                if self._flying():
                    from autopilot.commander.failsafe import batt_action
                    self._failsafe(batt_action(act), f"Battery {name}")
        self._check_fence()
        self._check_estimate()

    def _check_estimate(self) -> None:
        """EKF failsafe (ArduPilot FS_EKF_ACTION): flying in a mode that needs a position and
        the estimator has lost it for 1 s -> 1 LAND, 2 ALT_HOLD, 3 LAND even in STABILIZE."""
        act = int(self._opt("FS_EKF_ACTION", 1))
        good = self.est_health.get("position", False)
        if good:
            self._pos_lost_since = None
            if self._ekf_fs:
                self._ekf_fs = False
                self.say(6, "EKF failsafe cleared")
            return
        if not self._flying() or act == 0:
            return
        if self._pos_lost_since is None:
            self._pos_lost_since = self.time_s
            return
        if self._ekf_fs or self.time_s - self._pos_lost_since < 1.0:
            return
        if self.mode in POSITION_MODES or self.mode == CopterMode.LAND or act == 3:
            self._ekf_fs = True
            self.say(2, "EKF failsafe: position estimate lost")
            if act == 2:
                self._enter_mode(CopterMode.ALT_HOLD)
            elif self.mode != CopterMode.LAND:
                self._enter_mode(CopterMode.LAND)

    def _check_fence(self) -> None:
        if not int(self._opt("FENCE_ENABLE", 0)) or self.est is None or not self.armed:
            self.fs.fence_breach = 0
            self.fs.fence_latched = False
            return
        breach = gf.check(self._pos(), self.home_ned, self.fence, int(self._opt("FENCE_TYPE", 7)),
                          self._opt("FENCE_ALT_MAX", 100.0), self._opt("FENCE_ALT_MIN", -10.0),
                          self._opt("FENCE_RADIUS", 300.0), self._opt("FENCE_MARGIN", 2.0))
        if breach and not self.fs.fence_breach:
            self.fs.fence_breach_count += 1
            self.fs.fence_breach_time_s = self.time_s
            kind = {gf.BREACH_MAXALT: "max altitude", gf.BREACH_MINALT: "min altitude",
                    gf.BREACH_BOUNDARY: "boundary"}[breach]
            self.say(2, f"Fence breach: {kind}")
            if not self.fs.fence_latched and self._flying():
                from autopilot.commander.failsafe import fence_action
                self.fs.fence_latched = True
                self._failsafe(fence_action(int(self._opt("FENCE_ACTION", 1))), "Fence")
        elif not breach and self.fs.fence_breach:
            self.say(6, "Fence breach cleared")
            self.fs.fence_latched = False
        self.fs.fence_breach = breach

    def _failsafe(self, action: str, source: str) -> None:
        if action == TERMINATE:
            self.terminate_flight()
            return
        if action == RTL and self.home is not None and self.est_health.get("position", False):
            if self.mode != CopterMode.RTL:
                self._enter_mode(CopterMode.RTL)
                self.say(2, f"{source} failsafe: RTL")
            return
        if action in (RTL, LAND, BRAKE_LAND):
            if self.mode != CopterMode.LAND:
                self._enter_mode(CopterMode.LAND)
                self.say(2, f"{source} failsafe: LAND")

    def inject_fault(self, spec: dict) -> CommandResult:
        """MAV_CMD_INJECT_FAILURE, forwarded to simbridge as a fault spec (docs/faults.md)."""
        if self.physics_control is None:
            return CommandResult(MavResult.FAILED, "Fault: no physics link")
        try:
            self.physics_control({"fault": spec})
        except OSError as exc:
            return CommandResult(MavResult.FAILED, f"Fault: {exc}")
        self.say(4, f"Fault injected: {spec}")
        return CommandResult.ok()

    def request_reboot(self) -> None:
        """PREFLIGHT_REBOOT_SHUTDOWN: the loop restarts the autopilot process after the ACK."""
        self.reboot_requested = True

    def terminate_flight(self) -> CommandResult:
        """DO_FLIGHTTERMINATION: motors off now, whatever the state (the vehicle falls)."""
        if self.armed:
            self.armed = False
            self._takeoff_alt_ned = None
            self.landed_state = LandedState.UNDEFINED
            self.landed = False
            self.say(0, "Flight terminated: motors stopped")
        return CommandResult.ok()

    def set_attitude_target(self, q_ned_frd, thrust: float | None) -> CommandResult:
        """SET_ATTITUDE_TARGET in GUIDED (ArduCopter default: thrust is a climb rate,
        0.5 = hold height, 0/1 = full descent/climb at PILOT_SPEED_DN/UP)."""
        if self.mode != CopterMode.GUIDED:
            return CommandResult(MavResult.DENIED, "Attitude target ignored: not in GUIDED")
        if q_ned_frd is None or len(q_ned_frd) != 4 or not _finite(*q_ned_frd):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: bad quaternion")
        n = math.sqrt(sum(v * v for v in q_ned_frd))
        if not 0.5 < n < 1.5:
            return CommandResult(MavResult.DENIED, "Attitude target ignored: quaternion not unit")
        q = tuple(v / n for v in q_ned_frd)
        thr = 0.5 if thrust is None or not _finite(thrust) else max(0.0, min(1.0, thrust))
        if not self.armed or (self.landed and thr <= 0.5):
            return CommandResult(MavResult.DENIED, "Attitude target ignored: vehicle is not flying")
        climb = (thr - 0.5) * 2.0 * (self.p["PILOT_SPEED_UP"] if thr > 0.5
                                      else self.p["PILOT_SPEED_DN"]) / 100.0
        roll, pitch, _ = quat_to_euler(q)
        lim = math.radians(self.p["ANGLE_MAX"] / 100.0)
        if abs(roll) > lim + 1e-6 or abs(pitch) > lim + 1e-6:
            self.say(4, "Attitude target limited to ANGLE_MAX")
        if self._guided_att is None:
            self._hold_z = self._pos()[2]
        self._guided_att = (q, climb, self.wall())
        self._guided_vel = None
        return CommandResult.ok()

    # ------------------------------------------------------------------ missions
    def _plan_changed(self, mission_type: int) -> None:
        if mission_type == 1 and self.missions is not None:
            self.fence = gf.build_fence(self.missions.items(1), self.origin)
            for w in self.fence.warnings:
                self.say(4, f"Fence: {w}")
        if mission_type != 0 or self.missions is None:
            return
        was_active = self.mission.state == mx.ACTIVE
        seq = self.mission.seq
        self.mission.load(self.missions.items(0))
        if was_active and self.mission.has_mission():
            self.mission.start(min(max(seq, 1), len(self.mission.items) - 1))
        elif self.mode == CopterMode.AUTO:
            self._enter_mode(CopterMode.LOITER)

    def mission_set_current(self, seq: int) -> CommandResult:
        try:
            seq = int(seq)
        except (TypeError, ValueError, OverflowError):
            return CommandResult(MavResult.DENIED, "Mission: bad item number")
        if not self.mission.set_current(seq):
            return CommandResult(MavResult.DENIED, f"Mission: no item {seq}")
        if self.mode == CopterMode.AUTO:
            self.mission.state = mx.ACTIVE
        return CommandResult.ok()

    def mission_start(self, first: int, last: int) -> CommandResult:
        if not self.mission.has_mission():
            return CommandResult(MavResult.DENIED, "Mission: no mission")
        if not self.est_health.get("position", False):
            return CommandResult(MavResult.DENIED, "Mission: requires position")
        try:
            first = int(first) if first == first else 0
        except (TypeError, ValueError, OverflowError):
            first = 0
        if first < 0 or first >= len(self.mission.items):
            return CommandResult(MavResult.DENIED, f"Mission: no item {first}")
        if self.mode != CopterMode.AUTO:
            self._enter_mode(CopterMode.AUTO)
        self.mission.start(first)
        return CommandResult.ok()

    def drain_mission_reached(self) -> list[int]:
        return self.mission.drain_reached()

    def _auto_landing(self) -> bool:
        leg = self.mission.leg
        return self.mode == CopterMode.AUTO and leg is not None and (
            (leg.command == mx.NAV_LAND and leg.target is None) or
            (leg.command == mx.NAV_RTL and self._rtl_phase == "land"))

    def _hold_setpoint(self, dt: float) -> Setpoint:
        pos, vel = self.shaper.step(dt, self._limits())
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=self.shaper.accel_ff(ACCEL_LEAD_S), yaw_rad=self._yaw_sp)

    def _auto_setpoint(self, dt: float) -> Setpoint:
        """AUTO: fly the current leg of the mission (see mission_exec.py)."""
        r = self.mission
        t = self.time_s
        if r.state != mx.ACTIVE:
            return self._hold_setpoint(dt)
        if r.leg is None:
            r.begin_leg(t, self.origin, self.home_ned, self._pos(), self.p["WPNAV_RADIUS"] / 100.0)
            self._apply_mission_side_effects()
            if r.leg is None:                                   # plan complete: hold here
                self.say(6, "Mission complete")
                self._enter_position_hold()
                return self._hold_setpoint(dt)
            self._start_leg(r.leg)
        leg = r.leg
        p = self._pos()
        c = leg.command
        if c == mx.NAV_TAKEOFF:
            if abs(p[2] - leg.target[2]) < 0.3:
                self._takeoff_alt_ned = None
                r.finish_leg()
            return self._hold_setpoint(dt)
        if c == mx.NAV_RTL:
            return self._land_setpoint(dt) if self._rtl_phase == "land" else self._rtl_setpoint(dt)
        if c == mx.NAV_LAND:
            if leg.target is not None:                         # first fly over the point
                if math.hypot(p[0] - leg.target[0], p[1] - leg.target[1]) < 0.5 \
                        and self.shaper.reached(0.3):
                    leg.target = None
                    self.land_detector.reset()
                return self._hold_setpoint(dt)
            return self._land_setpoint(dt)
        if c == mx.NAV_LOITER_TURNS:
            return self._circle_setpoint(dt, leg)
        # waypoint / loiter / delay
        if r.roi is not None:
            self._face(r.roi)
        dh = math.hypot(p[0] - leg.target[0], p[1] - leg.target[1])
        inside = dh <= leg.radius and abs(p[2] - leg.target[2]) <= max(1.0, leg.radius)
        if leg.hold_s <= 0.0 and c == mx.NAV_WAYPOINT:
            if inside:
                r.finish_leg()
        elif inside and (leg.arrived_t is not None or self.shaper.reached(0.2)
                         or c in (mx.NAV_DELAY, mx.CONDITION_DELAY)):
            if leg.arrived_t is None:
                leg.arrived_t = t
            elif t - leg.arrived_t >= leg.hold_s:
                r.finish_leg()
        return self._hold_setpoint(dt)

    def _start_leg(self, leg) -> None:
        c = leg.command
        p = self._pos()
        if c == mx.NAV_TAKEOFF:
            if self.landed:
                self._takeoff_alt_ned = leg.target[2]
                self.shaper.reset(p)
            self.shaper.set_goal(leg.target)
        elif c == mx.NAV_RTL:
            self._rtl_phase, self._rtl_phase_t = "climb", self.time_s
            z_rtl = self._rtl_z()
            self.shaper.set_goal((p[0], p[1], min(p[2], z_rtl)))
        elif c == mx.NAV_LAND:
            if leg.target is not None:
                self.shaper.set_goal(leg.target)
            self.land_detector.reset()
        elif c == mx.NAV_LOITER_TURNS:
            ce = leg.target
            leg.angle0 = math.atan2(p[1] - ce[1], p[0] - ce[0])
            leg.angle = 0.0
            self.shaper.set_goal((ce[0] + leg.circle_r * math.cos(leg.angle0),
                                  ce[1] + leg.circle_r * math.sin(leg.angle0), ce[2]))
        elif leg.target is not None:
            if self.mission.roi is None and c == mx.NAV_WAYPOINT and \
                    math.hypot(leg.target[0] - p[0], leg.target[1] - p[1]) > 3.0:
                self._face(leg.target)               # WP_YAW_BEHAVIOR 2: face next waypoint
            self.shaper.set_goal(leg.target)

    def _circle_setpoint(self, dt: float, leg) -> Setpoint:
        """NAV_LOITER_TURNS: reach the circle, then move the reference around it."""
        ce, rad = leg.target, leg.circle_r
        if leg.arrived_t is None:
            if self.shaper.reached(0.3):
                leg.arrived_t = self.time_s
            return self._hold_setpoint(dt)
        v = min(self._limits().speed_xy, math.sqrt(self.p["WPNAV_ACCEL"] / 100.0 * rad))
        w = v / rad
        leg.angle += w * dt
        a = leg.angle0 + leg.angle
        pos = (ce[0] + rad * math.cos(a), ce[1] + rad * math.sin(a), ce[2])
        vel = (-rad * w * math.sin(a), rad * w * math.cos(a), 0.0)
        acc = (-rad * w * w * math.cos(a), -rad * w * w * math.sin(a), 0.0)
        self._yaw_sp = wrap_pi(a + math.pi / 2)
        self.shaper.reset(pos, vel)
        if leg.angle >= 2 * math.pi * leg.turns:
            self.shaper.reset(pos)
            self.mission.finish_leg()
        return Setpoint(self.time_s, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=acc, yaw_rad=self._yaw_sp, yaw_rate_rad_s=w)

    def _face(self, target) -> None:
        p = self._pos()
        if math.hypot(target[0] - p[0], target[1] - p[1]) > 1.0:
            self._yaw_sp = math.atan2(target[1] - p[1], target[0] - p[0])

    def _apply_mission_side_effects(self) -> None:
        r = self.mission
        if r.speed is not None:
            self._speed_xy_override = r.speed
            r.speed = None
        if r.home_request is not None:
            req, r.home_request = r.home_request, None
            self.set_home(None if req == "here" else req)
        if r.yaw_cmd is not None:
            yaw, rel, direction = r.yaw_cmd
            r.yaw_cmd = None
            self._yaw_sp = wrap_pi(self._yaw_sp + direction * yaw) if rel else wrap_pi(yaw)

    def note_output(self, pwm, rotor, throttle_pct) -> None:
        self.last_pwm, self.last_rotor, self.throttle_pct = pwm, rotor, throttle_pct
