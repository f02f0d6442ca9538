"""Rotors: named rotor models and the rotors that use them (OS4 seed 003 eq. 4-10).

    rotor_models:                       # one or more; rotors pick one by name
      lift: {thrust_coeff_b: .., drag_coeff_d: .., rotor_inertia_kg_m2: ..,
             motor_time_constant_s: .., max_speed_rad_s: .., min_speed_rad_s: .., idle_speed_rad_s: ..,
             radius_m: ..,             # optional: the propeller radius (slipstream, inflow)
             thrust_advance: [k1, k2, k3], torque_advance: [q1, q2, q3]}   # optional, below
    rotors:                             # in motor-number order (ArduPilot motor i = rotors[i-1])
      - {name: m1, position_frd_m: [x, y, z], axis_frd: [0, 0, -1], spin: 1, channel: 0,
         model: lift, mount: null}

Rotor i: thrust f = b W^2 along its axis, drag torque -spin d W^2 axis (seed 002 Sec. 4.1,
kappa_i sign); spin = +1 when the rotor's angular velocity points along the thrust axis.
Advance ratio (notes VTOL_NOTES.md 3.5, PX4 SIH's Thruster): with J = V_axial / (n D) (UIUC's
convention: n rev/s, D = 2 radius_m, V_axial the air speed into the disc along the thrust axis,
>= 0), thrust b W^2 C_T(J)/C_T(0) and torque d W^2 C_Q(J)/C_Q(0), the ratios
1 + k1 J + k2 J^2 + k3 J^3 and 1 + q1 J + q2 J^2 + q3 J^3, floored at 0 (no windmilling). The
default [0, 0, 0] keeps the static b W^2, d W^2 at every J (seed 002 eq. 3 neglects v^a on the
propellers; right for multirotors, whose discs see little axial inflow); a rotor with
coefficients needs radius_m.
`position_frd_m`/`axis_frd` are at zero hinge angles; a rotor with `mount: H` turns with hinge H
(sitl/components/hinges.py) and must sit on its pivot (the thrust passes through the hinge).
"""
from __future__ import annotations

from dataclasses import dataclass

from sitl.components.registry import MAX_CHANNEL, component
from sitl.components.source import Section


@dataclass(frozen=True)
class RotorModel:
    thrust_coeff_b: float             # b [N s^2]:  f = b W^2
    drag_coeff_d: float               # d [N m s^2]: drag torque d W^2
    rotor_inertia_kg_m2: float        # J_r (eq. 5)
    motor_time_constant_s: float      # first-order ESC/motor lag (eq. 9-10)
    max_speed_rad_s: float
    min_speed_rad_s: float
    idle_speed_rad_s: float
    name: str = "default"
    radius_m: float = 0.0             # propeller radius (slipstream over surfaces); 0: none
    thrust_advance: tuple[float, float, float] = (0.0, 0.0, 0.0)   # C_T(J)/C_T(0) - 1 = k1 J + ..
    torque_advance: tuple[float, float, float] = (0.0, 0.0, 0.0)   # C_Q(J)/C_Q(0) - 1 = q1 J + ..

    @property
    def has_advance(self) -> bool:
        """Thrust or torque depend on the advance ratio (module docstring)."""
        return any(self.thrust_advance) or any(self.torque_advance)


@dataclass(frozen=True)
class Rotor:
    position_frd_m: tuple[float, float, float]     # at zero hinge angles
    axis_frd: tuple[float, float, float]           # unit thrust axis at zero hinge angles
    spin: int                                      # +1: angular velocity along the axis
    channel: int                                   # 0-based output channel (throttle PWM)
    model: RotorModel
    name: str = ""
    mount: str | None = None                       # the hinge that carries it, None: the body


@component("rotor_models")
def parse_rotor_models(top: Section, parsed: dict) -> dict[str, RotorModel]:
    """Named rotor models (lift and pusher propellers may differ)."""
    sec = top.section("rotor_models")
    out = {}
    for name, m in sec.items():
        out[name] = RotorModel(
            thrust_coeff_b=m.num("thrust_coeff_b", positive=True),
            drag_coeff_d=m.num("drag_coeff_d", nonneg=True),
            rotor_inertia_kg_m2=m.num("rotor_inertia_kg_m2", 0.0, nonneg=True),
            motor_time_constant_s=m.num("motor_time_constant_s", positive=True),
            max_speed_rad_s=m.num("max_speed_rad_s", positive=True),
            min_speed_rad_s=m.num("min_speed_rad_s", 0.0, nonneg=True),
            idle_speed_rad_s=m.num("idle_speed_rad_s", 0.0, nonneg=True),
            name=str(name), radius_m=m.num("radius_m", 0.0, nonneg=True),
            thrust_advance=m.vec("thrust_advance", 3, (0.0, 0.0, 0.0)),
            torque_advance=m.vec("torque_advance", 3, (0.0, 0.0, 0.0)))
        if out[name].has_advance and out[name].radius_m <= 0.0:
            raise m.error("thrust_advance", "the advance ratio needs the propeller's radius_m")
        m.done()
    if not out:
        raise sec.error(None, "at least one rotor model is needed")
    return out


@component("rotors")
def parse_rotors(top: Section, parsed: dict) -> tuple[Rotor, ...]:
    """The rotor list; `model` names an entry of rotor_models (may be omitted if there is only
    one), `mount` a hinge (or null)."""
    models: dict[str, RotorModel] = parsed.get("rotor_models") or {}
    hinges = {h.name: h for h in parsed.get("hinges") or ()}
    out = []
    for i, item in enumerate(top.seq("rotors")):
        r = Section(item, f"rotors[{i}]", top.file, top.line_of("rotors"))
        default_model = next(iter(models)) if len(models) == 1 else None
        name = r.text("name", f"rotor{i + 1}")
        model = r.text("model", default_model) if default_model else r.text("model")
        if model not in models:
            raise r.error("model", f"{model!r} is not in rotor_models ({', '.join(models)})")
        spin = r.integer("spin")
        if spin not in (-1, 1):
            raise r.error("spin", "must be +1 or -1")
        mount = r.raw("mount", None)
        pos = r.vec("position_frd_m")
        if mount is not None:
            if mount not in hinges:
                raise r.error("mount", f"{mount!r} is not a hinge ({', '.join(hinges) or 'none'})")
            piv = hinges[mount].pivot_frd_m
            if max(abs(a - b) for a, b in zip(pos, piv)) > 1e-9:
                raise r.error("position_frd_m", f"a rotor on hinge {mount!r} must sit on its "
                              f"pivot {list(piv)} (offset rotors are not modelled)")
        out.append(Rotor(position_frd_m=pos, axis_frd=r.unit3("axis_frd", (0.0, 0.0, -1.0)),
                         spin=spin, channel=r.integer("channel", i, 0, MAX_CHANNEL),
                         model=models[model], name=name, mount=mount))
        r.done()
    names = [r.name for r in out]
    if len(set(names)) != len(names):
        raise top.error("rotors", f"rotor names must be distinct, got {names}")
    chans = [r.channel for r in out]
    if len(set(chans)) != len(chans):
        raise top.error("rotors", f"rotor channels must be distinct, got {chans}")
    return tuple(out)
