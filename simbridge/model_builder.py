"""Build the MuJoCo model (MJCF text) of an airframe, composed from its components.

The MuJoCo world itself is NED: gravity is +z (down), the ground plane is turned over
(quat 0 1 0 0) so its normal points up (-z), and the vehicle body's local axes are FRD. The
free joint's quaternion is therefore q_ned_frd directly, its linear velocity is NED and its
angular velocity is omega_frd (the body rates of OS4 eq. 2).

Each present component kind (simbridge.components.PHYSICS) contributes an `MjcfPart`: elements
placed in named bodies (rotor sites, hinge bodies with their joints, gear spheres), actuators,
and the masses its bodies move. The vehicle's free body (the hub) carries the YAML's total mass
and inertia minus those moving masses (`hub_inertial`), so the assembly has exactly the YAML's
mass properties.

Landing gear (simbridge/components/body.py): one small sphere per `body.gear_points_frd_m`.
Contact is a heavily overdamped soft constraint (solref time constant 4 ms, damping ratio 10) so
the vehicle rests on its gear with ~0.04 mm sink and lands from 1 m (4.4 m/s) with < 0.02 m/s
rebound (a critically damped contact gives back e^-2 = 13.5 % of the impact speed).
"""
from __future__ import annotations

import re

import numpy as np

from sitl.airframe import Airframe
from simbridge.components import PHYSICS, MjcfPart
from simbridge.components.body import CONTACT_SOLIMP, CONTACT_SOLREF, GEAR_FRICTION
from sitl.geometry import G


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def start_height_m(af: Airframe) -> float:
    """NED z of the CoM with the lowest gear sphere touching the ground plane z = 0."""
    pts = af.body.gear_points_frd_m
    if not pts:
        return 0.0
    return -(max(p[2] for p in pts) + af.body.gear_radius_m)


def _skew_sq(p: np.ndarray) -> np.ndarray:
    """|p|^2 I - p p^T: the parallel-axis term of a unit point mass at p."""
    return float(p @ p) * np.eye(3) - np.outer(p, p)


def mjcf_parts(af: Airframe, timestep_s: float) -> dict[str, MjcfPart]:
    return {kind: cls.mjcf(af, timestep_s) for kind, cls in PHYSICS.items() if cls.present(af)}


def hub_inertial(af: Airframe, moving) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, CoM [FRD], inertia about that CoM [3x3, FRD]) of the hub: the YAML's total (CoM at
    the body origin, principal inertia `inertia_kg_m2`) minus the moving bodies `moving`
    ((mass, position, isotropic inertia) each, e.g. servo stages on their pivots)."""
    total_j = np.diag(np.asarray(af.inertia_kg_m2, float))
    if not moving:
        return af.mass_kg, np.zeros(3), total_j
    m_mov = sum(m for m, _, _ in moving)
    m_hub = af.mass_kg - m_mov
    if not m_hub > 0:
        raise ValueError(f"{af.name}: moving masses ({m_mov:g} kg) leave no hub mass out of "
                         f"mass_kg = {af.mass_kg:g}")
    first = sum(m * np.asarray(p, float) for m, p, _ in moving)
    com = -first / m_hub
    j_hub = total_j - sum(m * _skew_sq(np.asarray(p, float)) + i * np.eye(3)
                          for m, p, i in moving)
    j_hub -= m_hub * _skew_sq(com)                   # about the hub's own CoM
    ev = np.linalg.eigvalsh(j_hub)
    if not (ev[0] > 0 and 2 * ev.max() <= ev.sum() * (1 + 1e-9)):
        raise ValueError(f"{af.name}: inertia_kg_m2 {af.inertia_kg_m2} minus the moving parts "
                         f"leaves a non-physical hub inertia (eigenvalues {ev})")
    return m_hub, com, j_hub


def _render(parts: dict[str, MjcfPart], extra=()) -> tuple[str, str, str]:
    """(vehicle children, world children, actuator elements): every part's elements nested by
    body name; `extra` parts (visual-only looks, simbridge.render) add children, nothing else."""
    children: dict[str, list[str]] = {}
    for part in (*parts.values(), *extra):
        for parent, xml in part.children.items():
            children.setdefault(parent, []).extend(xml)

    def fill(xml: str, depth: int) -> str:
        if depth > 16:
            raise ValueError("MJCF bodies nested too deeply")
        return re.sub(r"\{children:([^}]*)\}",
                      lambda mo: "\n".join(fill(c, depth + 1) for c in children.get(mo.group(1),
                                                                                     [])), xml)
    body = "\n".join(fill(x, 0) for x in children.get("vehicle", []))
    world = "\n".join(fill(x, 0) for x in children.get("world", []))
    acts = [a for part in parts.values() for a in part.actuators]
    return body, world, "\n".join(acts)


def build_mjcf(af: Airframe, timestep_s: float = 0.001, gravity: float = G, extra=(),
               scene: str = "") -> str:
    """MJCF for `af`: the hub (free body) and every component's bodies, joints and sites.
    `extra` (MjcfParts of visual-only elements, body "world" for the world body) and `scene`
    (top-level XML: assets, visual) are for renderers; the physics passes neither."""
    parts = mjcf_parts(af, timestep_s)
    moving = [mv for part in parts.values() for mv in part.moving]
    m_hub, com, j = hub_inertial(af, moving)
    if moving:
        full = _f([j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]])
        inertial = f'<inertial pos="{_f(com)}" mass="{m_hub!r}" fullinertia="{full}"/>'
    else:
        inertial = (f'<inertial pos="0 0 0" mass="{af.mass_kg!r}" '
                    f'diaginertia="{_f(af.inertia_kg_m2)}"/>')
    body, world, acts = _render(parts, extra)
    actuators = f"\n  <actuator>\n{acts}\n  </actuator>" if acts else ""
    return f"""<mujoco model="{af.name}">
  <compiler angle="radian"/>
  <option timestep="{timestep_s!r}" integrator="RK4" gravity="0 0 {gravity!r}" cone="elliptic"/>{scene}
  <worldbody>{world}
    <geom name="ground" type="plane" size="0 0 1" quat="0 1 0 0" contype="0" conaffinity="1"
          condim="3" friction="{GEAR_FRICTION}" solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"
          rgba="0.5 0.6 0.5 1"/>
    <body name="vehicle" pos="0 0 {start_height_m(af)!r}">
      <freejoint name="root"/>
      {inertial}
      <site name="imu" pos="0 0 0"/>
{body}
    </body>
  </worldbody>{actuators}
</mujoco>
"""
