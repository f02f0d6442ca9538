"""Typed values passed between the stages of the autopilot pipeline.

Frames and units are in the field names: world NED, body FRD, SI, radians. Quaternions are
(w, x, y, z) and rotate FRD vectors into NED (`q_ned_frd`). Stage outputs are frozen; the
hot loop builds one of each per step.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum
from typing import NamedTuple

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


@dataclass(frozen=True, slots=True)
class GpsSample:
    time_s: float           # sim time the fix was taken (before latency)
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float
    vel_ned_m_s: Vec3
    fix_type: int           # GPS_FIX_TYPE (3 = 3D)
    satellites: int
    eph_m: float
    epv_m: float


@dataclass(frozen=True, slots=True)
class AirspeedSample:
    """One pitot reading (ArduPilot AP_Airspeed semantics: airspeed = sqrt(ARSPD_RATIO dP))."""
    airspeed_m_s: float              # indicated (equivalent) airspeed
    diff_pressure_pa: float | None = None
    temperature_c: float | None = None
    healthy: bool = True             # False below the sensor's usable airspeed (a few m/s)


@dataclass(frozen=True, slots=True)
class SensorFrame:
    """Everything simbridge sent for one lockstep frame (truth and simulated sensors)."""
    time_s: float
    frame_count: int
    # truth (ArduPilot JSON mandatory keys)
    gyro_true_frd_rad_s: Vec3
    accel_true_frd_m_s2: Vec3
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q_ned_frd: Quat
    # simulated sensors (noise, bias, rates, latency)
    gyro_frd_rad_s: Vec3
    accel_frd_m_s2: Vec3
    baro_alt_m: float | None = None        # new barometer sample this frame (altitude AMSL)
    baro_pressure_pa: float | None = None
    baro_temperature_c: float | None = None
    mag_frd_gauss: Vec3 | None = None      # new magnetometer sample this frame
    gps: GpsSample | None = None           # new GPS fix delivered this frame
    battery_voltage_v: float = 0.0
    battery_current_a: float = 0.0
    rotor_speed_rad_s: tuple[float, ...] = ()
    on_ground: bool = False
    # tilt servos' measured angles (smart-servo feedback), JSON key "servos":
    # alpha_1..alpha_n then beta_1..beta_n [rad], continuous (not wrapped); () without tilt servos
    servo_angle_rad: tuple[float, ...] = ()
    # new pitot sample this frame (JSON sensors.airspeed, or ArduPilot's scalar "airspeed");
    # None in frames without one and on airframes without a pitot
    airspeed: AirspeedSample | None = None
    # arm joint encoders, JSON key "joints" {"angle", "rate", "torque"} (airframes with an arm):
    # seed 001's r (0 hanging straight down, positive r1 swings the arm aft), its rate, and the
    # torque the joint motors applied; () without an arm
    joint_angle_rad: tuple[float, ...] = ()
    joint_rate_rad_s: tuple[float, ...] = ()
    joint_torque_nm: tuple[float, ...] = ()
    # control surfaces' measured deflections [rad], JSON key "surfaces" (ascending output channel,
    # sitl.components.surfaces.control_surfaces; positive: trailing edge toward the panel's
    # normal, more lift); () on airframes without control surfaces
    surface_angle_rad: tuple[float, ...] = ()


@dataclass(frozen=True, slots=True)
class AirspeedEstimate:
    """The airspeed stage's output (autopilot/estimation/airspeed.py): what controllers and
    VFR_HUD / AOA_SSA use. AoA and sideslip from the air-relative velocity in body axes, as
    ArduPilot's AP_AHRS::update_AOA_SSA (ground velocity minus the wind estimate)."""
    airspeed_m_s: float              # pitot when used and healthy, else |v - wind| (synthetic)
    wind_ned_m_s: Vec3               # wind estimate (horizontal; vertical wind taken as 0)
    air_vel_frd_m_s: Vec3            # R^T (v - wind): seed 002's v^a in body axes
    aoa_rad: float                   # atan2(v^a_z, v^a_x)
    ssa_rad: float                   # asin(v^a_y / |v^a|)
    from_sensor: bool                # the pitot gave airspeed_m_s this step


@dataclass(frozen=True, slots=True)
class Estimate:
    time_s: float
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q_ned_frd: Quat
    omega_frd_rad_s: Vec3
    accel_ned_m_s2: Vec3 = (0.0, 0.0, 0.0)   # kinematic acceleration estimate (gravity removed)
    valid_attitude: bool = True
    valid_position: bool = True
    # airframes with an arm: the joints (encoders), and pos/vel above are the SYSTEM CoM (seed 001
    # eq. 5-8: x = x0 + R p_c(r)), q/omega the base's (autopilot/estimation/com_reference.py)
    joint_angle_rad: tuple[float, ...] = ()
    joint_rate_rad_s: tuple[float, ...] = ()
    # airframes with wings or a pitot: the airspeed stage's estimate (None on the others)
    airspeed: AirspeedEstimate | None = None


class SetpointKind(IntEnum):
    IDLE = 0          # disarmed or motors at idle: no control
    ATTITUDE = 1      # attitude + collective thrust (STABILIZE)
    ATTITUDE_ALT = 2  # attitude + climb-rate/altitude (ALT_HOLD)
    POSITION = 3      # position (+ optional velocity/accel feed-forward) and yaw


class ArmTargetKind(IntEnum):
    NONE = 0
    JOINTS = 1
    TIP = 2


@dataclass(frozen=True, slots=True)
class ArmTarget:
    """What the arm should reach: joint angles (rad, seed 001's r) or a tip position, either in
    the local NED frame of LOCAL_POSITION_NED or as an offset from the CoM in body axes FRD."""
    kind: ArmTargetKind
    joint_rad: tuple[float, float] = (0.0, 0.0)
    tip_ned_m: Vec3 | None = None
    tip_frd_m: Vec3 | None = None
    seq: int = 0                      # incremented by the commander each time a target is set


@dataclass(frozen=True, slots=True)
class Setpoint:
    """What the commander asks the controller for this step (NED, SI)."""
    time_s: float
    kind: SetpointKind
    pos_ned_m: Vec3 = (0.0, 0.0, 0.0)
    vel_ned_m_s: Vec3 = (0.0, 0.0, 0.0)      # feed-forward (or the command when pos is free)
    accel_ned_m_s2: Vec3 = (0.0, 0.0, 0.0)   # feed-forward
    yaw_rad: float = 0.0
    yaw_rate_rad_s: float = 0.0
    roll_rad: float = 0.0                    # ATTITUDE kinds
    pitch_rad: float = 0.0
    thrust_norm: float = 0.0                 # ATTITUDE: collective 0..1 (fraction of max)
    climb_rate_m_s: float = 0.0              # ATTITUDE_ALT: positive up
    use_position_xy: bool = True             # False: vel_ned xy is the command (pos ignored)
    use_position_z: bool = True
    q_ned_frd: Quat | None = None            # full-attitude target (omnidirectional airframes)
    omega_ff_frd_rad_s: Vec3 | None = None   # body-rate feed-forward with q_ned_frd (omega_d)
    force_frd_n: Vec3 | None = None          # direct body force (PX4 thrust_body): no position loop
    arm: ArmTarget | None = None             # airframes with an arm: the arm's target


@dataclass(frozen=True, slots=True)
class Wrench:
    """Controller output: the body-frame force and torque it wants (SI, FRD)."""
    time_s: float
    force_frd_n: Vec3
    torque_frd_nm: Vec3
    joint_torque_nm: tuple[float, ...] = ()  # arm joints (airframes with an arm); () = none
    # airframes with control surfaces: the body-axes air velocity v^a the controller assumed;
    # the allocation's surface effectiveness follows from it (seed 002 §3: Gamma_j propto q)
    air_vel_frd_m_s: Vec3 = (0.0, 0.0, 0.0)


class ActuatorCommand(NamedTuple):
    """Allocation output: named actuator values (rotor speeds by rotor index, servo angles by
    servo index) and the servo-packet channels the one output mapper made of them
    (`autopilot.allocation.outputs.OutputMapper`, honouring each actuator's channel).
    (A NamedTuple: built every step, immutable.)"""
    time_s: float
    rotor_speed_rad_s: tuple[float, ...]
    pwm_us: tuple[float, ...]
    servo_angle_rad: tuple[float, ...] = ()
    joint_torque_nm: tuple[float, ...] = ()   # arm joint motors (clamped to their stall torque)


class FlightPhase(IntEnum):
    """What the flight-phase stage tells the allocation (multicopters: always HOVER; the VTOL
    work adds TRANSITION / FORWARD with their own effectiveness)."""
    HOVER = 0


class MotorState(IntEnum):
    """What the commander allows the motors to do this step."""
    OFF = 0           # disarmed: motors stopped, servos centred
    SPIN_ARM = 1      # armed, idle on the ground: MOT_SPIN_ARM, thrust axes vertical
    RUN = 2           # flying: allocate the wrench


class ActuatorFeedback(NamedTuple):
    """Measured actuator state of this frame and the actuator health the failure detector
    derived from it (`autopilot.allocation.rotor_monitor`): the allocator's input besides the
    wrench. (A NamedTuple: built every step, immutable.)"""
    time_s: float
    rotor_speed_rad_s: tuple[float, ...] = ()
    servo_angle_rad: tuple[float, ...] = ()     # by servo index; () without servo feedback
    failed: frozenset[int] = frozenset()        # rotors out of the allocation (told | detected)
    detected: frozenset[int] = frozenset()      # the part of `failed` found from the feedback
    suspected: frozenset[int] = frozenset()     # under-performing, not (yet) taken as failed


class AllocatorStatus(NamedTuple):
    """What the allocation reports forward: to the controller (anti-windup) and to the
    commander (collective thrust for landing detection, motor-output health, telemetry).
    (A NamedTuple: built every step, immutable.)"""
    time_s: float = 0.0
    saturated: bool = False
    # per wrench axis (Fx, Fy, Fz, Tx, Ty, Tz): achieved / demanded (1.0 = fully met)
    wrench_achieved: tuple[float, ...] = (1.0,) * 6
    thrust_n: float = 0.0                      # |force| of the wrench allocated (0 at idle)
    throttle_pct: int = 0                      # highest rotor speed, % of its maximum
    failed: frozenset[int] = frozenset()       # rotors removed from the allocation
    detected: frozenset[int] = frozenset()     # ... of them found from rotor-speed feedback
    suspected: frozenset[int] = frozenset()


NO_ALLOCATION_STATUS = AllocatorStatus()      # before the first allocation: nothing saturated


class LandedState(IntEnum):
    """MAV_LANDED_STATE values."""
    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4
