"""The body's look: the hub (an ellipsoid in the vehicle's colour, sized from the arm length),
a red nose on +x (FRD forward) for the heading, and legs down to the landing-gear spheres."""
from __future__ import annotations

import numpy as np

from simbridge.components.base import MjcfPart
from simbridge.render.looks.base import VEHICLE_RGBA, VISUAL, Look, f3, look, rgba


@look("body")
class BodyLook(Look):
    @staticmethod
    def mjcf(af) -> MjcfPart:
        part = MjcfPart()
        s = max(af.arm_length_m, 0.05)
        part.add("vehicle", f'<geom name="look_hub" type="ellipsoid" size="{f3((0.32 * s, 0.26 * s, 0.12 * s))}" '
                            f'rgba="{rgba(VEHICLE_RGBA)}" {VISUAL}/>')
        part.add("vehicle", f'<geom name="look_nose" type="sphere" size="{0.07 * s!r}" '
                            f'pos="{f3((0.34 * s, 0.0, 0.0))}" rgba="0.85 0.05 0.05 1" {VISUAL}/>')
        for i, p in enumerate(af.body.gear_points_frd_m):
            p = np.asarray(p, float)
            top = np.array([0.5 * p[0], 0.5 * p[1], 0.0])
            part.add("vehicle", f'<geom name="look_leg{i}" type="capsule" size="{0.012 * s + 0.002!r}" '
                                f'fromto="{f3(top)} {f3(p)}" rgba="0.15 0.15 0.15 1" {VISUAL}/>')
        return part
