"""A VehicleApi stand-in for protocol tests: records every call, answers as configured."""
from __future__ import annotations

import math
import time

from autopilot.types import AirspeedEstimate, Estimate, GpsSample, LandedState, SensorFrame, Setpoint, SetpointKind
from autopilot.vehicle_api import CommandResult, CopterMode, MavResult, SensorHealth, VehicleStatus
from sitl.geo import DEFAULT_HOME, GeoOrigin

SENSORS = frozenset({"GYRO", "ACCEL", "MAG", "ABS_PRESSURE", "GPS", "MOTOR_OUTPUTS", "BATTERY",
                     "AHRS"})


class FakeVehicle:
    def __init__(self, clock=time.monotonic):
        self.clock = clock
        self.t0 = clock()
        self.calls: list[tuple] = []
        self.armed = False
        self.mode = int(CopterMode.STABILIZE)
        self.home: GeoOrigin | None = DEFAULT_HOME
        self.pos = (0.0, 0.0, 0.0)
        self.yaw = 0.0
        self.arm_result = CommandResult.ok()
        self.prearm_failures: tuple[str, ...] = ()
        self.sim_speed = 1.0
        self.sample_times: list = []         # set_guided_target(sample_time_s=...)
        self.attitude_result = CommandResult.ok()

    # -- helpers ---------------------------------------------------------------------------------
    def called(self, name: str) -> list[tuple]:
        return [c for c in self.calls if c[0] == name]

    def status(self) -> VehicleStatus:
        t = (self.clock() - self.t0) * self.sim_speed
        h = self.yaw / 2.0
        est = Estimate(time_s=t, pos_ned_m=self.pos, vel_ned_m_s=(1.0, -2.0, 0.5),
                       q_ned_frd=(math.cos(h), 0.0, 0.0, math.sin(h)),
                       omega_frd_rad_s=(0.01, 0.02, 0.03),
                       # the airspeed stage's output (AOA_SSA): AoA atan2(1, 10), no sideslip
                       airspeed=AirspeedEstimate(
                           airspeed_m_s=math.hypot(10.0, 1.0), wind_ned_m_s=(0.0, 0.0, 0.0),
                           air_vel_frd_m_s=(10.0, 0.0, 1.0), aoa_rad=math.atan2(1.0, 10.0),
                           ssa_rad=0.0, from_sensor=False))
        gps = GpsSample(time_s=t, lat_deg=DEFAULT_HOME.lat_deg, lon_deg=DEFAULT_HOME.lon_deg,
                        alt_amsl_m=DEFAULT_HOME.alt_amsl_m, vel_ned_m_s=(1.0, -2.0, 0.5),
                        fix_type=3, satellites=12, eph_m=0.8, epv_m=1.2)
        # the simulator's truth (SIMSTATE / SIM_STATE): the estimate's pose, 1 m/s more north
        truth = SensorFrame(time_s=t, frame_count=int(t * 250),
                            gyro_true_frd_rad_s=(0.01, 0.02, 0.03),
                            accel_true_frd_m_s2=(0.1, -0.2, -9.8), pos_ned_m=self.pos,
                            vel_ned_m_s=(2.0, -2.0, 0.5), q_ned_frd=est.q_ned_frd,
                            gyro_frd_rad_s=(0.0, 0.0, 0.0), accel_frd_m_s2=(0.0, 0.0, -9.8))
        return VehicleStatus(
            time_s=t, armed=self.armed, custom_mode=self.mode, truth=truth,
            guided_active=self.mode == CopterMode.GUIDED,
            landed_state=LandedState.IN_AIR if self.armed else LandedState.ON_GROUND,
            system_status=4 if self.armed else 3, estimate=est, origin=DEFAULT_HOME,
            home=self.home, home_ned_m=(0.0, 0.0, 0.0), gps=gps, baro_alt_m=584.0,
            baro_pressure_pa=94500.0, baro_temperature_c=21.0, battery_voltage_v=16.2,
            battery_current_a=12.5, battery_remaining_pct=87, battery_consumed_mah=120.0,
            throttle_pct=40, rotor_speed_rad_s=(500.0,) * 4, pwm_us=(1500.0,) * 4,
            sensors=SensorHealth(SENSORS, SENSORS, SENSORS),
            prearm_ok=not self.prearm_failures, prearm_failures=self.prearm_failures,
            # the tracked targets (armed-only on the real vehicle; always here, for the builders)
            setpoint=Setpoint(t, SetpointKind.POSITION, pos_ned_m=self.pos, yaw_rad=self.yaw),
            attitude_target=lambda: (est.q_ned_frd, (0.0, 0.0, 0.0), 0.5))

    # -- VehicleApi ------------------------------------------------------------------------------
    def arm(self, force: bool = False) -> CommandResult:
        self.calls.append(("arm", force))
        if self.arm_result.result == MavResult.ACCEPTED:
            self.armed = True
        return self.arm_result

    def disarm(self, force: bool = False) -> CommandResult:
        self.calls.append(("disarm", force))
        self.armed = False
        return CommandResult.ok()

    def set_mode(self, custom_mode: int) -> CommandResult:
        self.calls.append(("set_mode", custom_mode))
        if custom_mode not in set(int(m) for m in CopterMode):
            return CommandResult(MavResult.DENIED, f"Mode: {custom_mode} not available")
        self.mode = custom_mode
        return CommandResult.ok()

    def takeoff(self, alt_rel_m: float) -> CommandResult:
        self.calls.append(("takeoff", alt_rel_m))
        return CommandResult.ok()

    def land(self) -> CommandResult:
        self.calls.append(("land",))
        return CommandResult.ok()

    def return_to_launch(self) -> CommandResult:
        self.calls.append(("return_to_launch",))
        return CommandResult.ok()

    def reposition(self, pos_ned_m, yaw_rad, change_mode) -> CommandResult:
        self.calls.append(("reposition", pos_ned_m, yaw_rad, change_mode))
        return CommandResult.ok()

    def set_guided_target(self, pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                          yaw_rate_rad_s, sample_time_s=None) -> CommandResult:
        self.calls.append(("set_guided_target", pos_ned_m, vel_ned_m_s, accel_ned_m_s2, yaw_rad,
                           yaw_rate_rad_s))
        self.sample_times.append(sample_time_s)
        return CommandResult.ok()

    def set_attitude_target(self, q_ned_frd, thrust, **extra) -> CommandResult:
        """Records (q, thrust) and, for omnidirectional airframes, the extra keywords."""
        self.calls.append(("set_attitude_target", q_ned_frd, thrust, extra))
        return self.attitude_result

    def manual_control(self, x, y, z, r) -> None:
        self.calls.append(("manual_control", x, y, z, r))

    def set_home(self, home) -> CommandResult:
        self.calls.append(("set_home", home))
        return CommandResult.ok()

    def change_speed(self, speed_m_s: float) -> CommandResult:
        self.calls.append(("change_speed", speed_m_s))
        return CommandResult.ok()

    def condition_yaw(self, yaw_rad, rate_rad_s, relative, direction) -> CommandResult:
        self.calls.append(("condition_yaw", yaw_rad, rate_rad_s, relative, direction))
        return CommandResult.ok()

    # a vehicle without fault injection, reboot or a stored mission (the rest of VehicleApi)
    def inject_fault(self, spec: dict) -> CommandResult:
        return CommandResult(MavResult.UNSUPPORTED, "Failure injection not available")

    def request_reboot(self) -> None:
        self.calls.append(("request_reboot",))

    def mission_set_current(self, seq: int) -> CommandResult:
        return CommandResult(MavResult.DENIED, "Mission: not supported")

    def mission_start(self, first: int, last: int) -> CommandResult:
        return CommandResult(MavResult.DENIED, "Mission: not supported")

    def drain_mission_reached(self) -> list[int]:
        return []
