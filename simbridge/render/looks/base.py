"""What a look is: a component kind's visual-only share of the render model and its pose hook.

One class per component kind (the kinds of sitl/components, simbridge/components), registered
with `@look(kind)` in `LOOKS`:

    present(af) -> bool          the kind is on this airframe
    mjcf(af) -> MjcfPart         visual elements placed in the physics model's named bodies
                                 ("vehicle", hinge stage bodies, ..., "world"): geoms with no
                                 contact and no mass, bodies carrying display-only joints (with a
                                 token inertial); never anything the physics has to know
    __init__(af, model)          bind to the compiled render model (joint addresses, geom ids)
    pose(model, data, s)         put its joints (qpos) and colours for one `PoseSample`
    log_fields                   the .flight fields its pose reads (a log without them: at rest)

The scene (scene.py) poses the free body from the sample, then calls every look's `pose`: a new
kind (an arm, control surfaces) is one module here reading its fields of the sample, no branch
elsewhere. A kind whose physics has joints but no look renders with those joints at rest.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Sequence

from simbridge.components.base import MjcfPart
from sitl.components.registry import kind_class, registrar

# visual geoms: no contact, no mass (their bodies carry explicit inertials), group 1
VISUAL = 'contype="0" conaffinity="0" group="1" density="0"'
VEHICLE_RGBA = (1.0, 0.45, 0.05, 1.0)      # the hub: the vehicle's colour (tests look for it)
TOKEN_INERTIAL = '<inertial pos="0 0 0" mass="1e-6" diaginertia="1e-12 1e-12 1e-12"/>'


@dataclass
class PoseSample:
    """One instant of the vehicle, whatever the source (a log record, the live physics state).
    Fields a source does not have are empty; looks must accept that."""
    time_s: float
    pos_ned_m: Sequence[float]
    q_ned_frd: Sequence[float]
    servo_angle_rad: Sequence[float] = ()          # measured, servo order (sitl servo_axes)
    rotor_speed_rad_s: Sequence[float] = ()        # measured (or commanded), rotor order
    kind_fields: dict = field(default_factory=dict)   # more named fields (new kinds' own)


class Look:
    kind: ClassVar[str] = ""
    log_fields: ClassVar[tuple[str, ...]] = ()    # .flight fields its pose needs (older logs
                                                  # without them: drawn at rest, video.py says so)

    @staticmethod
    def present(af) -> bool:
        return True

    @staticmethod
    def mjcf(af) -> MjcfPart:
        return MjcfPart()

    def __init__(self, af, model):
        pass

    def pose(self, model, data, s: PoseSample) -> None:
        pass


LOOKS: dict[str, type[Look]] = {}


look = registrar(LOOKS, "look for", kind_class)
"""`@look(kind)`: register the look of component kind `kind`."""


def f3(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def rgba(c) -> str:
    return " ".join(f"{float(x):g}" for x in c)
