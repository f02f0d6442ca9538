"""The autopilot process: one readable pipeline per lockstep frame.

    frame  = physics.exchange(out)                 # actuator frame N out, state N in (lockstep)
    est    = estimator.update(frame)               # truth, EKF or complementary filter
    est    = com.update(est, frame)                # the base -> the system CoM (arm airframes)
    sp     = commander.update(frame, est, ...)     # arming, modes, take-off/landing -> setpoint
    phase  = phase.update(est, sp)                 # FlightPhase (multicopters: HOVER)
    fb     = monitor.update(frame, out, told, ..)  # rotor-speed feedback -> failed rotors
    wrench = controller.update(est, sp, status)    # laws -> body wrench (status: anti-windup)
    out, status = allocator.allocate(wrench, phase, fb, motors)   # -> named outputs + PWM
    gcs.service(commander.status())                # MAVLink in/out, at its own rates

The stages' contracts: autopilot/estimation/base.py, control/base.py, control/phase.py,
allocation/base.py, allocation/rotor_monitor.py. Each declares the parameter prefixes it
consumes and re-reads them in configure(). Logging, telemetry feedback and failure reports run
beside the pipeline (`_record`); profiling wraps the stage objects (`--profile-out`).

Simulated time comes only from the physics timestamps. `speedup` paces it to the wall clock
(1 = real time, 0 = as fast as possible).
"""
from __future__ import annotations

import json
import logging
import math
import signal
import time
from dataclasses import dataclass
from pathlib import Path

from autopilot.allocation.effectiveness import EffectivenessAllocator
from autopilot.allocation.rotor_monitor import RotorFailureDetector
from autopilot.allocation.tiltrotor_allocator import TiltrotorAllocator
from autopilot.app.arm_telemetry import ArmTelemetrySource
from autopilot.app.physics_link import PhysicsLink, PhysicsLinkTimeout
from autopilot.app.sensor_frame import StateLineError, parse_state
from autopilot.commander.commander import Commander
from autopilot.commander.full_pose import body_rates_from_euler
from autopilot.control.full_pose import FullPoseController, full_pose_config_from_params
from autopilot.control.hexarm.controller import HexarmController, hexarm_config_from_params
from autopilot.control.os4_controller import Os4Controller, os4_config_from_params
from autopilot.control.tiltrotor.controller import (TiltrotorController,
                                                    tiltrotor_config_from_params)
from autopilot.estimation.airspeed import NoAirspeed, make_airspeed_stage
from autopilot.estimation.com_reference import make_com_reference
from autopilot.estimation.truth import TruthEstimator
from autopilot.mission.store import MissionStore
from autopilot.params.store import ParamStore, load_schema
from autopilot.control.phase import PHASES
from autopilot.vehicle_api import VehicleCapabilities, arm_joint_count
from autopilot.types import (ActuatorCommand, AllocatorStatus, MotorState, SensorFrame, Setpoint,
                             SetpointKind)
from sitl import sim_params
from sitl.airframe import Airframe
from sitl.geo import GeoOrigin
from sitl.geometry import euler_to_quat

log = logging.getLogger(__name__)

STAGES = ("physics", "parse", "estimator", "commander", "controller", "allocator", "overlap",
          "pacing", "est_idle")         # est_idle: estimator work done in the overlap (part of it)


def make_estimator(params, origin: GeoOrigin):
    """AHRS_EKF_TYPE: 10 simulator truth, 3 EKF, 0 complementary filter."""
    kind = int(params["AHRS_EKF_TYPE"])
    if kind == 10:
        return TruthEstimator()
    if kind == 3:
        from autopilot.estimation.ekf import EkfEstimator
        return EkfEstimator(origin, params)
    from autopilot.estimation.complementary import ComplementaryEstimator
    return ComplementaryEstimator(origin, params)


CONTROLLERS = {"os4": (Os4Controller, os4_config_from_params),
               "full_pose": (FullPoseController, full_pose_config_from_params),
               "hexarm": (HexarmController, hexarm_config_from_params),
               "tiltrotor": (TiltrotorController, tiltrotor_config_from_params)}
# `fixed_rotor_mixer` and `tilt_modules`: the names older airframe files use
ALLOCATORS = {"effectiveness": EffectivenessAllocator, "fixed_rotor_mixer": EffectivenessAllocator,
              "tilt_modules": EffectivenessAllocator, "tiltrotor": TiltrotorAllocator}


def motor_state(sp: Setpoint, armed: bool) -> MotorState:
    if not armed:
        return MotorState.OFF
    return MotorState.SPIN_ARM if sp.kind == SetpointKind.IDLE else MotorState.RUN


def _timed(fn, prof: dict, key: str):
    """fn, adding its wall time to prof[key] (profiling wraps the stage objects' methods)."""
    pc = time.perf_counter

    def run(*a):
        t0 = pc()
        r = fn(*a)
        prof[key] += pc() - t0
        return r
    return run


@dataclass
class AutopilotOptions:
    physics_host: str = "127.0.0.1"
    physics_port: int = 9002
    speedup: float = 1.0
    mavlink_urls: tuple[str, ...] = ()
    sysid: int = 1
    state_dir: Path | None = None
    exit_after_s: float | None = None       # stop after this much simulated time (benchmarks)
    profile_out: Path | None = None
    physics_timeout_s: float | None = None  # give up if physics never answers (None: wait)
    on_ready: object = None                 # called once after the first physics frame
    log_mode: str = "full"                  # full | tlog | none (autopilot.logs.LOG_MODES)
    log_keep: int = 10                      # numbered runs kept in <state_dir>/logs (0: all)
    log_max_mb: float | None = 256.0        # cap of each high-rate log per run (None: none)


class Autopilot:
    def __init__(self, airframe: Airframe, origin: GeoOrigin, opts: AutopilotOptions):
        self.af = airframe
        self.opts = opts
        self.origin = origin
        storage = opts.state_dir / "params.parm" if opts.state_dir else None
        self._link: PhysicsLink | None = None      # set by run()
        self.params = ParamStore(load_schema(), airframe.parameters, storage)
        self.params.set("SYSID_THISMAV", opts.sysid, persist=False)
        self.estimator = make_estimator(self.params, origin)
        self.com = make_com_reference(airframe)
        self.airspeed = (make_airspeed_stage(airframe, self.params)  # wings / pitot
                         or NoAirspeed())                           # neither: passes through
        ctl_cls, ctl_cfg = CONTROLLERS[airframe.controller]
        self.controller = ctl_cls(airframe, ctl_cfg(self.params))
        self.allocator = ALLOCATORS[airframe.allocator](airframe)
        self.phase = PHASES["hover"]()
        self.monitor = RotorFailureDetector(self.allocator.rotor_max_speed)
        for stage in (self.allocator, self.monitor, self.phase):
            stage.configure(self.params)
        self.missions = MissionStore(opts.state_dir)
        caps = VehicleCapabilities(full_attitude=self.controller.accepts_full_attitude,
                                   n_motors=airframe.n_rotors,
                                   n_arm_joints=arm_joint_count(airframe))
        self.commander = Commander(airframe, self.params, origin, self.estimator.name,
                                   missions=self.missions, capabilities=caps)
        self.commander.estimator_report = self._estimator_report
        self.commander.attitude_target = self._attitude_target
        self.arm_telemetry = None                # airframes with an arm: the arm's telemetry
        if caps.n_arm_joints:
            self.arm_telemetry = ArmTelemetrySource(self.controller, airframe)
            self.commander.arm_telemetry = self.arm_telemetry
        self._report_cache = (-1.0, None)
        self.params.on_change(self._param_changed)
        from autopilot.logs import open_logs
        self.logs = open_logs(opts.state_dir if opts.log_mode != "none" else None,
                              meta={"airframe": airframe.name,
                                    "airframe_path": airframe.source_path,
                                    "estimator": self.estimator.name,
                                    "frame_rate_hz": int(self.params["SCHED_LOOP_RATE"])},
                              flight=opts.log_mode == "full", sensors=opts.log_mode == "full",
                              keep=opts.log_keep, max_mb=opts.log_max_mb)
        self.gcs = None
        if opts.mavlink_urls:
            from autopilot.mavlink.gcs import GcsService
            self.gcs = GcsService(list(opts.mavlink_urls), opts.sysid, airframe, self.params,
                                  self.commander, missions=self.missions,
                                  state_dir=opts.state_dir, tlog=self.logs.tlog,
                                  capabilities=self.commander.caps, modes=self.commander.modes)
            self.commander.gcs_heartbeat_wall = self.gcs.last_gcs_heartbeat_wall
        for w in self.params.load_warnings + self.missions.load_warnings + self.logs.warnings:
            self.commander.say(4, f"Storage: {w}")
        self.frame_rate = int(self.params["SCHED_LOOP_RATE"])
        self.out: ActuatorCommand
        self.status: AllocatorStatus
        self.out, self.status = self.allocator.idle(0.0, False)
        self._last_sp: Setpoint | None = None
        self.prof = {k: 0.0 for k in STAGES}
        if opts.profile_out:
            self._wrap_for_profile()
        self.frames = 0
        self.reboot = False
        self._defer_logs = False
        self._pending_log = None
        self._pending_raw = b""
        self._gcs_now = False
        self._gcs_dt = 0.0
        self._stop = False
        self._loop_t0: float | None = None
        self._events = None
        if opts.state_dir:
            logdir = Path(opts.state_dir) / "logs"
            logdir.mkdir(parents=True, exist_ok=True)
            self._events = open(logdir / "events.txt", "a", buffering=1)

    # ---------------------------------------------------------------- configuration
    def _stages(self):
        return (self.estimator, self.controller, self.phase, self.monitor, self.allocator,
                self.airspeed)

    def _push_sim_params(self, names) -> None:
        """Send SIM_* values to the physics (docs/sim_params.md): all of them when the link
        starts, one when a ground station changes it. Applied there before the next frame."""
        if self._link is not None:
            self._link.send_control({"sim_params": {n: self.params[n] for n in sorted(names)}})

    def _param_changed(self, name: str, value: float) -> None:
        if name in sim_params.names():
            self._push_sim_params((name,))
            return
        if name == "AHRS_EKF_TYPE" and not self.commander.armed:
            self.estimator = make_estimator(self.params, self.origin)
            if self.opts.profile_out:
                self.estimator.update = _timed(self.estimator.update, self.prof, "estimator")
            self.commander.estimator_name = self.estimator.name
            self._report_cache = (-1.0, None)
            self.commander.say(6, f"Estimator: {self.estimator.name}")
            return
        for stage in self._stages():
            if name.startswith(stage.param_prefixes):
                stage.configure(self.params)

    def _wrap_for_profile(self) -> None:
        """--profile-out: time each stage by wrapping its method (nothing inside step)."""
        p = self.prof
        self.estimator.update = _timed(self.estimator.update, p, "estimator")
        self.commander.update = _timed(self.commander.update, p, "commander")
        self.controller.update = _timed(self.controller.update, p, "controller")
        self.allocator.allocate = _timed(self.allocator.allocate, p, "allocator")

    def _estimator_report(self) -> dict:
        """Estimator.report() at most at 10 Hz of sim time (telemetry needs no more; the EKF's
        report costs several microseconds)."""
        t, rep_ = self._report_cache
        now = self.commander.time_s
        if rep_ is None or now - t >= 0.1 or now < t:
            rep_ = self.estimator.report()
            self._report_cache = (now, rep_)
        return rep_

    def _attitude_target(self):
        """(q_ned_frd, body-rate feed-forward, thrust 0..1 of max) the controller is tracking,
        for ATTITUDE_TARGET; built on demand (telemetry rate), not per step."""
        ctl, sp = self.controller, self._last_sp
        q = ctl.attitude_target_q()
        w = sp.omega_ff_frd_rad_s if sp is not None else None
        if w is None:
            r, p, _ = ctl.last_attitude_target
            w = body_rates_from_euler(r, p, 0.0, 0.0, sp.yaw_rate_rad_s if sp else 0.0)
        tmax = self.af.max_thrust_n()
        return q, tuple(w), (ctl.last_thrust_n / tmax if tmax > 0 else 0.0)

    # ---------------------------------------------------------------- one step
    def step(self, frame: SensorFrame) -> ActuatorCommand:
        """The pipeline for one lockstep frame (see module docstring)."""
        cm = self.commander
        est = self.com.update(self.estimator.update(frame), frame)   # base -> system CoM
        est = self.airspeed.update(est, frame)        # wings / pitot: airspeed, wind, AoA
        sp = cm.update(frame, est, self.estimator.health(), self.status.thrust_n,
                       1.0 / self.frame_rate)
        phase = self.phase.update(est, sp)
        fb = self.monitor.update(frame, self.out.rotor_speed_rad_s, cm.actuator_failures, cm.armed)
        wrench = self.controller.update(est, sp, self.status)
        self.out, self.status = self.allocator.allocate(wrench, phase, fb,
                                                        motor_state(sp, cm.armed))
        self._record(frame, est, sp, wrench, self.out, self.status)
        return self.out

    def _record(self, frame, est, sp, wrench, out, status) -> None:
        """Beside the pipeline: the flight log (deferred into the physics wait), the commander's
        view of the outputs and motor failures (telemetry, health, messages)."""
        cm = self.commander
        self._last_sp = sp
        rec = (frame, est, sp, wrench, out, status, cm.mode, cm.armed,
               self.controller.last_attitude_target, self.estimator)
        if self._defer_logs:
            self._pending_log = rec          # written while the physics steps (run())
        else:
            self.logs.frame(*rec)
        cm.note_allocation(out, status)
        if self.arm_telemetry is not None:
            self.arm_telemetry.note(frame, est, sp, wrench)
            cm.note_arm_clamp(*self.arm_telemetry.clamp())

    # ---------------------------------------------------------------- main loop
    def _overlap(self) -> None:
        """Work done right after a frame is sent, while simbridge steps on the other core:
        the previous frame's log records and, every few frames, the MAVLink links."""
        t0 = time.perf_counter()
        rec, self._pending_log = self._pending_log, None
        if rec is not None:
            self.logs.sensor_line(self._pending_raw)
            self.logs.frame(*rec)
        t1 = time.perf_counter()
        self.estimator.idle_work()          # e.g. the EKF's covariance prediction
        self.prof["est_idle"] += time.perf_counter() - t1
        if self._gcs_now:
            self._service_gcs()
        self._gcs_dt = time.perf_counter() - t0
        self.prof["overlap"] += self._gcs_dt

    def _wait_hook(self) -> bool:
        self._service_gcs()
        return self._stop

    def _service_gcs(self) -> None:
        cm = self.commander
        while cm.messages:
            sev, text = cm.messages.popleft()
            self._log_event(f"{cm.time_s:10.3f} {text}")
            if self.gcs:
                self.gcs.statustext(sev, text)
        if self.gcs:
            self.gcs.service(cm.status())

    def _log_event(self, line: str) -> None:
        if self._events:
            self._events.write(line + "\n")

    def request_stop(self, *_a) -> None:
        self._stop = True

    def run(self) -> int:
        speed = self.opts.speedup
        link = PhysicsLink(self.opts.physics_host, self.opts.physics_port, self.frame_rate,
                           pwm16=bool(self.params["SIM_PWM16"]),
                           **({"spin_s": 0.0} if speed > 0 else {}))   # paced: never poll
        self.commander.physics_control = link.send_control
        self._link = link
        pc = time.perf_counter
        prof = self.prof
        self._loop_t0 = pc()
        self._defer_logs = True
        wall0 = None
        sim0 = 0.0
        gcs_every = max(1, self.frame_rate // 60)    # ~60 Hz of sim time (and of wall time at 1x)
        try:
            while not self._stop:
                ta = pc()
                self._gcs_now = self.frames % gcs_every == 0
                try:
                    state = link.exchange(self.out.pwm_us, on_wait=self._wait_hook,
                                          give_up_s=self.opts.physics_timeout_s,
                                          overlap=self._overlap)
                except PhysicsLinkTimeout as exc:
                    if self._stop:
                        break
                    log.error("%s", exc)
                    return 3
                tb = pc()
                self._pending_raw = link.last_raw
                try:
                    frame = parse_state(state, link.frame_count)
                except StateLineError as exc:
                    log.warning("bad state line: %s", exc)
                    continue
                tc = pc()
                prof["physics"] += tb - ta - self._gcs_dt
                self._gcs_dt = 0.0
                prof["parse"] += tc - tb
                if self.frames == 0:
                    self._log_event(f"{frame.time_s:10.3f} first physics frame")
                    self._push_sim_params(sim_params.names())
                    if self.opts.on_ready is not None:
                        self.opts.on_ready()
                self.out = self.step(frame)
                self.frames += 1
                te = pc()
                if self.opts.exit_after_s is not None and frame.time_s >= self.opts.exit_after_s:
                    break
                if self.commander.reboot_requested:
                    self._service_gcs()            # flush the ACK and the STATUSTEXT
                    self.reboot = True
                    break
                if speed > 0:
                    if wall0 is None:
                        wall0, sim0 = te, frame.time_s
                    target = wall0 + (frame.time_s - sim0) / speed
                    lag = target - pc()
                    if lag > 0.0:
                        time.sleep(lag)              # no spinning when paced (issue #13)
                    if lag < -0.5:                  # fell far behind: re-anchor, don't sprint
                        wall0, sim0 = pc(), frame.time_s
                    prof["pacing"] += pc() - te
        finally:
            link.close()
            self.params.save()
            if self.gcs:
                self.gcs.close()
            if self.opts.profile_out:
                self.write_profile(self.opts.profile_out)
            if self._events:
                self._events.close()
            if self._pending_log is not None:
                self.logs.sensor_line(self._pending_raw)
                self.logs.frame(*self._pending_log)
            self.logs.close()
        return 0

    def write_profile(self, path: Path) -> None:
        sim_t = self.commander.time_s
        wall = time.perf_counter() - (self._loop_t0 if self._loop_t0 is not None
                                      else time.perf_counter())
        data = {"frames": self.frames, "sim_time_s": sim_t, "frame_rate_hz": self.frame_rate,
                "wall_s": wall, "wall_us_per_frame": wall / self.frames * 1e6 if self.frames else 0,
                "stage_s": self.prof,
                "stage_us_per_frame": {k: (v / self.frames * 1e6 if self.frames else math.nan)
                                       for k, v in self.prof.items()}}
        Path(path).write_text(json.dumps(data, indent=1))


def install_signal_handlers(ap: Autopilot) -> None:
    signal.signal(signal.SIGINT, ap.request_stop)
    signal.signal(signal.SIGTERM, ap.request_stop)
