"""The seam between the MAVLink layer and the flight stack.

The MAVLink layer (autopilot/mavlink/) turns messages into calls on `VehicleApi` and turns
`VehicleStatus` into telemetry; it never touches controllers or estimators. The commander
(autopilot/commander/) implements `VehicleApi`. All arguments are SI / NED; conversions from
MAVLink scalings (degE7, mm, cdeg) and from global to local happen in the MAVLink layer.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable, Protocol

from autopilot.types import Estimate, GpsSample, LandedState, Setpoint, Vec3
from sitl.geo import GeoOrigin


class MavResult(IntEnum):
    """MAV_RESULT values (common.xml)."""
    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5
    CANCELLED = 6


def __getattr__(name: str):
    """`CopterMode` is defined by the copter mode table (autopilot/commander/vehicles/copter.py)
    and stays importable from here for callers that name ArduCopter modes."""
    if name == "CopterMode":
        from autopilot.commander.vehicles.copter import CopterMode
        return CopterMode
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@dataclass(frozen=True, slots=True)
class VehicleCapabilities:
    """What the vehicle can be asked for, as a typed value built once (the loop builds it from
    the chosen controller: `Controller.accepts_full_attitude`) and given to the commander and the
    MAVLink layer, instead of probing the airframe."""
    full_attitude: bool = False     # attitude independent of force (omnidirectional): full-pose
    #                                 SET_ATTITUDE_TARGET and mission attitudes (DO_MOUNT_CONTROL)
    n_motors: int = 0               # motors MAV_CMD_INJECT_FAILURE may name (0: none known)
    n_arm_joints: int = 0           # joints of the airframe's arm (0: no arm): the arm component
    #                                 (MAVLink compid 140), DO_SET_SERVO / DO_SET_ACTUATOR, tip targets

    @staticmethod
    def from_airframe(airframe) -> "VehicleCapabilities":
        """The default for a Commander or GcsService built without a controller (tests)."""
        return VehicleCapabilities(full_attitude=bool(airframe.omnidirectional),
                                   n_motors=int(airframe.n_rotors),
                                   n_arm_joints=arm_joint_count(airframe))


def arm_joint_count(airframe) -> int:
    """Joints of the airframe's `arm` section (0 without one): len(arm.joints) if the parsed
    component has joints, else its n_joints, else 2 (seed 001's two-link arm)."""
    comp = getattr(airframe, "component", None)
    arm = comp("arm") if comp is not None else None
    if arm is None:
        return 0
    joints = getattr(arm, "joints", None)
    if joints is not None:
        return len(joints)
    return int(getattr(arm, "n_joints", 2))


@dataclass(frozen=True, slots=True)
class ArmTelemetry:
    """The arm's state for telemetry (NAMED_VALUE_FLOAT from compid 140), one snapshot; SI,
    local NED of LOCAL_POSITION_NED. None = not known (not sent)."""
    time_s: float
    joint_rad: tuple[float, ...] = ()             # estimated joint angles (encoders)
    joint_rate_rad_s: tuple[float, ...] = ()
    joint_torque_nm: tuple[float, ...] = ()       # applied (joint motors), else commanded
    joint_target_rad: tuple[float, ...] | None = None   # r_d(t) tracked now
    tip_ned_m: tuple[float, float, float] | None = None
    tip_target_ned_m: tuple[float, float, float] | None = None   # y_d(t) tracked now
    tip_dist_m: float | None = None               # |tip - base centre|
    lyapunov_v: float | None = None
    lyapunov_vdot: float | None = None
    com_target_ned_m: tuple[float, float, float] | None = None   # x_d(t) tracked now
    thrust_n: float | None = None                 # the controller's collective thrust u
    torque_frd_nm: tuple[float, float, float] | None = None      # its body torque


@dataclass(frozen=True, slots=True)
class CommandResult:
    result: MavResult
    reason: str = ""          # sent as STATUSTEXT when not empty

    @staticmethod
    def ok() -> "CommandResult":
        return CommandResult(MavResult.ACCEPTED)


@dataclass(frozen=True, slots=True)
class SensorHealth:
    """present / enabled / healthy, per MAV_SYS_STATUS_SENSOR bit name."""
    present: frozenset[str]
    enabled: frozenset[str]
    healthy: frozenset[str]


@dataclass(frozen=True, slots=True)
class VehicleStatus:
    """Everything telemetry needs, one consistent snapshot per step."""
    time_s: float                       # sim time since boot
    armed: bool
    custom_mode: int                    # mode number in the vehicle type's mode table
    guided_active: bool                 # position control active (HEARTBEAT GUIDED_ENABLED)
    landed_state: LandedState
    system_status: int                  # MAV_STATE
    estimate: Estimate
    origin: GeoOrigin                   # EKF origin: NED (0,0,0) <-> this geodetic point
    home: GeoOrigin | None              # None until set
    home_ned_m: Vec3
    gps: GpsSample | None               # last GPS fix delivered
    baro_alt_m: float | None
    baro_pressure_pa: float | None
    baro_temperature_c: float | None
    battery_voltage_v: float
    battery_current_a: float
    battery_remaining_pct: int          # -1 unknown
    battery_consumed_mah: float         # charge drawn since boot (integral of I dt)
    throttle_pct: int
    rotor_speed_rad_s: tuple[float, ...]
    pwm_us: tuple[float, ...]
    sensors: SensorHealth
    prearm_ok: bool
    prearm_failures: tuple[str, ...] = ()
    target_pos_ned_m: Vec3 | None = None
    airspeed_m_s: float = 0.0
    battery_energy_j: float = 0.0       # energy drawn since boot (integral of V I dt)
    mission_seq: int = 0                # current mission item (MISSION_CURRENT.seq)
    mission_state: int = 1              # MISSION_STATE: 1 NO_MISSION 2 NOT_STARTED 3 ACTIVE 4 PAUSED 5 COMPLETE
    fence_breached: int = 0             # FENCE_BREACH bitmask-ish: 0 none
    setpoint: Setpoint | None = None    # what the controller tracks (armed only)
    # armed only: () -> (q_ned_frd, body-rate feed-forward FRD rad/s, thrust 0..1 of max), the
    # controller's attitude target; a callable, evaluated only when ATTITUDE_TARGET is built
    # (status() is built every service call, the message at 2 Hz)
    attitude_target: Callable[[], tuple] | None = None
    # airframes with an arm: () -> ArmTelemetry, evaluated when arm telemetry is built
    arm: Callable[[], ArmTelemetry] | None = None
    extra: dict = field(default_factory=dict)
    # the simulator's truth of the last frame (a SensorFrame; SIMSTATE / SIM_STATE), None before
    truth: object | None = None


class VehicleApi(Protocol):
    """What the MAVLink layer may ask of the vehicle. Every call validates its input itself
    (finite, in range, allowed in this state) and never raises for bad values."""

    def status(self) -> VehicleStatus: ...

    def arm(self, force: bool = False) -> CommandResult: ...

    def disarm(self, force: bool = False) -> CommandResult: ...

    def set_mode(self, custom_mode: int) -> CommandResult: ...

    def takeoff(self, alt_rel_m: float) -> CommandResult:
        """NAV_TAKEOFF: climb to `alt_rel_m` above home (GUIDED, armed, on the ground).
        NaN or <= 0 means "the default" (PILOT_TKOFF_ALT)."""
        ...

    def land(self) -> CommandResult: ...

    def return_to_launch(self) -> CommandResult: ...

    def reposition(self, pos_ned_m: Vec3, yaw_rad: float | None,
                   change_mode: bool) -> CommandResult:
        """DO_REPOSITION / guided goto. NaN components of pos mean "keep current"."""
        ...

    def set_guided_target(self, pos_ned_m: Vec3 | None, vel_ned_m_s: Vec3 | None,
                          accel_ned_m_s2: Vec3 | None, yaw_rad: float | None,
                          yaw_rate_rad_s: float | None,
                          sample_time_s: float | None = None) -> CommandResult:
        """SET_POSITION_TARGET_*: streamed target in GUIDED. None = field ignored.
        Position + velocity (+ acceleration) is a trajectory sample valid at `sample_time_s`
        (sim time; None = now), flown as sent, extrapolated to the current time."""
        ...

    def manual_control(self, x: float, y: float, z: float, r: float) -> None:
        """MANUAL_CONTROL sticks normalised: x pitch fwd +, y roll right +, z throttle 0..1,
        r yaw right +, each in [-1, 1] (z in [0, 1])."""
        ...

    def set_home(self, home: GeoOrigin | None) -> CommandResult:
        """DO_SET_HOME: None = use the current position."""
        ...

    def change_speed(self, speed_m_s: float) -> CommandResult: ...

    def condition_yaw(self, yaw_rad: float, rate_rad_s: float, relative: bool,
                      direction: int) -> CommandResult: ...

    def set_attitude_target(self, q_ned_frd, thrust: float | None,
                            body_rates_frd_rad_s: Vec3 | None = None,
                            thrust_body: Vec3 | None = None,
                            sample_time_s: float | None = None) -> CommandResult:
        """SET_ATTITUDE_TARGET in GUIDED: attitude (w, x, y, z) and ArduCopter's thrust (0.5 =
        hold height, climb rate otherwise). Full-attitude vehicles only
        (`VehicleCapabilities.full_attitude`; the MAVLink layer passes them only then): body
        rates as feed-forward (None = ignored) and PX4's normalised thrust_body (FRD, -1..1 of
        the maximum total thrust; None = not set)."""
        ...

    def terminate_flight(self) -> CommandResult:
        """DO_FLIGHTTERMINATION: stop the motors at once."""
        ...

    def set_arm_joints(self, joint_rad) -> CommandResult:
        """Arm joint targets [rad], one per joint, None = unchanged (DO_SET_SERVO,
        DO_SET_ACTUATOR). Any mode; DENIED outside a joint's range or all None."""
        ...

    def set_arm_tip(self, tip_ned_m: Vec3 | None, tip_frd_m: Vec3 | None) -> CommandResult:
        """Arm tip target (SET_POSITION_TARGET_LOCAL_NED to the arm component): local NED
        position, or offset from the CoM in body FRD. GUIDED only."""
        ...

    def inject_fault(self, spec: dict) -> CommandResult:
        """MAV_CMD_INJECT_FAILURE: spec as simbridge takes it (docs/faults.md) or
        {"motor": {"instance": k (1-based, 0 = all), "mode": "off" | "ok"}}."""
        ...

    def request_reboot(self) -> None:
        """PREFLIGHT_REBOOT_SHUTDOWN p1 = 1: restart the autopilot after the ACK."""
        ...

    # -- missions (the plans themselves live in autopilot.mission.store.MissionStore) ---------
    def mission_set_current(self, seq: int) -> CommandResult:
        """MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT: continue the mission from `seq`."""
        ...

    def mission_start(self, first: int, last: int) -> CommandResult:
        """MAV_CMD_MISSION_START: AUTO from item `first` (0 = from the start)."""
        ...

    def drain_mission_reached(self) -> list[int]:
        """Items reached since the last call (each becomes one MISSION_ITEM_REACHED)."""
        ...
