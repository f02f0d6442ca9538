"""Airframe description: one YAML file in params/airframes/ read by both processes.

The same file builds simbridge's physics model and the autopilot's controller model, so the two
cannot drift apart (the autopilot may be handed a perturbed copy with `perturbed()` to test
robustness). Everything is SI, body frame FRD, world frame NED.

Later airframes add sections (tilt modules, arm links, wings); unknown sections are kept in
`extra` so a loader for them can live next to the code that needs them.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from sitl.geometry import G
from sitl.paths import airframe_dirs

MAV_TYPES = {  # MAV_TYPE values we may present (MAVLink common.xml)
    "FIXED_WING": 1, "QUADROTOR": 2, "COAXIAL": 3, "HELICOPTER": 4, "HEXAROTOR": 13,
    "OCTOROTOR": 14, "TRICOPTER": 15, "VTOL_TAILSITTER_DUOROTOR": 19,
    "VTOL_TAILSITTER_QUADROTOR": 20, "VTOL_TILTROTOR": 21, "VTOL_FIXEDROTOR": 22,
    "VTOL_TAILSITTER": 23, "VTOL_TILTWING": 24, "DODECAROTOR": 29,
}


class AirframeError(ValueError):
    """The airframe file is missing, malformed or physically inconsistent."""


@dataclass(frozen=True)
class Rotor:
    """One rotor fixed to the body: thrust f = b W^2 along `axis_frd`, drag torque d W^2.

    spin = +1 when the rotor's angular velocity points along the thrust axis, -1 against it.
    Reaction (drag) torque on the body = -spin * d W^2 * axis (seed 002 Sec. 4.1, kappa_i sign).
    """
    position_frd_m: tuple[float, float, float]
    axis_frd: tuple[float, float, float]
    spin: int
    channel: int


@dataclass(frozen=True)
class RotorModel:
    thrust_coeff_b: float
    drag_coeff_d: float
    rotor_inertia_kg_m2: float
    motor_time_constant_s: float
    max_speed_rad_s: float
    min_speed_rad_s: float
    idle_speed_rad_s: float


@dataclass(frozen=True)
class BodyModel:
    drag_coeff_n_s2_m2: tuple[float, float, float]
    gear_points_frd_m: tuple[tuple[float, float, float], ...]
    gear_radius_m: float


@dataclass(frozen=True)
class BatteryModel:
    cells: int
    capacity_mah: float
    cell_full_v: float
    cell_empty_v: float
    internal_resistance_ohm: float
    avionics_current_a: float
    motor_efficiency: float


@dataclass(frozen=True)
class Airframe:
    name: str
    description: str
    mav_type: str
    frame_class: str
    controller: str
    allocator: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    arm_length_m: float             # lever l of OS4 eq. 4 (rotor distance from the CoM)
    rotor: RotorModel
    rotors: tuple[Rotor, ...]
    body: BodyModel
    battery: BatteryModel
    sensors: dict[str, float]
    parameters: dict[str, float]
    extra: dict[str, Any] = field(default_factory=dict)
    source_path: str = ""
    vehicle: str = "copter"         # vehicle type: selects the mode table (YAML `vehicle:`)

    @property
    def mav_type_id(self) -> int:
        return MAV_TYPES[self.mav_type]

    @property
    def omnidirectional(self) -> bool:
        """Fully actuated (attitude independent of force): `omnidirectional: true` in the YAML."""
        return bool(self.extra.get("omnidirectional", False))

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    def max_thrust_n(self) -> float:
        """Collective thrust with every rotor at max speed (axes vertical)."""
        return self.n_rotors * self.rotor.thrust_coeff_b * self.rotor.max_speed_rad_s ** 2

    def hover_speed_rad_s(self, g: float = G) -> float:
        """Rotor speed at which the thrust of all rotors equals the weight (axes vertical)."""
        return float(np.sqrt(self.mass_kg * g / (self.n_rotors * self.rotor.thrust_coeff_b)))

    def effectiveness_matrix(self) -> np.ndarray:
        """6 x n map from squared rotor speeds W_i^2 to the body wrench (F_frd, tau_frd).

        Column i = b a_i ; b (r_i x a_i) - spin_i d a_i, the geometric form of OS4 eq. 4/6 and
        seed 002 Sec. 4.1 (thrust, lever torque and drag torque of rotor i).
        """
        b, d = self.rotor.thrust_coeff_b, self.rotor.drag_coeff_d
        cols = []
        for r in self.rotors:
            a = np.asarray(r.axis_frd, float)
            p = np.asarray(r.position_frd_m, float)
            cols.append(np.concatenate([b * a, b * np.cross(p, a) - r.spin * d * a]))
        return np.array(cols).T

    def perturbed(self, mass_scale: float = 1.0, inertia_scale: float = 1.0,
                  thrust_scale: float = 1.0) -> "Airframe":
        """A deliberately imperfect copy for the controller's model (robustness tests)."""
        return dataclasses.replace(
            self, mass_kg=self.mass_kg * mass_scale,
            inertia_kg_m2=tuple(i * inertia_scale for i in self.inertia_kg_m2),
            rotor=dataclasses.replace(self.rotor,
                                      thrust_coeff_b=self.rotor.thrust_coeff_b * thrust_scale))


def _vec3(v: Any, what: str) -> tuple[float, float, float]:
    try:
        out = tuple(float(x) for x in v)
    except (TypeError, ValueError) as exc:
        raise AirframeError(f"{what}: expected 3 numbers, got {v!r}") from exc
    if len(out) != 3 or not all(np.isfinite(out)):
        raise AirframeError(f"{what}: expected 3 finite numbers, got {v!r}")
    return out  # type: ignore[return-value]


def _positive(d: dict, key: str, what: str) -> float:
    if key not in d:
        raise AirframeError(f"{what}: missing '{key}'")
    v = float(d[key])
    if not np.isfinite(v) or v <= 0:
        raise AirframeError(f"{what}.{key} must be > 0, got {v}")
    return v


def available_airframes() -> list[str]:
    """Names of every airframe found in $SITL_PARAMS_DIR and the shipped airframes."""
    return sorted({p.stem for d in airframe_dirs() for p in d.glob("*.yaml")})


def airframe_path(name: str, near: Path | None = None) -> Path:
    """The YAML file of airframe `name`: a path to a .yaml/.yml file, or a name looked up in the
    directory of `near` (the file that `inherit:`s it), then $SITL_PARAMS_DIR, then the shipped
    airframes; the first match wins."""
    p = Path(name).expanduser()
    here = [near.parent] if near is not None and not p.is_absolute() else []
    if p.suffix in (".yaml", ".yml"):
        for cand in [*(d / p for d in here), p]:
            if cand.is_file():
                return cand
        raise AirframeError(f"airframe file not found: {name}")
    dirs = [*here, *airframe_dirs()]
    for d in dirs:
        if (d / f"{name}.yaml").is_file():
            return d / f"{name}.yaml"
    raise AirframeError(f"unknown airframe '{name}' (have: {', '.join(available_airframes())}; "
                        f"looked in {', '.join(str(d) for d in dirs)})")


def _deep_merge(base: dict, over: dict) -> dict:
    out = dict(base)
    for k, v in over.items():
        out[k] = _deep_merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) \
            else v
    return out


def _read_yaml(path: Path, depth: int = 0) -> dict:
    """The YAML mapping of `path`; `inherit: <airframe>` deep-merges this file over that one
    (a variant such as biotetra_ideal.yaml changes a few keys of biotetra.yaml)."""
    with open(path) as f:
        raw = yaml.safe_load(f)
    if not isinstance(raw, dict):
        raise AirframeError(f"{path}: not a mapping")
    parent = raw.pop("inherit", None)
    if parent is not None:
        if depth > 4:
            raise AirframeError(f"{path}: 'inherit' nested too deeply")
        raw = _deep_merge(_read_yaml(airframe_path(str(parent), near=path), depth + 1), raw)
    return raw


def _rotors_from_tilt_modules(sec: dict) -> list[dict]:
    """Rotor entries at zero tilt for an airframe described by `tilt_modules:` (the physics and
    the allocator use the live tilt; these give battery power, rotor count and arm length)."""
    from sitl.tilt_modules import load_tilt_modules
    try:
        tm = load_tilt_modules(sec)
    except (KeyError, ValueError, TypeError) as exc:
        raise AirframeError(f"tilt_modules: {exc}") from exc
    return [{"position_frd_m": tm.positions_frd_m[i].tolist(),
             "axis_frd": tm.thrust_dir_frd(i, 0.0, 0.0).tolist(), "spin": tm.spin[i],
             "channel": tm.motor_channels[i]} for i in range(tm.n)]


def load_airframe(name: str) -> Airframe:
    """Load and validate `params/airframes/<name>.yaml` (or a path to a YAML file)."""
    path = airframe_path(name)
    raw = _read_yaml(path)
    if "tilt_modules" in raw and not raw.get("rotors"):
        raw["rotors"] = _rotors_from_tilt_modules(raw["tilt_modules"])
    known = {"name", "description", "mav_type", "frame_class", "frame_layout", "controller",
             "allocator", "mass_kg", "inertia_kg_m2", "arm_length_m", "rotor", "rotors", "body",
             "battery", "sensors", "parameters", "vehicle"}
    mav_type = str(raw.get("mav_type", "QUADROTOR"))
    if mav_type not in MAV_TYPES:
        raise AirframeError(f"{path}: mav_type {mav_type} not one of {sorted(MAV_TYPES)}")
    rm = raw.get("rotor", {})
    rotor = RotorModel(
        thrust_coeff_b=_positive(rm, "thrust_coeff_b", "rotor"),
        drag_coeff_d=_positive(rm, "drag_coeff_d", "rotor"),
        rotor_inertia_kg_m2=float(rm.get("rotor_inertia_kg_m2", 0.0)),
        motor_time_constant_s=_positive(rm, "motor_time_constant_s", "rotor"),
        max_speed_rad_s=_positive(rm, "max_speed_rad_s", "rotor"),
        min_speed_rad_s=float(rm.get("min_speed_rad_s", 0.0)),
        idle_speed_rad_s=float(rm.get("idle_speed_rad_s", 0.0)),
    )
    rotors = []
    for i, r in enumerate(raw.get("rotors") or []):
        axis = np.asarray(_vec3(r.get("axis_frd", (0, 0, -1)), f"rotors[{i}].axis_frd"))
        n = np.linalg.norm(axis)
        if n < 1e-9:
            raise AirframeError(f"rotors[{i}].axis_frd is zero")
        spin = int(r.get("spin", 0))
        if spin not in (-1, 1):
            raise AirframeError(f"rotors[{i}].spin must be +1 or -1")
        rotors.append(Rotor(position_frd_m=_vec3(r["position_frd_m"], f"rotors[{i}].position"),
                            axis_frd=tuple(axis / n), spin=spin, channel=int(r.get("channel", i))))
    bm = raw.get("body", {})
    body = BodyModel(
        drag_coeff_n_s2_m2=_vec3(bm.get("drag_coeff_n_s2_m2", (0, 0, 0)), "body.drag"),
        gear_points_frd_m=tuple(_vec3(p, "body.gear_points_frd_m")
                                for p in bm.get("gear_points_frd_m", [])),
        gear_radius_m=float(bm.get("gear_radius_m", 0.01)),
    )
    bat = raw.get("battery", {})
    battery = BatteryModel(
        cells=int(bat.get("cells", 3)), capacity_mah=float(bat.get("capacity_mah", 2200)),
        cell_full_v=float(bat.get("cell_full_v", 4.2)),
        cell_empty_v=float(bat.get("cell_empty_v", 3.3)),
        internal_resistance_ohm=float(bat.get("internal_resistance_ohm", 0.05)),
        avionics_current_a=float(bat.get("avionics_current_a", 0.3)),
        motor_efficiency=float(bat.get("motor_efficiency", 0.6)),
    )
    inertia = _vec3(raw.get("inertia_kg_m2"), "inertia_kg_m2")
    if min(inertia) <= 0:
        raise AirframeError("inertia_kg_m2 must be positive")
    return Airframe(
        name=str(raw.get("name", path.stem)), description=str(raw.get("description", "")),
        mav_type=mav_type, frame_class=str(raw.get("frame_class", "quad")),
        controller=str(raw.get("controller", "os4")),
        allocator=str(raw.get("allocator", "fixed_rotor_mixer")),
        mass_kg=_positive(raw, "mass_kg", "airframe"), inertia_kg_m2=inertia,
        arm_length_m=float(raw.get("arm_length_m") or max(
            (float(np.linalg.norm(r.position_frd_m)) if "tilt_modules" in raw else
             float(np.hypot(r.position_frd_m[0], r.position_frd_m[1])) for r in rotors),
            default=0.0)),
        rotor=rotor, rotors=tuple(rotors), body=body, battery=battery,
        sensors={k: float(v) for k, v in (raw.get("sensors") or {}).items()},
        parameters=dict(raw.get("parameters") or {}),
        extra={k: v for k, v in raw.items() if k not in known},
        source_path=str(path), vehicle=str(raw.get("vehicle", "copter")),
    )
