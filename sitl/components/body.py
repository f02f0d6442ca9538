"""The rigid body's own parts: quadratic drag and landing-gear contact points.

    body:
      drag_coeff_n_s2_m2: [cx, cy, cz]     # F = -c .* v_air |v_air| per body axis (seed 002)
      gear_points_frd_m: [[x, y, z], ...]  # contact spheres (FRD, from the CoM)
      gear_radius_m: 0.01
"""
from __future__ import annotations

from dataclasses import dataclass

from sitl.components.registry import component
from sitl.components.source import Section


@dataclass(frozen=True)
class BodyModel:
    drag_coeff_n_s2_m2: tuple[float, float, float]
    gear_points_frd_m: tuple[tuple[float, float, float], ...]
    gear_radius_m: float


@component("body")
def parse_body(top: Section, parsed: dict) -> BodyModel:
    b = top.section("body")
    pts = []
    for i, p in enumerate(b.seq("gear_points_frd_m")):
        holder = Section({"p": p}, f"body.gear_points_frd_m[{i}]", b.file,
                         b.line_of("gear_points_frd_m"))
        pts.append(holder.vec("p"))
    out = BodyModel(drag_coeff_n_s2_m2=b.vec("drag_coeff_n_s2_m2", 3, (0.0, 0.0, 0.0)),
                    gear_points_frd_m=tuple(pts),
                    gear_radius_m=b.num("gear_radius_m", 0.01, positive=True))
    b.done()
    return out
