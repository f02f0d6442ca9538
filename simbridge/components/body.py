"""The body (sitl/components/body.py) in the physics: landing-gear contact spheres and
quadratic drag F_frd = -c .* v_air |v_air| at the CoM (seed 002: F0(va) = -c0 va|va|,
simbridge.aero.drag.body_drag), v_air = the air-relative body velocity (FRD): the component
gives its coefficients (`drag_coeff_n_s2_m2`), the step loop applies the summed quadratic drag
of all components inline (it runs every substep)."""
from __future__ import annotations

from simbridge.components.base import MjcfPart, PhysicsComponent, physics

CONTACT_SOLREF = "0.004 10"      # time constant [s], damping ratio (overdamped: no rebound)
CONTACT_SOLIMP = "0.99 0.999 0.001"
GEAR_FRICTION = "0.8 0.005 0.0001"


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


@physics("body")
class BodyPhysics(PhysicsComponent):
    has_substep = False             # its drag is a quadratic-drag term the step loop applies
    @staticmethod
    def mjcf(af, timestep_s: float) -> MjcfPart:
        part = MjcfPart()
        r = af.body.gear_radius_m
        for i, p in enumerate(af.body.gear_points_frd_m):
            part.add("vehicle", f'<geom name="gear{i}" type="sphere" size="{r!r}" pos="{_f(p)}" '
                                f'contype="1" conaffinity="0" condim="3" '
                                f'friction="{GEAR_FRICTION}" solref="{CONTACT_SOLREF}" '
                                f'solimp="{CONTACT_SOLIMP}"/>')
        return part

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        self.c = af.body.drag_coeff_n_s2_m2

    def drag_coeff_n_s2_m2(self) -> tuple[float, float, float]:
        return self.c
