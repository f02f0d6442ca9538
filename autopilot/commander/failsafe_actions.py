"""Failsafe and system-command half of the Commander (a mixin: it uses the Commander's state).

The decisions are in failsafe.py and geofence.py; this carries them out: GCS loss, battery,
geofence and estimate-loss failsafes, flight termination, reboot, attitude targets, fault
injection.
"""
from __future__ import annotations

import math

from autopilot.commander import geofence as gf
from autopilot.commander.failsafe import (BRAKE_LAND, LAND, RTL, TERMINATE, batt_action,
                                          fence_action)
from autopilot.commander.prearm import POSITION_MODES
from autopilot.types import LandedState
from autopilot.vehicle_api import CommandResult, CopterMode, MavResult
from sitl.geometry import finite as _finite
from sitl.geometry import quat_to_euler


class FailsafeMixin:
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
        """MAV_CMD_INJECT_FAILURE, forwarded to simbridge as a fault spec (docs/faults.md).

        A `{"motor": {"instance": k, "mode": "off" | "ok"}}` spec (k: 1-based motor, 0 = all)
        is checked against the airframe's motors and, once sent, recorded in
        `actuator_failures` (0-based indices of the motors failed by command)."""
        motor = spec.get("motor") if isinstance(spec, dict) else None
        failed = None
        if motor is not None:
            n = self.af.n_rotors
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
        0.5 = hold height, 0/1 = full descent/climb at PILOT_SPEED_DN/UP). Airframes that are
        not omnidirectional; full_pose.FullPoseMixin dispatches (and handles the others)."""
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
