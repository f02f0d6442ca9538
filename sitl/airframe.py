"""Airframe description: one YAML file in sitl/params/airframes/ read by both processes.

The same file builds simbridge's physics model and the autopilot's controller model, so the two
cannot drift apart (the autopilot may be handed a perturbed copy with `perturbed()` to test
robustness). Everything is SI, body frame FRD, world frame NED.

An airframe is a few scalar keys (identity, mass, inertia, the controller and allocator names)
plus typed components, one YAML section per kind, each parsed by the module that owns it
(sitl/components: rotor_models, rotors, hinges, body, battery, sensors; the open table
`sitl.components.KINDS`). Unknown keys and sections are errors naming the file, the line and
the key. `inherit: <airframe>` deep-merges a file over another one.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from sitl.components import (KINDS, AirframeError, BatteryModel, BodyModel, Hinge, Rotor,
                             RotorModel, Section, YMap, deep_merge, load_yaml, rotor_poses,
                             servo_axes)
from sitl.components.registry import MAX_CHANNEL
from sitl.geometry import G
from sitl.paths import airframe_dirs

__all__ = ["Airframe", "AirframeError", "BatteryModel", "BodyModel", "Hinge", "Rotor",
           "RotorModel", "MAV_TYPES", "VEHICLE_TYPES", "available_airframes", "airframe_path",
           "load_airframe"]

MAV_TYPES = {  # MAV_TYPE values we may present (MAVLink common.xml)
    "FIXED_WING": 1, "QUADROTOR": 2, "COAXIAL": 3, "HELICOPTER": 4, "HEXAROTOR": 13,
    "OCTOROTOR": 14, "TRICOPTER": 15, "VTOL_TAILSITTER_DUOROTOR": 19,
    "VTOL_TAILSITTER_QUADROTOR": 20, "VTOL_TILTROTOR": 21, "VTOL_FIXEDROTOR": 22,
    "VTOL_TAILSITTER": 23, "VTOL_TILTWING": 24, "DODECAROTOR": 29,
}
VEHICLE_TYPES = ("copter",)       # mode-table selector (ArduCopter); the VTOL issues add quadplane
FRAME_CLASSES = ("quad", "hexa", "octa", "octaquad", "y6", "tri")   # ArduPilot FRAME_CLASS names
CORE_KINDS = ("rotor_models", "rotors", "hinges", "body", "battery", "sensors")


@dataclass(frozen=True)
class Airframe:
    name: str
    description: str
    vehicle: str                    # mode table (VEHICLE_TYPES)
    mav_type: str
    frame_class: str
    omnidirectional: bool           # fully actuated: attitude independent of force
    controller: str
    allocator: str
    mass_kg: float
    inertia_kg_m2: tuple[float, float, float]
    arm_length_m: float             # lever l of OS4 eq. 4 (largest rotor lever about the CoM)
    rotors: tuple[Rotor, ...]
    hinges: tuple[Hinge, ...]
    body: BodyModel
    battery: BatteryModel
    sensors: dict[str, float]
    parameters: dict[str, float]
    more: Mapping[str, Any] = field(default_factory=dict)   # kinds registered after the core
    source_path: str = ""

    # -- components ----------------------------------------------------------------------
    @property
    def components(self) -> dict[str, Any]:
        """Every component kind of this airframe -> its parsed value."""
        return {"rotors": self.rotors, "hinges": self.hinges, "body": self.body,
                "battery": self.battery, "sensors": self.sensors, **self.more}

    def component(self, kind: str, default: Any = None) -> Any:
        return self.components.get(kind, default)

    @property
    def rotor_models(self) -> dict[str, RotorModel]:
        return {r.model.name: r.model for r in self.rotors}

    def hinge(self, name: str) -> Hinge:
        for h in self.hinges:
            if h.name == name:
                return h
        raise KeyError(name)

    @property
    def servos(self):
        """Every hinge axis in servo order (ascending channel): sitl.components.servo_axes."""
        return servo_axes(self.hinges)

    def rotor_poses(self, servo_angles=None) -> tuple[np.ndarray, np.ndarray]:
        """(positions (n, 3), thrust axes (n, 3)) FRD at the servo angles (servo order)."""
        return rotor_poses(self.rotors, self.hinges, servo_angles)

    # -- compatibility accessors (the autopilot reads these) --------------------------------
    @property
    def rotor(self) -> RotorModel:
        """The rotor model shared by every rotor (an error when they differ: use rotors[i].model)."""
        models = {r.model for r in self.rotors}
        if len(models) != 1:
            raise AirframeError(f"{self.name}: rotors use {len(models)} rotor models")
        return self.rotors[0].model

    @property
    def mav_type_id(self) -> int:
        return MAV_TYPES[self.mav_type]

    @property
    def n_rotors(self) -> int:
        return len(self.rotors)

    def max_thrust_n(self) -> float:
        """Sum of every rotor's thrust at max speed (axes vertical)."""
        return float(sum(r.model.thrust_coeff_b * r.model.max_speed_rad_s ** 2
                         for r in self.rotors))

    def hover_speed_rad_s(self, g: float = G) -> float:
        """The common rotor speed at which the thrust of all rotors equals the weight (axes
        vertical)."""
        return float(np.sqrt(self.mass_kg * g / sum(r.model.thrust_coeff_b for r in self.rotors)))

    def effectiveness_matrix(self, servo_angles=None) -> np.ndarray:
        """6 x n map from squared rotor speeds W_i^2 to the body wrench (F_frd, tau_frd), with
        the thrust axes at `servo_angles` (None: zero).

        Column i = b_i a_i ; b_i (r_i x a_i) - spin_i d_i a_i, the geometric form of OS4 eq. 4/6
        and seed 002 Sec. 4.1 (thrust, lever torque and drag torque of rotor i).
        """
        pos, axes = self.rotor_poses(servo_angles)
        cols = []
        for r, p, a in zip(self.rotors, pos, axes):
            b, d = r.model.thrust_coeff_b, r.model.drag_coeff_d
            cols.append(np.concatenate([b * a, b * np.cross(p, a) - r.spin * d * a]))
        return np.array(cols).T

    def with_rotor_model(self, model: RotorModel) -> "Airframe":
        """A copy whose rotors all use `model`."""
        return dataclasses.replace(self, rotors=tuple(dataclasses.replace(r, model=model)
                                                      for r in self.rotors))

    def perturbed(self, mass_scale: float = 1.0, inertia_scale: float = 1.0,
                  thrust_scale: float = 1.0) -> "Airframe":
        """A deliberately imperfect copy for the controller's model (robustness tests)."""
        rotors = tuple(dataclasses.replace(r, model=dataclasses.replace(
            r.model, thrust_coeff_b=r.model.thrust_coeff_b * thrust_scale)) for r in self.rotors)
        return dataclasses.replace(
            self, mass_kg=self.mass_kg * mass_scale,
            inertia_kg_m2=tuple(i * inertia_scale for i in self.inertia_kg_m2), rotors=rotors)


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


def _read_yaml(path: Path, depth: int = 0) -> YMap:
    """The YAML mapping of `path` with line marks; `inherit: <airframe>` deep-merges this file
    over that one (a variant such as biotetra_ideal.yaml changes a few keys of biotetra.yaml)."""
    raw = load_yaml(path)
    parent = raw.pop("inherit", None)
    if parent is not None:
        if depth > 4:
            raise AirframeError(f"{path}: 'inherit' nested too deeply")
        raw = deep_merge(_read_yaml(airframe_path(str(parent), near=path), depth + 1), raw)
    return raw


def _lever_arm(r: Rotor) -> float:
    """Distance of the thrust line from the CoM (zero angles): |p - (p . a) a|."""
    p, a = np.asarray(r.position_frd_m), np.asarray(r.axis_frd)
    return float(np.linalg.norm(p - (p @ a) * a))


def load_airframe(name: str) -> Airframe:
    """Load and validate `sitl/params/airframes/<name>.yaml` (or a path to a YAML file)."""
    path = airframe_path(name)
    top = Section(_read_yaml(path), "", str(path), 1)
    parsed: dict[str, Any] = {}
    for kind, k in KINDS.items():
        parsed[kind] = k.parse(top, parsed)
    ident = dict(
        name=top.text("name", path.stem), description=top.text("description", ""),
        vehicle=top.text("vehicle", "copter", VEHICLE_TYPES),
        mav_type=top.text("mav_type", "QUADROTOR", MAV_TYPES),
        frame_class=top.text("frame_class", "quad", FRAME_CLASSES),
        omnidirectional=top.boolean("omnidirectional", False),
        controller=top.text("controller", "os4"),
        allocator=top.text("allocator", "fixed_rotor_mixer"))
    mass = top.num("mass_kg", positive=True)
    inertia = top.vec("inertia_kg_m2")
    if min(inertia) <= 0:
        raise top.error("inertia_kg_m2", "must be positive")
    params = top.section("parameters")
    parameters = {k: params.raw(k) for k in params.keys()}
    for k, v in parameters.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise params.error(k, f"expected a number, got {v!r}")
    rotors: tuple[Rotor, ...] = parsed["rotors"]
    if not rotors:
        raise top.error("rotors", "an airframe needs at least one rotor")
    chans = [r.channel for r in rotors] + [s.axis.channel for s in servo_axes(parsed["hinges"])]
    if len(set(chans)) != len(chans) or max(chans) > MAX_CHANNEL:
        raise top.error("rotors", f"rotor and servo channels must be distinct in "
                        f"0..{MAX_CHANNEL}, got {chans}")
    arm = top.num("arm_length_m", 0.0, nonneg=True) or max(_lever_arm(r) for r in rotors)
    top.done()
    return Airframe(
        **ident, mass_kg=mass, inertia_kg_m2=inertia, arm_length_m=arm, rotors=rotors,
        hinges=parsed["hinges"], body=parsed["body"], battery=parsed["battery"],
        sensors=parsed["sensors"], parameters=parameters,
        more={k: v for k, v in parsed.items() if k not in CORE_KINDS}, source_path=str(path))
