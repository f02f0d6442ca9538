"""The model-for-control parameters of an airframe's arm (sitl/components/arm.py -> seed 001's
ArmModelParams): one reading of the same YAML simbridge builds its bodies from.

mass_kg is the whole vehicle and inertia_kg_m2 the base's (sitl/components/arm.py), so
m0 = mass_kg - sum m_k, J0 = inertia_kg_m2; each link's l, m and box inertia as the physics has
them (principal, about the link CoM, link axes x, y across it, z along it).
"""
from __future__ import annotations

from autopilot.control.hexarm.model import ArmModelParams


def arm_model_params(af) -> ArmModelParams:
    """ArmModelParams of `af` (an Airframe with a 2-link `arm` section)."""
    arm = af.component("arm")
    if arm is None:
        raise ValueError(f"airframe {af.name} has no arm")
    if arm.n != 2:
        raise ValueError(f"airframe {af.name}: the hexarm model has 2 links, the arm has {arm.n}")
    l1, l2 = arm.links
    m0 = af.mass_kg - arm.mass_kg
    if not m0 > 0:
        raise ValueError(f"airframe {af.name}: the links ({arm.mass_kg:g} kg) leave no base mass "
                         f"out of mass_kg = {af.mass_kg:g}")
    return ArmModelParams(m0=m0, J0=tuple(af.inertia_kg_m2), shoulder_frd=arm.shoulder_frd_m,
                          m1=l1.mass_kg, m2=l2.mass_kg, l1=l1.length_m, l2=l2.length_m,
                          J1=l1.inertia_kg_m2, J2=l2.inertia_kg_m2)
