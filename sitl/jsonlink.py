"""The lockstep link between autopilot and physics, shaped as ArduPilot's JSON SITL contract.

autopilot -> simbridge (UDP, little endian), one packet per frame:
    ArduPilot 16 ch:  <HHI16H   magic 18458, frame_rate_hz, frame_count, pwm_us[16]
    ArduPilot 32 ch:  <HHI32H   magic 29569, frame_rate_hz, frame_count, pwm_us[32]
    our float variant <HHI16f   magic 18459, frame_rate_hz, frame_count, pwm_us[16] as float32
        (same units and meaning as the 16-bit packet; exists because 1 us PWM steps are ~0.9 %
        of hover thrust on an over-powered rotor: see docs/link.md)

simbridge -> autopilot: one JSON object per line, compact, preceded by a newline (ArduPilot's
parser wants both). Mandatory ArduPilot keys: timestamp [s], imu{gyro[3], accel_body[3]},
position[3] (NED m from origin), velocity[3] (NED m/s), quaternion[4] (w,x,y,z NED<-FRD).
Our extra keys (ArduPilot ignores unknown ones):
    frame_count        echo of the frame this answers (lets the autopilot refuse stale replies)
    battery            {voltage, current}  (ArduPilot key)
    rpm                [rad/s per rotor]
    servos             [rad] measured servo angles of every hinge axis, in ascending output
                       channel (sitl.components.servo_axes; BioTetra: alpha_1..4 then
                       beta_1..4), unwrapped; airframes with hinges only
    joints             {angle: [rad], rate: [rad/s], torque: [N m applied]} per arm joint (link
                       order, seed 001's r); airframes with an arm only
    surfaces           [rad] measured control-surface deflections, ascending output channel
                       (positive: trailing edge toward the panel's normal); airframes with
                       control surfaces only
    airspeed           [m/s] the pitot's airspeed (ArduPilot key; sensors.airspeed the sample)
    sensors            {imu: {gyro, accel}, baro: {pressure_pa, temperature_c, alt_m},
                        mag: [gauss x3], gps: {...}}; baro/mag/gps only when a new sample exists
    wind               [NED m/s at the vehicle], on_ground (bool)

Frame rules (both sides): frame_count increases by one per frame; a duplicate is answered with the
cached reply without stepping; an older count is refused, except count 0 or a lower count after
more than 1 s of silence (an autopilot restart: accepted, physics continues without a reset); the
physics clock advances only when a new frame is stepped, never on a timeout.

Motor channels: throttle u = (pwm - 1000)/1000 in [0, 1] commands the rotor speed u * max_speed
(a speed-controlled ESC; u = 0 stops the motor). `rpm` carries rotor speeds in rad/s.
Servo channels: pwm = center_us + us_per_rad * angle, angle wrapped to [-pi, pi], per hinge
axis (`pwm:` in the YAML, sitl.components.PwmMap; default 1500 + (500/pi) angle).
Arm joint channels: pwm = center_us + us_per_nm * torque (sitl.components.TorquePwm).
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import orjson

MAGIC_16 = 18458
MAGIC_32 = 29569
MAGIC_FLOAT16 = 18459

_HDR = struct.Struct("<HHI")
_P16 = struct.Struct("<HHI16H")
_P32 = struct.Struct("<HHI32H")
_PF16 = struct.Struct("<HHI16f")

BASE_PORT = 9002


def physics_port(instance: int) -> int:
    """simbridge's UDP port: 9002 + 10 * instance (ArduPilot's JSON convention)."""
    return BASE_PORT + 10 * int(instance)


class PacketError(ValueError):
    pass


@dataclass(frozen=True)
class ServoPacket:
    frame_rate_hz: int
    frame_count: int
    pwm_us: tuple[float, ...]
    magic: int = MAGIC_FLOAT16


def pack_servo(frame_rate_hz: int, frame_count: int, pwm_us, magic: int = MAGIC_FLOAT16) -> bytes:
    """Encode one actuator frame. `pwm_us` may be shorter than the channel count (rest = 0)."""
    if magic == MAGIC_FLOAT16:
        vals = list(pwm_us)[:16] + [0.0] * (16 - min(len(pwm_us), 16))
        return _PF16.pack(magic, frame_rate_hz, frame_count & 0xFFFFFFFF, *vals)
    n = 16 if magic == MAGIC_16 else 32
    st = _P16 if magic == MAGIC_16 else _P32
    vals = [int(min(65535, max(0, round(v)))) for v in list(pwm_us)[:n]]
    vals += [0] * (n - len(vals))
    return st.pack(magic, frame_rate_hz, frame_count & 0xFFFFFFFF, *vals)


def unpack_servo(data: bytes) -> ServoPacket:
    """Decode a servo packet of any of the three variants; PacketError if it is none of them."""
    if len(data) < _HDR.size:
        raise PacketError(f"short packet ({len(data)} bytes)")
    magic = _HDR.unpack_from(data)[0]
    st = {MAGIC_16: _P16, MAGIC_32: _P32, MAGIC_FLOAT16: _PF16}.get(magic)
    if st is None:
        raise PacketError(f"bad magic {magic}")
    if len(data) != st.size:
        raise PacketError(f"magic {magic} wants {st.size} bytes, got {len(data)}")
    vals = st.unpack(data)
    if vals[1] <= 0:
        raise PacketError("frame_rate must be > 0")
    pwm = vals[3:]
    if magic == MAGIC_FLOAT16:
        for v in pwm:
            if not -1e6 < v < 1e6:          # also false for NaN
                raise PacketError("non-finite pwm")
    return ServoPacket(frame_rate_hz=vals[1], frame_count=vals[2], pwm_us=tuple(pwm), magic=magic)


def encode_state(state: dict) -> bytes:
    """One JSON state line: newline first, compact, newline last (ArduPilot's parser)."""
    return b"\n" + orjson.dumps(state, option=orjson.OPT_SERIALIZE_NUMPY) + b"\n"


def decode_state(data: bytes) -> dict:
    """Parse the last complete JSON object of a datagram (ArduPilot tolerates leading junk)."""
    for line in reversed(data.split(b"\n")):
        line = line.strip()
        if line.startswith(b"{"):
            obj = orjson.loads(line)
            if not isinstance(obj, dict):
                break
            return obj
    raise PacketError("no JSON object in state datagram")


# PWM conventions shared by both sides ------------------------------------------------------
PWM_MIN_US = 1000.0   # motor stopped / throttle 0
PWM_MAX_US = 2000.0   # throttle 1


def throttle_to_pwm(u: float) -> float:
    return PWM_MIN_US + (PWM_MAX_US - PWM_MIN_US) * min(1.0, max(0.0, u))


def pwm_to_throttle(pwm: float) -> float:
    """0 for PWM <= 1000 us (and for an unset channel, 0 us), 1 at 2000 us."""
    return min(1.0, max(0.0, (pwm - PWM_MIN_US) / (PWM_MAX_US - PWM_MIN_US)))
