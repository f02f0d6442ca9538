"""What a physics component is: its share of the MuJoCo model and of every substep.

One class per airframe component kind (sitl/components), registered with `@physics(kind)`:

    mjcf(af, timestep_s) -> MjcfPart     (static) bodies, joints, sites, actuators, the masses
                                         its bodies move (subtracted from the hub), gear geoms
    __init__(af, model, data, timestep_s, parts)  bind to the compiled model; `parts` holds the
                                         components built before it (registration order)
    reset()                              back to rest
    place(data, given)                   Simulator.set_state: take the keywords it owns
    begin_frame(frame)                   once per frame: commands from the PWM (FrameInput)
    frame_plan() -> rows | None          after begin_frame: the state-independent part of its
                                         wrench for each substep of this frame, rows of
                                         [F(3), T(3), H(3)] (FRD; H = angular momentum it carries,
                                         the loop applies -omega x H), e.g. fixed rotors
    substep(k, qp, qv, qa, p, q, r, rot, air) -> (fx, fy, fz, tx, ty, tz), or None when the
                                         class sets has_wrench = False (state only, e.g. joints)
                                         once per substep: its wrench on the body (FRD, at the
                                         CoM), given qpos/qvel/qacc as lists, the body rates at
                                         mid-substep, R (FRD -> NED, 9 floats row major) and the
                                         air-relative velocity in body axes (u, v, w) = R^T (v - wind)
    drag_coeff_n_s2_m2() -> (cx, cy, cz) quadratic body-axis drag at the CoM, F = -c v|v| with
                                         the air-relative body velocity; the loop applies the sum
    measured(qp) -> dict                 its JSON state keys ("rpm", "servos", "joints", ...); noise
                                         from `self.normals` (the run's seeded NormalStream)
    power_w() -> float                   electrical load for the battery model
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

from sitl.components.registry import kind_class, registrar


@dataclass
class MjcfPart:
    """A component's share of the MJCF: `children[parent_body]` are XML elements placed in that
    body (parent "vehicle" = the free body); a body element may hold `{children:NAME}`, filled
    with NAME's children. `moving` = (mass, position FRD, isotropic inertia) of every moving
    body, which the hub gives up so the assembly keeps the YAML's mass and inertia."""
    children: dict[str, list[str]] = field(default_factory=dict)
    actuators: list[str] = field(default_factory=list)
    moving: list[tuple[float, tuple[float, float, float], float]] = field(default_factory=list)

    def add(self, parent: str, xml: str) -> None:
        self.children.setdefault(parent, []).append(xml)


@dataclass
class FrameInput:
    """One frame's inputs, filled by the Simulator before `begin_frame`."""
    pwm_us: Any = ()
    n: int = 1                       # substeps
    dt: float = 0.001                # substep [s]
    frame_dt: float = 0.001
    qpos: list = field(default_factory=list)        # at the frame start
    wind_ned: tuple = (0.0, 0.0, 0.0)
    motor_off: frozenset | None = None              # 1-based rotor instances switched off
    home_alt_m: float = 0.0                         # altitude AMSL of NED z = 0 (air density)
    normals: Any = None                             # the run's one seeded N(0,1) stream


class PhysicsComponent:
    kind: ClassVar[str] = ""
    has_substep: bool = True         # substep is called at all
    has_plan: bool = False           # frame_plan returns rows
    has_wrench: bool = True          # substep returns a wrench (False: it returns None)
    normals = None                   # the run's NormalStream (set by the Simulator): sensor noise

    @staticmethod
    def present(af) -> bool:
        return True

    @staticmethod
    def mjcf(af, timestep_s: float) -> MjcfPart:
        return MjcfPart()

    def reset(self) -> None:
        pass

    def place(self, data, given: dict) -> None:
        pass

    def begin_frame(self, frame: FrameInput) -> None:
        pass

    def frame_plan(self):
        return None

    def substep(self, k, qp, qv, qa, p, q, r, rot, air):
        return None

    def drag_coeff_n_s2_m2(self) -> tuple[float, float, float]:
        return (0.0, 0.0, 0.0)

    def measured(self, qp: list) -> dict:
        return {}

    def power_w(self) -> float:
        return 0.0


PHYSICS: dict[str, type[PhysicsComponent]] = {}


physics = registrar(PHYSICS, "physics for", kind_class)
"""`@physics(kind)`: register the simbridge side of component kind `kind` (parse order = build
order)."""
