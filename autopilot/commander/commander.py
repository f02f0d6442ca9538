"""The commander: arming, failsafes and home; the flight modes produce one Setpoint per step.

Implements `VehicleApi` for the MAVLink layer: every call validates its input and forwards it to
the current mode (commander/modes/) or acts on the commander's own state. Which modes exist,
their numbers and properties come from the vehicle type's mode table (commander/vehicles/,
selected by `Airframe.vehicle`). Flight logic runs in simulated time; only the staleness of
pilot sticks and streamed targets (a ground station's traffic) is judged in wall-clock time.

Failsafes (decisions in failsafe.py and geofence.py, carried out here): GCS heartbeat loss,
battery, geofence, estimate loss (FS_EKF_ACTION), flight termination.
"""
from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import replace as _replace

from autopilot.commander import geofence as gf
from autopilot.commander import mission_exec as mx
from autopilot.commander.arm import ArmConfig, ArmTargets, joint_limits
from autopilot.commander.config import FailsafeConfig, ModeConfig
from autopilot.commander.failsafe import (BRAKE_LAND, LAND, RTL, TERMINATE, FailsafeState,
                                          batt_action, fence_action)
from autopilot.commander.full_pose import AttitudeReference
from autopilot.commander.mode_table import ModeTable
from autopilot.commander.modes.base import Mode
from autopilot.commander.modes.context import ModeContext
from autopilot.commander.prearm import prearm_failures
from autopilot.commander.vehicles import mode_table_for
from autopilot.types import (ArmTargetKind, Estimate, GpsSample, LandedState, SensorFrame,
                             Setpoint, SetpointKind, Vec3)
from autopilot.vehicle_api import (CommandResult, MavResult, SensorHealth, VehicleCapabilities,
                                   VehicleStatus)
from sitl.airframe import Airframe
from sitl.geo import GeoOrigin, geodetic_to_ned, ned_to_geodetic
from sitl.geometry import G, wrap_pi
from sitl.geometry import finite as _finite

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



class Commander:
    def __init__(self, airframe: Airframe, params, origin: GeoOrigin, estimator_name: str,
                 wall_clock=time.monotonic, missions=None,
                 capabilities: VehicleCapabilities | None = None,
                 modes: ModeTable | None = None):
        """`capabilities` default: from the airframe; `modes` default: the table of
        `airframe.vehicle` (commander/vehicles/)."""
        self.af = airframe
        self.p = params
        self.origin = origin
        self.estimator_name = estimator_name
        self.caps = capabilities if capabilities is not None \
            else VehicleCapabilities.from_airframe(airframe)
        self.modes = modes if modes is not None else mode_table_for(airframe.vehicle)
        self.cfg = ModeConfig.from_params(params)
        self.fs_cfg = FailsafeConfig.from_params(params)
        params.on_change(self._param_changed)
        self.messages: deque[tuple[int, str]] = deque(maxlen=64)   # (MAV_SEVERITY, text)
        weight = airframe.mass_kg * G
        self._weight_n = weight
        self._max_thrust_n = airframe.max_thrust_n()
        self.ctx = ctx = ModeContext(self.caps, self.cfg, weight / self._max_thrust_n, wall_clock,
                                     self.say, mx.MissionRunner(), self.set_home)
        ctx.origin = origin
        ctx.attitude = AttitudeReference(ctx, self._max_thrust_n)
        self._mode_objs: dict[int, Mode] = {e.number: e.behaviour(ctx) for e in self.modes.entries}
        self.mode: int = self.modes.roles.boot
        self._entry = self.modes.entry(self.mode)
        self._mode_obj = self._mode_objs[self.mode]
        self.landed_state = LandedState.ON_GROUND
        self.home: GeoOrigin | None = None
        self.home_locked = False          # set by DO_SET_HOME: arming keeps it (ArduPilot's lock)
        self._home_sigma_h = math.inf     # estimator's horizontal 1-sigma when home was taken
        self.time_s = 0.0
        self.frame: SensorFrame | None = None
        self.last_gps: GpsSample | None = None
        self.baro = (None, None, None)
        self._sticks: tuple[float, float, float, float] | None = None
        self._sticks_wall = -1e9
        self._armed_at = 0.0
        self._landed_since = 0.0
        self._thrust_frac = 0.0
        self._consumed_mah = 0.0
        self._energy_j = 0.0              # battery energy drawn, integral of V I dt [J]
        self.throttle_pct = 0
        self.last_pwm: tuple[float, ...] = ()
        self.last_rotor: tuple[float, ...] = ()
        self.link_up = False
        self._last_sp: Setpoint | None = None
        self.arm_count = 0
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
        self.actuator_failures: frozenset[int] = frozenset()   # 0-based motors failed (injected)
        self.detected_actuator_failures: frozenset[int] = frozenset()  # found by the allocator
        self._alloc_failed: frozenset[int] = frozenset()   # rotors out of the allocation
        self._fs_check_t = 0.0
        # the arm (issue #10; commander/arm.py): the held target, put on every Setpoint
        n_arm = self.caps.n_arm_joints
        self._arm_limits = joint_limits(airframe)
        self.arm_cfg = ArmConfig.from_params(params, n_arm, self._arm_limits) if n_arm else None
        self.arm_targets = ArmTargets(n_arm) if n_arm else None
        self.arm_telemetry = lambda: None           # set by the loop: () -> ArmTelemetry
        self._arm_clamp_said = -math.inf             # sim time of the last clamp STATUSTEXT
        self._arm_clamped = False
        ctx.set_servo = self.set_arm_servo

    # ------------------------------------------------------------------ shared state
    # the modes' state lives in the ModeContext; these are the commander's views of it
    @property
    def wall(self):
        return self.ctx.wall

    @wall.setter
    def wall(self, clock) -> None:
        self.ctx.wall = clock

    @property
    def armed(self) -> bool:
        return self.ctx.armed

    @armed.setter
    def armed(self, v: bool) -> None:
        self.ctx.armed = v

    @property
    def landed(self) -> bool:
        return self.ctx.landed

    @landed.setter
    def landed(self, v: bool) -> None:
        self.ctx.landed = v

    @property
    def home_ned(self) -> Vec3:
        return self.ctx.home_ned

    @property
    def est(self) -> Estimate | None:
        return self.ctx.est

    @property
    def est_health(self) -> dict[str, bool]:
        return self.ctx.est_health

    @property
    def shaper(self):
        return self.ctx.shaper

    @property
    def mission(self) -> mx.MissionRunner:
        return self.ctx.mission

    @property
    def land_detector(self):
        return self.ctx.land_detector

    @property
    def _pva(self):                      # the streamed trajectory sample (GUIDED)
        return self.ctx.targets.pva

    @property
    def _pose_att(self):                 # the streamed full attitude (GUIDED)
        return self.ctx.attitude.pose

    def _pos(self) -> Vec3:
        return self.ctx.pos()

    def _yaw(self) -> float:
        return self.ctx.yaw()

    # ------------------------------------------------------------------ helpers
    def say(self, severity: int, text: str) -> None:
        self.messages.append((severity, text))

    def _param_changed(self, name: str, value: float) -> None:
        """A parameter changed: the SI configs are built again (never converted per step)."""
        self.cfg = self.ctx.cfg = ModeConfig.from_params(self.p)
        self.fs_cfg = FailsafeConfig.from_params(self.p)
        if self.arm_cfg is not None and name.startswith(("ARM_J", "SERVO")):
            self.arm_cfg = ArmConfig.from_params(self.p, self.caps.n_arm_joints,
                                                 self._arm_limits)

    def _sticks_now(self):
        if self._sticks is None or self.wall() - self._sticks_wall > STICK_TIMEOUT_WALL_S:
            return None
        return self._sticks

    def _flying(self) -> bool:
        return self.armed and not self.ctx.landed

    # ------------------------------------------------------------------ arming
    def arm(self, force: bool = False) -> CommandResult:
        if self.armed:
            return CommandResult.ok()
        fails = self.prearm_failures()
        if force:
            fails = [f for f in fails if "simulator" in f]
        if fails:
            return CommandResult(MavResult.FAILED if not force else MavResult.DENIED,
                                 fails[0].replace("PreArm:", "Arm:") if force else fails[0])
        ctx = self.ctx
        self.armed = True
        self.arm_count += 1
        self._armed_at = self.time_s
        self._landed_since = self.time_s
        ctx.landed = True
        ctx.land_detector.reset()
        ctx.yaw_sp = ctx.yaw()
        ctx.hold_z = ctx.pos()[2]
        ctx.takeoff_alt_ned = None
        if not self.home_locked:
            self._set_home_here()                # ... and again on arming, unless a GCS set it
        self.say(6, "Arming motors")
        return CommandResult.ok()

    def disarm(self, force: bool = False) -> CommandResult:
        if not self.armed:
            return CommandResult.ok()
        if not self.ctx.landed and not force:
            return CommandResult(MavResult.DENIED, "Disarm: vehicle is flying (use force)")
        self._disarm("Disarming motors")
        return CommandResult.ok()

    def _disarm(self, why: str) -> None:
        self.armed = False
        self.ctx.landed = True
        self.landed_state = LandedState.ON_GROUND
        self.ctx.takeoff_alt_ned = None
        self.say(6, why)

    def terminate_flight(self) -> CommandResult:
        """DO_FLIGHTTERMINATION: motors off now, whatever the state (the vehicle falls)."""
        if self.armed:
            self.armed = False
            self.ctx.takeoff_alt_ned = None
            self.landed_state = LandedState.UNDEFINED
            self.ctx.landed = False
            self.say(0, "Flight terminated: motors stopped")
        return CommandResult.ok()

    def request_reboot(self) -> None:
        """PREFLIGHT_REBOOT_SHUTDOWN: the loop restarts the autopilot process after the ACK."""
        self.reboot_requested = True

    def prearm_failures(self) -> list[str]:
        needs_gps = self.estimator_name != "truth"
        sticks = self._sticks_now()
        v = self.frame.battery_voltage_v if self.frame else 0.0
        fc = self.fs_cfg
        return prearm_failures(
            checks_enabled=fc.arming_check, mode=self._entry, est_health=self.ctx.est_health,
            have_gps_fix=self.last_gps is not None and self.last_gps.fix_type >= 3,
            needs_gps=needs_gps, battery_v=v, arm_volt=fc.batt_arm_v,
            battery_enabled=fc.batt_monitor, throttle=sticks[2] if sticks else None,
            landed=self.ctx.landed, have_link=self.link_up)

    # ------------------------------------------------------------------ modes
    def set_mode(self, custom_mode: int) -> CommandResult:
        """DO_SET_MODE / SET_MODE: a number of this vehicle type's mode table."""
        t = self.modes
        try:
            m = int(custom_mode)
        except (ValueError, TypeError, OverflowError):
            m = None
        if m is None or not t.is_known(m):
            return CommandResult(MavResult.DENIED, f"Mode change failed: unknown mode {custom_mode}")
        e = t.entry(m)
        if e is None:
            return CommandResult(MavResult.DENIED, f"Mode change to {t.name(m)} failed: not implemented")
        mode = self._mode_objs[m]
        if mode.needs_mission and not self.mission.has_mission():
            return CommandResult(MavResult.DENIED, f"Mode change to {e.name} failed: no mission")
        if e.needs_position and not self.ctx.est_health.get("position", False):
            return CommandResult(MavResult.DENIED, f"Mode change to {e.name} failed: requires position")
        if mode.needs_home and self.home is None:
            return CommandResult(MavResult.DENIED, f"Mode change to {e.name} failed: no home")
        if m == self.mode:
            return CommandResult.ok()
        self._enter_mode(m)
        return CommandResult.ok()

    def _enter_mode(self, m: int) -> None:
        """Switch to mode number m: leave the old mode, common reset, enter the new one."""
        ctx = self.ctx
        if m != self.mode:
            self._mode_obj.exit()
        self.mode = m
        self._entry = self.modes.entry(m)
        new = self._mode_obj = self._mode_objs[m]
        ctx.rtl_phase = ""
        ctx.speed_xy_override = None
        ctx.hold_z = ctx.pos()[2]
        if self.caps.full_attitude:
            ctx.attitude.release()                  # the reference continues from the target
        else:
            ctx.yaw_sp = ctx.yaw()
        ctx.hold_here()
        if not new.keeps_takeoff:
            ctx.takeoff_alt_ned = None
        new.enter()
        self.say(6, f"Mode {self._entry.name}")
        roles = self.modes.roles
        if self.arm_targets is not None and m not in (roles.guided, roles.auto) \
                and self.arm_targets.release_world_tip(self._arm_present()):
            self.say(5, "Arm: tip target released, holding the joints")

    def land(self) -> CommandResult:
        if not self.ctx.est_health.get("attitude", False):
            return CommandResult(MavResult.DENIED, "Land: no attitude estimate")
        if self.mode != self.modes.roles.land:
            self._enter_mode(self.modes.roles.land)
        return CommandResult.ok()

    def return_to_launch(self) -> CommandResult:
        return self.set_mode(self.modes.roles.rtl)

    # ------------------------------------------------------------------ GUIDED requests
    def _guided_name(self) -> str:
        return self.modes.name(self.modes.roles.guided)

    def takeoff(self, alt_rel_m: float) -> CommandResult:
        if not _finite(alt_rel_m):
            alt_rel_m = 0.0
        if alt_rel_m <= 0:
            alt_rel_m = self.cfg.pilot_takeoff_alt_m
        if alt_rel_m <= 0 or alt_rel_m > 1000:
            return CommandResult(MavResult.DENIED, f"Takeoff: altitude {alt_rel_m:g} m out of range")
        if not self._mode_obj.accepts_guided_targets:
            return CommandResult(MavResult.DENIED, f"Takeoff: needs {self._guided_name()} mode")
        if not self.armed:
            return CommandResult(MavResult.DENIED, "Takeoff: vehicle not armed")
        if not self.ctx.landed:
            return CommandResult(MavResult.FAILED, "Takeoff: already flying")
        return self._mode_obj.takeoff(alt_rel_m)

    def reposition(self, pos_ned_m: Vec3, yaw_rad: float | None, change_mode: bool) -> CommandResult:
        if len(pos_ned_m) != 3 or not all(isinstance(v, float) or isinstance(v, int) for v in pos_ned_m):
            return CommandResult(MavResult.DENIED, "Reposition: bad position")
        if not self._mode_obj.accepts_guided_targets:
            if not change_mode:
                return CommandResult(MavResult.DENIED, f"Reposition: not in {self._guided_name()}")
            r = self.set_mode(self.modes.roles.guided)
            if r.result != MavResult.ACCEPTED:
                return r
        return self._mode_obj.reposition(pos_ned_m, yaw_rad)

    def set_guided_target(self, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                          yaw_rate_rad_s, sample_time_s: float | None = None) -> CommandResult:
        if not self._mode_obj.accepts_guided_targets:
            return CommandResult(MavResult.DENIED, f"Target ignored: not in {self._guided_name()}")
        return self._mode_obj.set_target(pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                                         yaw_rate_rad_s, sample_time_s)

    def set_attitude_target(self, q_ned_frd, thrust: float | None,
                            body_rates_frd_rad_s: Vec3 | None = None,
                            thrust_body: Vec3 | None = None,
                            sample_time_s: float | None = None) -> CommandResult:
        """SET_ATTITUDE_TARGET in GUIDED: a full attitude target for full-attitude vehicles
        (full_pose.py), ArduCopter's attitude + climb-rate thrust otherwise (modes/guided.py)."""
        if not self._mode_obj.accepts_guided_targets:
            return CommandResult(MavResult.DENIED,
                                 f"Attitude target ignored: not in {self._guided_name()}")
        if self.caps.full_attitude:
            return self.ctx.attitude.set_target(q_ned_frd, thrust, body_rates_frd_rad_s,
                                                thrust_body, sample_time_s)
        return self._mode_obj.set_attitude(q_ned_frd, thrust)

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        if not _finite(x, y, z, r):
            return
        c = lambda v, lo, hi: max(lo, min(hi, float(v)))
        self._sticks = (c(x, -1, 1), c(y, -1, 1), c(z, 0, 1), c(r, -1, 1))
        self._sticks_wall = self.wall()

    def change_speed(self, speed_m_s: float) -> CommandResult:
        if not _finite(speed_m_s) or speed_m_s < -1:
            return CommandResult(MavResult.DENIED, "Change speed: invalid")
        if speed_m_s < 0:     # -1: no change (spec)
            return CommandResult.ok()
        if speed_m_s > 50:
            return CommandResult(MavResult.DENIED, "Change speed: too fast")
        self.ctx.speed_xy_override = max(0.2, speed_m_s)
        return CommandResult.ok()

    def condition_yaw(self, yaw_rad: float, rate_rad_s: float, relative: bool,
                      direction: int) -> CommandResult:
        if not _finite(yaw_rad):
            return CommandResult(MavResult.DENIED, "Condition yaw: invalid angle")
        t = self.modes
        if self.mode not in (t.roles.guided, t.roles.auto) or not self.armed:
            return CommandResult(MavResult.DENIED, f"Condition yaw: needs {self._guided_name()} "
                                                   "and armed")
        ctx = self.ctx
        if relative:
            sgn = -1.0 if direction == -1 else 1.0
            ctx.yaw_sp = wrap_pi(ctx.yaw_sp + sgn * yaw_rad)
        else:
            ctx.yaw_sp = wrap_pi(yaw_rad)
        return CommandResult.ok()

    # ------------------------------------------------------------------ the arm
    def _arm_present(self) -> tuple[float, ...]:
        """The joints' present reference: the joint target if one is held, else the
        controller's r_d(t), else the measured angles."""
        t = self.arm_targets.target
        if t.kind == ArmTargetKind.JOINTS:
            return t.joint_rad
        tel = self.arm_telemetry()
        if tel is not None and tel.joint_target_rad:
            return tuple(tel.joint_target_rad)
        est = self.ctx.est
        return tuple(est.joint_angle_rad) if est is not None else ()

    def set_arm_joints(self, joint_rad) -> CommandResult:
        """DO_SET_SERVO / DO_SET_ACTUATOR (any mode, armed or not: ArduPilot's servo
        semantics); values [rad], None = unchanged. DENIED without an arm / out of range."""
        if self.arm_targets is None:
            return CommandResult(MavResult.UNSUPPORTED, "Arm: this airframe has no arm")
        vals = []
        for v in joint_rad:
            if v is None:
                vals.append(None)
            elif not isinstance(v, (int, float)):
                return CommandResult(MavResult.DENIED, "Arm: bad joint value")
            else:
                vals.append(float(v))
        return self.arm_targets.set_joints(self.arm_cfg, vals, self._arm_present())

    def set_arm_servo(self, channel: int, pwm: float) -> CommandResult:
        """DO_SET_SERVO (commands and mission items): PWM on a joint's output channel."""
        if self.arm_cfg is None:
            return CommandResult(MavResult.UNSUPPORTED, "Arm: this airframe has no arm")
        j = self.arm_cfg.joint_of_servo(int(channel)) if _finite(channel) else None
        if j is None:
            chans = ", ".join(str(x.servo) for x in self.arm_cfg.joints)
            return CommandResult(MavResult.DENIED, f"Servo {channel}: not an arm channel ({chans})")
        try:
            rad = self.arm_cfg.joints[j].pwm_to_rad(float(pwm))
        except (ValueError, TypeError) as exc:
            return CommandResult(MavResult.DENIED, f"Servo {channel}: {exc}")
        vals = [None] * len(self.arm_cfg.joints)
        vals[j] = rad
        return self.set_arm_joints(vals)

    def set_arm_tip(self, tip_ned_m: Vec3 | None, tip_frd_m: Vec3 | None) -> CommandResult:
        """SET_POSITION_TARGET_LOCAL_NED to the arm: a tip target, GUIDED only (as any
        streamed target); the controller clamps it to the workspace."""
        if self.arm_targets is None:
            return CommandResult(MavResult.UNSUPPORTED, "Arm: this airframe has no arm")
        if not self._mode_obj.accepts_guided_targets:
            return CommandResult(MavResult.DENIED,
                                 f"Arm tip target ignored: not in {self._guided_name()}")
        return self.arm_targets.set_tip(tip_ned_m, tip_frd_m)

    def note_arm_clamp(self, clamped: bool, reason: str) -> None:
        """The controller clamped the tip target to the workspace: a STATUSTEXT when it starts,
        then at most one every 5 s (sim) while it lasts."""
        if clamped and (not self._arm_clamped or self.time_s - self._arm_clamp_said >= 5.0):
            self._arm_clamp_said = self.time_s
            self.say(4, f"Arm: tip target clamped: {reason}" if reason
                     else "Arm: tip target clamped to the workspace")
        self._arm_clamped = bool(clamped)

    # ------------------------------------------------------------------ missions
    def _plan_changed(self, mission_type: int) -> None:
        if mission_type == 1 and self.missions is not None:
            self.fence = gf.build_fence(self.missions.items(1), self.origin)
            for w in self.fence.warnings:
                self.say(4, f"Fence: {w}")
        if mission_type != 0 or self.missions is None:
            return
        r = self.mission
        was_active = r.state == mx.ACTIVE
        seq = r.seq
        r.load(self.missions.items(0))
        if was_active and r.has_mission():
            r.start(min(max(seq, 1), len(r.items) - 1))
        elif self.mode == self.modes.roles.auto:
            self._enter_mode(self.modes.roles.loiter)

    def mission_set_current(self, seq: int) -> CommandResult:
        try:
            seq = int(seq)
        except (TypeError, ValueError, OverflowError):
            return CommandResult(MavResult.DENIED, "Mission: bad item number")
        if not self.mission.set_current(seq):
            return CommandResult(MavResult.DENIED, f"Mission: no item {seq}")
        if self.mode == self.modes.roles.auto:
            self.mission.state = mx.ACTIVE
        return CommandResult.ok()

    def mission_start(self, first: int, last: int) -> CommandResult:
        r = self.mission
        if not r.has_mission():
            return CommandResult(MavResult.DENIED, "Mission: no mission")
        if not self.ctx.est_health.get("position", False):
            return CommandResult(MavResult.DENIED, "Mission: requires position")
        try:
            first = int(first) if first == first else 0
        except (TypeError, ValueError, OverflowError):
            first = 0
        if first < 0 or first >= len(r.items):
            return CommandResult(MavResult.DENIED, f"Mission: no item {first}")
        if self.mode != self.modes.roles.auto:
            self._enter_mode(self.modes.roles.auto)
        r.start(first)
        return CommandResult.ok()

    def drain_mission_reached(self) -> list[int]:
        return self.mission.drain_reached()

    # ------------------------------------------------------------------ home
    def set_home(self, home: GeoOrigin | None, lock: bool = True) -> CommandResult:
        """DO_SET_HOME. A ground station's home is locked (arming keeps it); a mission item's
        is not (ArduCopter: set_home(loc, lock) with lock only for the command)."""
        if home is None:
            if self.ctx.est is None:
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
        self.home, self.ctx.home_ned = home, ned
        self.home_locked = self.home_locked or lock
        return CommandResult.ok()

    def _update_home_disarmed(self) -> None:
        """Home at the first trusted position, then, while disarmed, taken again each time the
        estimator's horizontal 1-sigma has shrunk by a fifth since. A filter's first trusted
        fix is still rough, so a home taken once would stay that far from where the vehicle
        stands; refinement stops by itself once sigma stops shrinking (docs/autopilot.md).
        Home is pushed to the links on every change (gcs.py), as ArduPilot does. Estimators
        without covariance (truth, complementary) keep the first home."""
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
        p = self.ctx.pos()
        self.ctx.home_ned = p
        self.home = GeoOrigin(*ned_to_geodetic(self.origin, *p))

    # ------------------------------------------------------------------ failsafes
    def _check_failsafes(self) -> None:
        """GCS loss, battery, geofence and estimate loss (failsafe.py decides, this acts)."""
        fc = self.fs_cfg
        action, msg = self.fs.gcs_check(fc.gcs_enable, fc.gcs_timeout_s,
                                        self.gcs_heartbeat_wall(), self.wall(), self._flying())
        if msg:
            self.say(2 if action else 4, msg)
        if action:
            self._failsafe(action, "GCS")
        if self.frame is not None and fc.batt_monitor:
            cap = fc.batt_capacity_mah
            level = self.fs.battery_check(
                self.time_s, self.frame.battery_voltage_v, cap - self._consumed_mah,
                fc.batt_low_v, fc.batt_crit_v, fc.batt_low_mah, fc.batt_crit_mah)
            if level:
                name = "critical" if level == 2 else "low"
                act = fc.batt_crit_action if level == 2 else fc.batt_low_action
                self.say(2, f"Battery {name}: {self.frame.battery_voltage_v:.2f} V, "
                            f"{max(0.0, cap - self._consumed_mah):.0f} mAh left")
                if self._flying():
                    self._failsafe(batt_action(act), f"Battery {name}")
        self._check_fence()
        self._check_estimate()

    def _check_estimate(self) -> None:
        """EKF failsafe (ArduPilot FS_EKF_ACTION): flying in a mode that needs a position and
        the estimator has lost it for 1 s -> 1 LAND, 2 ALT_HOLD, 3 LAND even in STABILIZE."""
        act = self.fs_cfg.ekf_action
        good = self.ctx.est_health.get("position", False)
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
        roles = self.modes.roles
        if self._entry.needs_position or self.mode == roles.land or act == 3:
            self._ekf_fs = True
            self.say(2, "EKF failsafe: position estimate lost")
            if act == 2:
                self._enter_mode(roles.alt_hold)
            elif self.mode != roles.land:
                self._enter_mode(roles.land)

    def _check_fence(self) -> None:
        cfg = self.cfg
        if not cfg.fence_enable or self.ctx.est is None or not self.armed:
            self.fs.fence_breach = 0
            self.fs.fence_latched = False
            return
        breach = gf.check(self.ctx.pos(), self.ctx.home_ned, self.fence, cfg.fence_type,
                          cfg.fence_alt_max_m, cfg.fence_alt_min_m, cfg.fence_radius_m,
                          cfg.fence_margin_m)
        if breach and not self.fs.fence_breach:
            self.fs.fence_breach_count += 1
            self.fs.fence_breach_time_s = self.time_s
            kind = {gf.BREACH_MAXALT: "max altitude", gf.BREACH_MINALT: "min altitude",
                    gf.BREACH_BOUNDARY: "boundary"}[breach]
            self.say(2, f"Fence breach: {kind}")
            if not self.fs.fence_latched and self._flying():
                self.fs.fence_latched = True
                self._failsafe(fence_action(cfg.fence_action), "Fence")
        elif not breach and self.fs.fence_breach:
            self.say(6, "Fence breach cleared")
            self.fs.fence_latched = False
        self.fs.fence_breach = breach

    def _failsafe(self, action: str, source: str) -> None:
        roles = self.modes.roles
        if action == TERMINATE:
            self.terminate_flight()
            return
        if action == RTL and self.home is not None and self.ctx.est_health.get("position", False):
            if self.mode != roles.rtl:
                self._enter_mode(roles.rtl)
                self.say(2, f"{source} failsafe: RTL")
            return
        if action in (RTL, LAND, BRAKE_LAND):
            if self.mode != roles.land:
                self._enter_mode(roles.land)
                self.say(2, f"{source} failsafe: LAND")

    def inject_fault(self, spec: dict) -> CommandResult:
        """MAV_CMD_INJECT_FAILURE, forwarded to simbridge as a fault spec (docs/faults.md).

        A `{"motor": {"instance": k, "mode": "off" | "ok"}}` spec (k: 1-based motor, 0 = all)
        is checked against the airframe's motors and, once sent, recorded in
        `actuator_failures` (0-based indices of the motors failed by command)."""
        motor = spec.get("motor") if isinstance(spec, dict) else None
        failed = None
        if motor is not None:
            n = self.caps.n_motors
            k, mode = motor.get("instance"), motor.get("mode")
            if not isinstance(k, int) or isinstance(k, bool) or not 0 <= k <= n:
                return CommandResult(MavResult.DENIED,
                                     f"Fault: no motor {k} (motors 1..{n}, 0 = all)")
            if mode not in ("off", "ok"):
                return CommandResult(MavResult.DENIED, f"Fault: bad motor mode {mode!r}")
            which = set(range(n)) if k == 0 else {k - 1}
            failed = self.actuator_failures | which if mode == "off" \
                else self.actuator_failures - which
        if self.physics_control is None:
            return CommandResult(MavResult.FAILED, "Fault: no physics link")
        try:
            self.physics_control({"fault": spec})
        except OSError as exc:
            return CommandResult(MavResult.FAILED, f"Fault: {exc}")
        if failed is None:
            self.say(4, f"Fault injected: {spec}")
            return CommandResult.ok()
        self.actuator_failures = frozenset(failed)
        k, mode = motor["instance"], motor["mode"]
        what = "all motors" if k == 0 else f"motor {k}"
        if mode == "off":
            self.say(2, f"Fault injected: {what} off")
        else:
            self.say(6, f"Fault cleared: {what} restored")
        return CommandResult.ok()

    # ------------------------------------------------------------------ status
    def status(self) -> VehicleStatus:
        ctx = self.ctx
        est = ctx.est or Estimate(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0),
                                  (0.0, 0.0, 0.0), valid_attitude=False, valid_position=False)
        fails = tuple(self.prearm_failures())
        key = (self.cfg.fence_enable, bool(self.fs.fence_breach),
               self.frame is not None, self.baro[0] is not None,
               self.last_gps is not None and self.last_gps.fix_type >= 3,
               bool(ctx.est_health.get("attitude")), not fails,
               not (self.actuator_failures or self.detected_actuator_failures))
        sensors = self._health_cache.get(key)
        if sensors is None:
            sensors = self._health_cache[key] = _sensor_health(*key)
        fs = self.frame
        bat_v = fs.battery_voltage_v if fs else 0.0
        bat = self.af.battery
        span = bat.cells * (bat.cell_full_v - bat.cell_empty_v)
        cap = self.fs_cfg.batt_capacity_mah
        remaining = int(max(0.0, min(100.0, 100.0 * (1.0 - self._consumed_mah / cap)))) if cap > 0 else -1
        if self.armed and not ctx.landed:
            sysstat = MAV_STATE_ACTIVE
        else:
            sysstat = MAV_STATE_STANDBY if self.frame is not None else MAV_STATE_BOOT
        r = self.mission
        return VehicleStatus(
            time_s=self.time_s, armed=self.armed, custom_mode=int(self.mode),
            guided_active=self._entry.guided,
            landed_state=self.landed_state, system_status=sysstat, estimate=est,
            origin=self.origin, home=self.home, home_ned_m=ctx.home_ned, gps=self.last_gps,
            baro_alt_m=self.baro[0], baro_pressure_pa=self.baro[1], baro_temperature_c=self.baro[2],
            battery_voltage_v=bat_v, battery_current_a=fs.battery_current_a if fs else 0.0,
            battery_remaining_pct=remaining, battery_consumed_mah=self._consumed_mah,
            battery_energy_j=self._energy_j,
            throttle_pct=self.throttle_pct, rotor_speed_rad_s=self.last_rotor, pwm_us=self.last_pwm,
            sensors=sensors,
            prearm_ok=not fails, prearm_failures=fails,
            target_pos_ned_m=tuple(ctx.shaper.goal) if self.armed else None,
            airspeed_m_s=est.airspeed.airspeed_m_s if est.airspeed is not None else 0.0,
            mission_seq=min(r.seq, max(0, len(r.items) - 1)),
            mission_state=r.state,
            fence_breached=self.fs.fence_breach,
            setpoint=self._last_sp if self.armed else None,
            attitude_target=self.attitude_target if self.armed else None,
            arm=self.arm_telemetry if self.arm_targets is not None else None,
            extra={"span_v": span, "ekf": self.estimator_report()}, truth=fs)

    # ------------------------------------------------------------------ per step
    def update(self, frame: SensorFrame, est: Estimate, est_health: dict[str, bool],
               thrust_n: float, dt: float) -> Setpoint:
        """Failsafes, then the current mode's setpoint for this step."""
        ctx = self.ctx
        self.time_s = ctx.time_s = frame.time_s
        self.frame = frame
        ctx.est = est
        ctx.est_health = est_health
        self.link_up = True
        if frame.gps is not None:
            self.last_gps = frame.gps
        if frame.baro_alt_m is not None:
            self.baro = (frame.baro_alt_m, frame.baro_pressure_pa, frame.baro_temperature_c)
        self._consumed_mah += frame.battery_current_a * dt / 3.6
        self._energy_j += frame.battery_voltage_v * frame.battery_current_a * dt
        weight = self._weight_n
        self._thrust_frac = thrust_n / weight if weight > 0 else 0.0
        if (not self.armed and not self.home_locked and est_health.get("position")
                and est.valid_position):
            self._update_home_disarmed()   # ArduPilot: home at the first position fix ...
        if self.time_s - self._fs_check_t >= 0.1:         # failsafes and fence at 10 Hz
            self._fs_check_t = self.time_s
            self._check_failsafes()
        if not self.armed:
            self.landed_state = LandedState.ON_GROUND
            sp = self._with_attitude(Setpoint(frame.time_s, SetpointKind.IDLE), dt)
            return sp if self.arm_targets is None else _replace(sp, arm=self.arm_targets.target)
        ctx.sticks = self._sticks_now()
        sp = self._mode_obj.update(dt)
        self._update_landed(sp)
        if ctx.landed and not self._wants_to_fly(sp):
            if self.time_s - self._landed_since > self.cfg.disarm_delay_s > 0:
                self._disarm("Disarming: landed")
            sp = Setpoint(frame.time_s, SetpointKind.IDLE)
        sp = self._with_attitude(sp, dt)
        if self.arm_targets is not None:
            sp = _replace(sp, arm=self.arm_targets.target)
        self._last_sp = sp
        return sp

    def _with_attitude(self, sp: Setpoint, dt: float) -> Setpoint:
        """Full-attitude vehicles: q_ned_frd on every setpoint (full_pose.py)."""
        if not self.caps.full_attitude:
            return sp
        return self.ctx.attitude.apply(sp, dt, self._mode_obj)

    def _wants_to_fly(self, sp: Setpoint) -> bool:
        if sp.kind == SetpointKind.ATTITUDE:
            return sp.thrust_norm * self._max_thrust_n > 0.3 * self._weight_n
        if sp.kind in (SetpointKind.POSITION, SetpointKind.ATTITUDE_ALT):
            z_now = self.ctx.pos()[2]
            return (sp.pos_ned_m[2] < z_now - 0.2 and sp.use_position_z) or sp.vel_ned_m_s[2] < -0.2
        return False

    def _update_landed(self, sp: Setpoint) -> None:
        ctx = self.ctx
        est = ctx.est
        if ctx.landed:
            if self._wants_to_fly(sp):
                # lift-off once the vehicle leaves the ground
                if est.pos_ned_m[2] < ctx.home_ned[2] - 0.3 or est.vel_ned_m_s[2] < -0.3:
                    ctx.landed = False
                    self.landed_state = LandedState.TAKEOFF if ctx.takeoff_alt_ned is not None \
                        else LandedState.IN_AIR
                    ctx.land_detector.reset()
                    self.say(6, "Took off")
            else:
                self.landed_state = LandedState.ON_GROUND
            return
        descending = (sp.kind == SetpointKind.ATTITUDE and sp.thrust_norm < 0.3) or \
            sp.vel_ned_m_s[2] > 0.1 or (sp.use_position_z and sp.pos_ned_m[2] > est.pos_ned_m[2] + 0.5)
        if self.landed_state == LandedState.TAKEOFF and ctx.takeoff_alt_ned is not None \
                and est.pos_ned_m[2] < ctx.takeoff_alt_ned + 0.5:
            self.landed_state = LandedState.IN_AIR
            ctx.takeoff_alt_ned = None
        elif self.landed_state != LandedState.TAKEOFF:
            self.landed_state = LandedState.LANDING if self._mode_obj.landing() \
                else LandedState.IN_AIR
        if ctx.land_detector.update(self.time_s, est.vel_ned_m_s[2], est.accel_ned_m_s2[2],
                                    self._thrust_frac, descending):
            ctx.landed = True
            self.landed_state = LandedState.ON_GROUND
            self._landed_since = self.time_s
            self.say(6, "Landed")
            if self._mode_obj.touchdown():
                self._disarm("Disarming: land complete")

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
