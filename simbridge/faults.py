"""Run-time sensor and motor faults of the physics process (see docs/faults.md).

A `FaultState` is owned by the Simulator and read by the sensor models every sample. It changes
only through `apply(spec, t)` (a control datagram, a scripted `--fault`, or a test), so a run with
the same seed, the same actuator frames and the same fault schedule is bit-identical. Faults
draw no random numbers of their own: a faulted sensor still takes exactly the draws it would
have taken, so a fault changes the faulted sensor's output and nothing else.

Spec (JSON object; every part optional; `{}` changes nothing and just queries the state):

    {"clear": true,                                   # all faults off (applied first)
     "gps":  {"mode": "ok"|"lost"|"degraded", "noise_scale": k, "fix_type": n, "satellites": n},
     "mag":  {"disturbance_gauss": [x, y, z], "frame": "body"|"earth"},
     "baro": {"drift_m_per_s": r, "offset_m": o},
     "imu":  {"gyro_bias_step_rad_s": [x, y, z], "accel_bias_step_m_s2": [x, y, z]},
     "motor": {"instance": k, "mode": "off"|"ok"}}   # k 1-based, 0 = all (MAV_CMD_INJECT_FAILURE)

An off motor's ESC output is cut: its speed command is 0 whatever the PWM, so it spins down
with the motor lag and its thrust k1 W^2 (and drag torque) go with it. Motor faults accumulate
(`off` is a set of instances); `{"motor": {"clear": true}}` turns them all back on.

Inside a sensor section the given fields replace those fields, omitted ones keep their value;
`"clear": true` inside a section resets that sensor first. A spec is validated as a whole before
anything changes: an invalid spec raises FaultError and leaves the state untouched.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

GPS_MODES = ("ok", "lost", "degraded")
MAG_FRAMES = ("body", "earth")
MOTOR_MODES = ("ok", "off")
MAX_MOTORS = 32          # servo packets carry at most 32 channels


class FaultError(ValueError):
    pass


@dataclass(frozen=True, slots=True)
class GpsFault:
    mode: str = "ok"               # ok | lost (nothing delivered) | degraded
    noise_scale: float = 5.0       # degraded: noise (and eph/epv) x this
    fix_type: int = 2              # degraded: reported GPS_FIX_TYPE (2 = 2D)
    satellites: int = 5            # degraded: reported satellites


@dataclass(frozen=True, slots=True)
class MagFault:
    disturbance_gauss: tuple = (0.0, 0.0, 0.0)
    frame: str = "body"            # body: added in FRD axes; earth: a NED field offset


@dataclass(frozen=True, slots=True)
class BaroFault:
    drift_m_per_s: float = 0.0
    offset_m: float = 0.0          # altitude error at since_s (positive: baro reads high)
    since_s: float = 0.0

    def error_m(self, t: float) -> float:
        return self.offset_m + self.drift_m_per_s * (t - self.since_s)


@dataclass(frozen=True, slots=True)
class ImuFault:
    gyro_bias_step_rad_s: tuple = (0.0, 0.0, 0.0)
    accel_bias_step_m_s2: tuple = (0.0, 0.0, 0.0)


_DEFAULTS = {"gps": GpsFault(), "mag": MagFault(), "baro": BaroFault(), "imu": ImuFault(),
             "motor": frozenset()}                   # motor: the 1-based instances that are off
_FIELDS = {"gps": ("mode", "noise_scale", "fix_type", "satellites", "clear"),
           "mag": ("disturbance_gauss", "frame", "clear"),
           "baro": ("drift_m_per_s", "offset_m", "clear"),
           "imu": ("gyro_bias_step_rad_s", "accel_bias_step_m_s2", "clear"),
           "motor": ("instance", "mode", "clear")}


def _num(where: str, v, lo: float, hi: float) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
            or not lo <= v <= hi:
        raise FaultError(f"{where}: expected a number in [{lo:g}, {hi:g}], got {v!r}")
    return float(v)


def _int(where: str, v, lo: int, hi: int) -> int:
    x = _num(where, v, lo, hi)
    if x != int(x):
        raise FaultError(f"{where}: expected an integer, got {v!r}")
    return int(x)


def _vec3(where: str, v, limit: float) -> tuple:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        raise FaultError(f"{where}: expected 3 numbers, got {v!r}")
    return tuple(_num(where, x, -limit, limit) for x in v)


def _choice(where: str, v, options) -> str:
    if v not in options:
        raise FaultError(f"{where}: expected one of {'|'.join(options)}, got {v!r}")
    return v


def _flag(where: str, v) -> bool:
    if not isinstance(v, bool):
        raise FaultError(f"{where}: expected true or false, got {v!r}")
    return v


class FaultState:
    """Current faults (None = that sensor healthy / every motor on) and the scripted schedule.

    `n_motors`: the vehicle's motor count (instances above it are rejected; instance 0 means
    motors 1..n_motors); without a vehicle (validating a command line) up to MAX_MOTORS."""

    def __init__(self, n_motors: int | None = None):
        self.n_motors = MAX_MOTORS if n_motors is None else int(n_motors)
        self.schedule: list[tuple[float, dict]] = []    # (sim time, spec), sorted by time
        self.applied = 0
        self.clear()

    def clear(self) -> None:
        self.gps: GpsFault | None = None
        self.mag: MagFault | None = None
        self.baro: BaroFault | None = None
        self.imu: ImuFault | None = None
        self.motor: frozenset[int] | None = None        # 1-based instances that are off
        self._params = dict(_DEFAULTS)                   # last parameters, also while healthy

    # -- changes -------------------------------------------------------------------------------
    def validate(self, spec) -> dict:
        """The new per-sensor parameters `spec` would give (validated); FaultError if invalid."""
        if not isinstance(spec, dict):
            raise FaultError(f"fault spec must be an object, got {type(spec).__name__}")
        unknown = set(spec) - {"clear", *_FIELDS}
        if unknown:
            raise FaultError(f"unknown fault key {sorted(unknown)[0]!r} "
                             f"(known: clear, {', '.join(_FIELDS)})")
        new = dict(_DEFAULTS) if "clear" in spec and _flag("clear", spec["clear"]) \
            else dict(self._params)
        for name in _FIELDS:
            sec = spec.get(name)
            if sec is None:
                continue
            if not isinstance(sec, dict):
                raise FaultError(f"{name}: expected an object, got {sec!r}")
            bad = set(sec) - set(_FIELDS[name])
            if bad:
                raise FaultError(f"unknown field {name}.{sorted(bad)[0]} "
                                 f"(known: {', '.join(_FIELDS[name])})")
            cur = _DEFAULTS[name] if "clear" in sec and _flag(f"{name}.clear", sec["clear"]) \
                else new[name]
            new[name] = getattr(self, f"_update_{name}")(cur, sec)
        return new

    @staticmethod
    def _update_gps(cur: GpsFault, s: dict) -> GpsFault:
        kw = {}
        if "mode" in s:
            kw["mode"] = _choice("gps.mode", s["mode"], GPS_MODES)
        if "noise_scale" in s:
            kw["noise_scale"] = _num("gps.noise_scale", s["noise_scale"], 0.0, 1000.0)
        if "fix_type" in s:
            kw["fix_type"] = _int("gps.fix_type", s["fix_type"], 0, 8)
        if "satellites" in s:
            kw["satellites"] = _int("gps.satellites", s["satellites"], 0, 255)
        return replace(cur, **kw)

    @staticmethod
    def _update_mag(cur: MagFault, s: dict) -> MagFault:
        kw = {}
        if "disturbance_gauss" in s:
            kw["disturbance_gauss"] = _vec3("mag.disturbance_gauss", s["disturbance_gauss"], 100.0)
        if "frame" in s:
            kw["frame"] = _choice("mag.frame", s["frame"], MAG_FRAMES)
        return replace(cur, **kw)

    @staticmethod
    def _update_baro(cur: BaroFault, s: dict) -> BaroFault:
        # since_s/offset_m are re-based at apply time (see apply), here only the raw fields
        kw = {}
        if "drift_m_per_s" in s:
            kw["drift_m_per_s"] = _num("baro.drift_m_per_s", s["drift_m_per_s"], -1000.0, 1000.0)
        if "offset_m" in s:
            kw["offset_m"] = _num("baro.offset_m", s["offset_m"], -1e5, 1e5)
        return replace(cur, **kw)

    @staticmethod
    def _update_imu(cur: ImuFault, s: dict) -> ImuFault:
        kw = {}
        if "gyro_bias_step_rad_s" in s:
            kw["gyro_bias_step_rad_s"] = _vec3("imu.gyro_bias_step_rad_s",
                                               s["gyro_bias_step_rad_s"], 100.0)
        if "accel_bias_step_m_s2" in s:
            kw["accel_bias_step_m_s2"] = _vec3("imu.accel_bias_step_m_s2",
                                               s["accel_bias_step_m_s2"], 1000.0)
        return replace(cur, **kw)

    def _update_motor(self, cur: frozenset, s: dict) -> frozenset:
        if "mode" not in s:
            if "instance" in s:
                raise FaultError("motor: 'instance' needs a 'mode' (off|ok)")
            return cur
        mode = _choice("motor.mode", s["mode"], MOTOR_MODES)
        k = _int("motor.instance", s.get("instance", 0), 0, self.n_motors)
        which = frozenset(range(1, self.n_motors + 1)) if k == 0 else frozenset((k,))
        return cur | which if mode == "off" else cur - which

    def motor_off_index(self) -> tuple[int, ...]:
        """0-based indices of the off motors (empty when all run)."""
        return () if self.motor is None else tuple(k - 1 for k in sorted(self.motor))

    def apply(self, spec: dict, t: float) -> None:
        """Apply one spec at sim time `t` (all or nothing); FaultError if it is invalid."""
        new = self.validate(spec)
        old_baro = self._params["baro"]
        b = new["baro"]
        if b is not old_baro:
            # re-base at t: an explicit offset_m is the error from now on; otherwise the error
            # stays continuous (drift accumulated so far becomes the offset)
            sec = spec.get("baro") or {}
            cleared = spec.get("clear") is True or sec.get("clear") is True
            if "offset_m" in sec:
                off = b.offset_m
            elif cleared:
                off = 0.0
            else:
                off = old_baro.error_m(t) if self.baro is not None else 0.0
            b = new["baro"] = BaroFault(b.drift_m_per_s, off, t)
        self._params = new
        g, m, i = new["gps"], new["mag"], new["imu"]
        self.gps = None if g.mode == "ok" else g
        self.mag = None if not any(m.disturbance_gauss) else m
        self.baro = None if b.drift_m_per_s == 0.0 and b.offset_m == 0.0 else b
        self.imu = None if not (any(i.gyro_bias_step_rad_s) or any(i.accel_bias_step_m_s2)) \
            else i
        self.motor = new["motor"] or None
        self.applied += 1

    def add_scheduled(self, t: float, spec: dict) -> None:
        """Apply `spec` at the first frame whose time is >= t (validated against defaults)."""
        if not (isinstance(t, (int, float)) and math.isfinite(t) and t >= 0):
            raise FaultError(f"fault time must be a number >= 0, got {t!r}")
        FaultState(self.n_motors).validate(spec)
        self.schedule.append((float(t), spec))
        self.schedule.sort(key=lambda e: e[0])          # stable: same time keeps order

    def tick(self, t: float) -> None:
        """Apply every scheduled spec that is due at sim time t (called once per frame)."""
        sched = self.schedule
        while sched and sched[0][0] <= t + 1e-9:
            _, spec = sched.pop(0)
            self.apply(spec, t)

    # -- reporting -----------------------------------------------------------------------------
    def active(self) -> list[str]:
        return [n for n in _FIELDS if getattr(self, n) is not None]

    def to_dict(self) -> dict:
        """The whole state in the spec's JSON form (healthy sensors shown healthy)."""
        p = self._params
        g, m, b, i = p["gps"], p["mag"], p["baro"], p["imu"]
        return {"gps": {"mode": g.mode, "noise_scale": g.noise_scale, "fix_type": g.fix_type,
                        "satellites": g.satellites},
                "mag": {"disturbance_gauss": list(m.disturbance_gauss), "frame": m.frame},
                "baro": {"drift_m_per_s": b.drift_m_per_s, "offset_m": b.offset_m,
                         "since_s": b.since_s},
                "imu": {"gyro_bias_step_rad_s": list(i.gyro_bias_step_rad_s),
                        "accel_bias_step_m_s2": list(i.accel_bias_step_m_s2)},
                "motor": {"off": sorted(p["motor"]), "count": self.n_motors},
                "active": self.active(), "applied": self.applied,
                "scheduled": len(self.schedule)}


# -- the command line grammar: SECTION.FIELD=VALUE@T | SECTION.clear@T | clear@T --------------
#    plus motor.off=K@T / motor.ok=K@T = {"motor": {"instance": K, "mode": "off"|"ok"}}
def _value(text: str):
    t = text.strip()
    if t.lower() in ("true", "false"):
        return t.lower() == "true"
    if "," in t:
        try:
            return [float(x) for x in t.split(",")]
        except ValueError:
            raise FaultError(f"bad vector {text!r} (expected X,Y,Z numbers)") from None
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def parse_fault_arg(text: str) -> tuple[float, dict]:
    """`gps.mode=lost@30` -> (30.0, {"gps": {"mode": "lost"}}); `motor.off=2@10` ->
    (10.0, {"motor": {"instance": 2, "mode": "off"}}); FaultError with a reason."""
    body, at, when = text.rpartition("@")
    if not at:
        raise FaultError(f"{text!r}: missing @TIME (e.g. gps.mode=lost@30)")
    try:
        t = float(when)
    except ValueError:
        raise FaultError(f"{text!r}: bad time {when!r}") from None
    if not (math.isfinite(t) and t >= 0):
        raise FaultError(f"{text!r}: time must be >= 0 s")
    key, eq, raw = body.partition("=")
    key = key.strip()
    if not eq:
        if key.endswith("clear") or key == "clear":
            raw, eq = "true", "="
        else:
            raise FaultError(f"{text!r}: expected KEY=VALUE@TIME")
    value = _value(raw)
    if key == "clear":
        spec = {"clear": value}
    else:
        sec, dot, fld = key.partition(".")
        if not dot or not fld:
            raise FaultError(f"{text!r}: key must be SECTION.FIELD (gps, mag, baro, imu, motor) "
                             "or clear")
        if sec == "motor" and fld in MOTOR_MODES:
            spec = {"motor": {"instance": value, "mode": fld}}
        else:
            spec = {sec: {fld: value}}
    try:
        FaultState().validate(spec)
    except FaultError as exc:
        raise FaultError(f"{text!r}: {exc}") from None
    return t, spec
