"""High-rate flight log (.flight) and the raw sensor log (.sensors.jsonl); log numbering.

.flight format (open, self-describing, readable with numpy alone):

    line 1   : one JSON object (UTF-8) ending in b"\\n" - the header: format/version, the
               record size, the `struct` format, and `fields` (name, dtype, shape, unit, frame,
               components, description) in record order
    then     : fixed-size little-endian records, packed (no alignment padding), one per
               autopilot frame: `np.frombuffer(data, dtype, offset=len(header_line))`

A truncated last record (crash, power cut) is ignored by the reader. See docs/logs.md.

Per-frame cost: one `struct.pack_into` of a flat tuple into a preallocated record buffer (a
numpy structured array over a bytearray); chunks go to the file when the buffer is full or
~1 s of wall time has passed. No per-frame numpy calls.
"""
from __future__ import annotations

import json
import math
import re
import struct
import time
from pathlib import Path

from autopilot.logs.writer import SafeWriter

import numpy as np

FORMAT_NAME = "pysitl-flight-log"
FORMAT_VERSION = 4          # 2: servo_angle, servo_cmd, rotor_speed_meas appended; 3: joint_angle;
                            # 4: airspeed, airspeed_from_sensor, battery_*, surface_angle
MAX_CHANNELS = 16
FLUSH_EVERY_S = 1.0
SIGMA_RECHECK = 250       # frames between report() calls when it has no sigma
SIGMA_EVERY = 10          # frames between sigma refreshes (40 ms at 250 Hz)

_NED = ("n", "e", "d")
_FRD = ("x", "y", "z")
_Q = ("w", "x", "y", "z")
_RPY = ("roll", "pitch", "yaw")
_CH = tuple(str(i + 1) for i in range(MAX_CHANNELS))
_WRENCH = ("fx", "fy", "fz", "tx", "ty", "tz")

# name, dtype, count, unit, frame, components, description
FIELDS = (
    ("time_s", "f8", 1, "s", "", (), "simulated time of the physics state (SensorFrame.time_s)"),
    ("wall_time_s", "f8", 1, "s", "unix", (), "wall clock when logged (Unix epoch; matches .tlog)"),
    ("frame_count", "i4", 1, "", "", (), "lockstep frame number"),
    ("true_pos", "f8", 3, "m", "NED", _NED, "truth position"),
    ("true_vel", "f8", 3, "m/s", "NED", _NED, "truth velocity"),
    ("true_q", "f8", 4, "", "NED<-FRD", _Q, "truth attitude quaternion (w,x,y,z)"),
    ("true_omega", "f8", 3, "rad/s", "FRD", _FRD, "truth body rates"),
    ("est_pos", "f8", 3, "m", "NED", _NED, "estimated position"),
    ("est_vel", "f8", 3, "m/s", "NED", _NED, "estimated velocity"),
    ("est_q", "f8", 4, "", "NED<-FRD", _Q, "estimated attitude quaternion (w,x,y,z)"),
    ("est_omega", "f8", 3, "rad/s", "FRD", _FRD, "estimated body rates"),
    ("est_acc", "f8", 3, "m/s^2", "NED", _NED, "estimated kinematic acceleration"),
    ("est_valid_att", "?", 1, "", "", (), "Estimate.valid_attitude"),
    ("est_valid_pos", "?", 1, "", "", (), "Estimate.valid_position"),
    ("sigma_pos", "f4", 3, "m", "NED", _NED, "estimator 1-sigma position (NaN: not reported)"),
    ("sigma_vel", "f4", 3, "m/s", "NED", _NED, "estimator 1-sigma velocity (NaN: not reported)"),
    ("sigma_att", "f4", 3, "rad", "RPY", _RPY, "estimator 1-sigma roll/pitch/yaw (NaN: none)"),
    ("sp_kind", "u1", 1, "", "", (), "SetpointKind: 0 IDLE 1 ATTITUDE 2 ATTITUDE_ALT 3 POSITION"),
    ("sp_pos", "f8", 3, "m", "NED", _NED, "setpoint position"),
    ("sp_vel", "f8", 3, "m/s", "NED", _NED, "setpoint velocity (feed-forward or command)"),
    ("sp_acc", "f8", 3, "m/s^2", "NED", _NED, "setpoint acceleration feed-forward"),
    ("sp_yaw", "f8", 1, "rad", "NED", (), "setpoint yaw"),
    ("sp_yaw_rate", "f8", 1, "rad/s", "", (), "setpoint yaw rate"),
    ("sp_roll", "f8", 1, "rad", "", (), "setpoint roll (ATTITUDE kinds)"),
    ("sp_pitch", "f8", 1, "rad", "", (), "setpoint pitch (ATTITUDE kinds)"),
    ("sp_thrust", "f8", 1, "", "", (), "setpoint collective thrust 0..1 (ATTITUDE)"),
    ("sp_climb_rate", "f8", 1, "m/s", "up", (), "setpoint climb rate (ATTITUDE_ALT)"),
    ("sp_use_pos_xy", "?", 1, "", "", (), "Setpoint.use_position_xy"),
    ("sp_use_pos_z", "?", 1, "", "", (), "Setpoint.use_position_z"),
    ("att_target", "f8", 3, "rad", "RPY", _RPY,
     "controller's attitude target roll/pitch/yaw (NaN if the controller has none)"),
    ("force", "f8", 3, "N", "FRD", _FRD, "controller wrench: body force"),
    ("torque", "f8", 3, "N m", "FRD", _FRD, "controller wrench: body torque"),
    ("rotor_speed", "f4", MAX_CHANNELS, "rad/s", "", _CH, "commanded rotor speeds (NaN padded)"),
    ("pwm", "f4", MAX_CHANNELS, "us", "", _CH, "PWM out per channel (NaN padded)"),
    ("saturated", "?", 1, "", "", (), "allocator saturated"),
    ("wrench_achieved", "f4", 6, "", "", _WRENCH, "achieved/demanded per wrench axis"),
    ("mode", "u1", 1, "", "", (), "ArduCopter custom_mode number (CopterMode)"),
    ("armed", "?", 1, "", "", (), "motors armed"),
    # version 2 (appended: the fields above keep their offsets)
    ("servo_angle", "f4", MAX_CHANNELS, "rad", "", _CH,
     "measured servo angles in servo order (SensorFrame.servo_angle_rad; NaN padded)"),
    ("servo_cmd", "f4", MAX_CHANNELS, "rad", "", _CH,
     "commanded servo angles in servo order (ActuatorCommand.servo_angle_rad; NaN padded)"),
    ("rotor_speed_meas", "f4", MAX_CHANNELS, "rad/s", "", _CH,
     "measured rotor speeds (SensorFrame.rotor_speed_rad_s; NaN padded)"),
    # version 3 (appended)
    ("joint_angle", "f4", MAX_CHANNELS, "rad", "", _CH,
     "measured arm joint angles in joint order (SensorFrame.joint_angle_rad; NaN padded)"),
    # version 4 (appended)
    ("airspeed", "f4", 1, "m/s", "", (),
     "the airspeed stage's estimate (Estimate.airspeed: the pitot when used and healthy, else "
     "|v - wind|, as VFR_HUD); NaN on airframes without the stage (no wings, no pitot)"),
    ("airspeed_from_sensor", "?", 1, "", "", (),
     "the pitot gave that airspeed this step (Estimate.airspeed.from_sensor; False: synthetic)"),
    ("battery_voltage", "f4", 1, "V", "", (),
     "battery terminal voltage (SensorFrame.battery_voltage_v)"),
    ("battery_current", "f4", 1, "A", "", (),
     "battery current, motors and avionics (SensorFrame.battery_current_a)"),
    ("battery_power", "f4", 1, "W", "", (),
     "electrical power drawn, battery_voltage x battery_current (the energy integrand)"),
    ("surface_angle", "f4", MAX_CHANNELS, "rad", "", _CH,
     "measured control-surface deflections, ascending output channel "
     "(SensorFrame.surface_angle_rad; NaN padded)"),
)

_STRUCT_CODE = {"f8": "d", "f4": "f", "i4": "i", "u1": "B", "?": "?"}
STRUCT_FORMAT = "<" + "".join(f"{n if n > 1 else ''}{_STRUCT_CODE[dt]}"
                              for _, dt, n, *_ in FIELDS)
_STRUCT = struct.Struct(STRUCT_FORMAT)


def _np_code(dt: str) -> str:
    return dt if dt[0] in "<>|=" or dt in ("?", "u1") else "<" + dt


def field_dtype(fields=FIELDS) -> np.dtype:
    return np.dtype([(name, _np_code(dt), (n,) if n > 1 else ()) for name, dt, n, *_ in fields])


RECORD_DTYPE = field_dtype()
RECORD_SIZE = _STRUCT.size
assert RECORD_DTYPE.itemsize == RECORD_SIZE, (RECORD_DTYPE.itemsize, RECORD_SIZE)

NAN3 = (math.nan,) * 3
_NAN9 = (math.nan,) * 9
_PAD = (math.nan,) * MAX_CHANNELS


def header_dict(**meta) -> dict:
    return {
        "format": FORMAT_NAME, "version": FORMAT_VERSION, "byte_order": "little",
        "record_size": RECORD_SIZE, "struct": STRUCT_FORMAT, "max_channels": MAX_CHANNELS,
        "conventions": "NED world, FRD body, SI units, radians; quaternions (w,x,y,z) rotate "
                       "FRD vectors into NED",
        "fields": [{"name": name, "dtype": np.dtype(_np_code(dt)).str, "shape": [n] if n > 1 else [], "unit": unit,
                    "frame": frame, "components": list(comp), "description": desc}
                   for name, dt, n, unit, frame, comp, desc in FIELDS],
        "meta": meta,
    }


# ------------------------------------------------------------------------------------ numbering
_NUM_RE = re.compile(r"^(\d+)\.")


def next_log_number(logdir) -> int:
    """ArduPilot-style run number: LASTLOG.TXT + 1 (and past every numbered file present)."""
    logdir = Path(logdir)
    last = 0
    try:
        last = int((logdir / "LASTLOG.TXT").read_text().strip() or 0)
    except (OSError, ValueError):
        pass
    try:
        for p in logdir.iterdir():
            m = _NUM_RE.match(p.name)
            if m:
                last = max(last, int(m.group(1)))
    except OSError:
        pass
    n = last + 1
    (logdir / "LASTLOG.TXT").write_text(f"{n}\n")
    return n


def log_stem(number: int) -> str:
    return f"{number:03d}"


# ------------------------------------------------------------------------------------ writers
def _sigma_tuple(rep) -> tuple:
    """estimator.report()['sigma'] -> 9 floats (pos NED, vel NED, att RPY), NaN where absent.

    Accepts a dict {'pos': 3, 'vel': 3, 'att': 3} (also '*_ned_m', '*_m_s', '*_rad' spellings)
    or a flat sequence of up to 9 numbers in that order."""
    try:
        s = rep.get("sigma") if isinstance(rep, dict) else None
        if s is None:
            return _NAN9
        if isinstance(s, dict):
            out = []
            for keys in (("pos", "pos_ned_m", "position"), ("vel", "vel_ned_m_s", "velocity"),
                         ("att", "att_rad", "attitude", "rpy")):
                v = next((s[k] for k in keys if k in s), None)
                v = tuple(float(x) for x in v)[:3] if v is not None else ()
                out.extend(v + NAN3[len(v):])
            return tuple(out)
        v = tuple(float(x) for x in s)[:9]
        return v + _NAN9[len(v):]
    except Exception:
        return _NAN9


_NO_STATUS = (False, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0)
_NO_AIRSPEED = (math.nan, False)       # no airspeed stage (Estimate.airspeed None)


class FlightLog(SafeWriter):
    """Fixed-size binary records, one per frame. `frame(...)` never raises."""
    label = "flight log"

    def __init__(self, path, capacity: int = 512, clock=time.time, meta: dict | None = None,
                 max_bytes: int | None = None):
        self.path = Path(path)
        self.clock = clock
        self.records = 0
        self.max_records = None if max_bytes is None else max(0, int(max_bytes) // RECORD_SIZE)
        self._cap = int(capacity)
        self._raw = bytearray(self._cap * RECORD_SIZE)
        self.buffer = np.frombuffer(self._raw, RECORD_DTYPE)   # numpy view of the same bytes
        self._n = 0
        self._last_flush = clock()
        self._pack = _STRUCT.pack_into
        self._report_cache = (None, None)
        self._no_sigma = 0
        self._sigma_age = SIGMA_EVERY
        self._sigma_last = _NAN9
        self._open(self.path, 0)
        if self._f is not None:
            try:
                self._f.write(json.dumps(header_dict(**(meta or {}))).encode() + b"\n")
            except OSError as exc:
                self._disable(f"flight log disabled: cannot write {self.path}: {exc}")

    def _sigma(self, estimator) -> tuple:
        """The estimator's 1-sigma bounds, refreshed every SIGMA_EVERY frames (the EKF's
        covariance itself only moves at ~100 Hz, and report() is not free); an estimator whose
        report has no sigma is asked again only every SIGMA_RECHECK frames."""
        key, fn = self._report_cache
        if key is not estimator:
            fn = getattr(estimator, "report", None)
            self._report_cache = (estimator, fn)
            self._no_sigma = 0
            self._sigma_age = SIGMA_EVERY
        if fn is None:
            return _NAN9
        if self._no_sigma:
            self._no_sigma -= 1
            return _NAN9
        self._sigma_age += 1
        if self._sigma_age < SIGMA_EVERY:
            return self._sigma_last
        self._sigma_age = 0
        try:
            s = _sigma_tuple(fn())
        except Exception:
            s = _NAN9
        if s is _NAN9:
            self._no_sigma = SIGMA_RECHECK
        self._sigma_last = s
        return s

    def frame(self, frame, est, sp, wrench, out, status=None, mode: int = 0, armed: bool = False,
              att_target=NAN3, estimator=None) -> None:
        """Append one record: SensorFrame, Estimate, Setpoint, Wrench, ActuatorCommand,
        AllocatorStatus (None: not saturated, every axis met)."""
        if self._f is None:
            return
        now = self.clock()
        try:
            rs = out.rotor_speed_rad_s
            pw = out.pwm_us
            sa = frame.servo_angle_rad
            sc = out.servo_angle_rad
            rm = frame.rotor_speed_rad_s
            ja = frame.joint_angle_rad
            sf = frame.surface_angle_rad
            a = est.airspeed
            bv, bi = frame.battery_voltage_v, frame.battery_current_a
            self._pack(
                self._raw, self._n * RECORD_SIZE,
                frame.time_s, now, frame.frame_count,
                *frame.pos_ned_m, *frame.vel_ned_m_s, *frame.q_ned_frd,
                *frame.gyro_true_frd_rad_s,
                *est.pos_ned_m, *est.vel_ned_m_s, *est.q_ned_frd, *est.omega_frd_rad_s,
                *est.accel_ned_m_s2, est.valid_attitude, est.valid_position,
                *(self._sigma(estimator) if estimator is not None else _NAN9),
                sp.kind, *sp.pos_ned_m, *sp.vel_ned_m_s, *sp.accel_ned_m_s2, sp.yaw_rad,
                sp.yaw_rate_rad_s, sp.roll_rad, sp.pitch_rad, sp.thrust_norm, sp.climb_rate_m_s,
                sp.use_position_xy, sp.use_position_z, *att_target,
                *wrench.force_frd_n, *wrench.torque_frd_nm,
                *(rs[:MAX_CHANNELS] + _PAD[len(rs):]), *(pw[:MAX_CHANNELS] + _PAD[len(pw):]),
                *((status.saturated, *status.wrench_achieved) if status is not None
                  else _NO_STATUS), mode, armed,
                *(sa[:MAX_CHANNELS] + _PAD[len(sa):]), *(sc[:MAX_CHANNELS] + _PAD[len(sc):]),
                *(rm[:MAX_CHANNELS] + _PAD[len(rm):]), *(ja[:MAX_CHANNELS] + _PAD[len(ja):]),
                *((a.airspeed_m_s, a.from_sensor) if a is not None else _NO_AIRSPEED),
                bv, bi, bv * bi, *(sf[:MAX_CHANNELS] + _PAD[len(sf):]))
        except Exception as exc:
            if not self.warnings or "bad record" not in self.warnings[-1]:
                self._warn(f"flight log: bad record skipped: {exc!r}")
            return
        self._n += 1
        self.records += 1
        if self._n >= self._cap or now - self._last_flush >= FLUSH_EVERY_S:
            self.flush(now)

    def flush(self, now: float | None = None) -> None:
        self._last_flush = self.clock() if now is None else now
        if self._f is None or not self._n:
            return
        try:
            self._f.write(memoryview(self._raw)[: self._n * RECORD_SIZE])
        except Exception as exc:
            self._disable(f"flight log disabled after write error: {exc}")
        self._n = 0
        if self.max_records is not None and self.records >= self.max_records and self._f:
            self._disable(f"flight log stopped at its cap ({self.records * RECORD_SIZE / 1e6:.1f} MB,"
                          f" sitl --log-max-mb): {self.path.name} is complete up to "
                          f"{self.records} frames; the tlog goes on")

    def close(self) -> None:
        self.flush()
        super().close()


class SensorLog(SafeWriter):
    """The physics' JSON state lines, verbatim, one per line (input of replay.py)."""
    label = "sensor log"

    def __init__(self, path, clock=time.time, buffer_bytes: int = 1 << 20,
                 max_bytes: int | None = None):
        self.path = Path(path)
        self.clock = clock
        self.lines = 0
        self.bytes = 0
        self.max_bytes = max_bytes
        self._last_flush = clock()
        self._open(self.path, buffer_bytes)

    def line(self, raw, now: float | None = None) -> None:
        """`raw`: the datagram bytes (ArduPilot framing b"\\n{...}\\n" or junk before it)."""
        f = self._f
        if f is None:
            return
        try:
            if raw[:1] == b"\n" and raw[-1:] == b"\n" and raw.count(b"\n", 1, -1) == 0:
                self.bytes += f.write(memoryview(raw)[1:])   # the common case: no copy
            else:
                seg = raw.strip().rpartition(b"\n")[2]
                self.bytes += f.write(seg + b"\n")
            self.lines += 1
            now = self.clock() if now is None else now
            if now - self._last_flush >= FLUSH_EVERY_S:
                self._last_flush = now
                f.flush()
                if self.max_bytes is not None and self.bytes >= self.max_bytes:
                    self._disable(f"sensor log stopped at its cap ({self.bytes / 1e6:.1f} MB, "
                                  f"sitl --log-max-mb): {self.path.name} holds the first "
                                  f"{self.lines} frames; the tlog goes on")
        except Exception as exc:
            self._disable(f"sensor log disabled after write error: {exc}")


# ------------------------------------------------------------------------------------ reading
def read_header(path) -> tuple[dict, int]:
    with open(path, "rb") as f:
        line = f.readline(1 << 20)
    if not line.endswith(b"\n"):
        raise ValueError(f"{path}: no header line")
    h = json.loads(line)
    if h.get("format") != FORMAT_NAME:
        raise ValueError(f"{path}: not a {FORMAT_NAME} file")
    return h, len(line)


def dtype_from_header(h: dict) -> np.dtype:
    dt = np.dtype([(f["name"], _np_code(f["dtype"]), tuple(f["shape"])) for f in h["fields"]])
    if dt.itemsize != h["record_size"]:
        raise ValueError(f"header record_size {h['record_size']} != fields {dt.itemsize}")
    return dt


def read_flight_log(path) -> tuple[dict, np.ndarray]:
    """(header, records): records is a numpy structured array, one element per frame."""
    h, off = read_header(path)
    dt = dtype_from_header(h)
    data = Path(path).read_bytes()
    n = (len(data) - off) // dt.itemsize
    return h, np.frombuffer(data, dt, count=n, offset=off)


def csv_columns(h: dict) -> list[str]:
    cols = []
    for f in h["fields"]:
        if f["shape"]:
            comp = f["components"] or [str(i) for i in range(f["shape"][0])]
            cols.extend(f"{f['name']}_{c}" for c in comp)
        else:
            cols.append(f["name"])
    return cols


def export_csv(path, out_path) -> Path:
    """Write the flight log as CSV (one column per component, header row from the schema)."""
    h, rec = read_flight_log(path)
    cols = []
    for f in h["fields"]:
        a = rec[f["name"]]
        a = a.astype(np.float64) if a.dtype.kind in "fb" and a.dtype != np.float64 else a
        cols.append(a.reshape(len(rec), -1).astype(np.float64) if a.dtype.kind != "f"
                    else a.reshape(len(rec), -1))
    mat = np.hstack(cols) if cols else np.zeros((0, 0))
    out_path = Path(out_path)
    with open(out_path, "w") as fh:
        fh.write(",".join(csv_columns(h)) + "\n")
        np.savetxt(fh, mat, delimiter=",", fmt="%.17g")
    return out_path
