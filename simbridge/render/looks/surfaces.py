"""The lifting surfaces' look (sitl/components/surfaces.py; the physics has no bodies for them,
its panels are force elements only): per panel a thin plate in the panel's section frame (chord
axis c turned by the incidence, span s = n x c, normal n), its aerodynamic centre at the quarter
chord; a panel with a control surface has its trailing-edge flap (chord fraction E) on a
display-only hinge joint along the span at the hinge line, 1 - E of the chord behind the leading
edge. Pose: every flap at its logged (measured) deflection, `PoseSample.kind_fields
["surface_angle_rad"]` (the flight log's `surface_angle`, version 4, one per control surface in
ascending output channel, sitl.components.surfaces.control_surfaces; the live viewer's JSON
"surfaces"). A positive deflection turns the flap's trailing edge toward +n (down on a wing), a
rotation by +delta about s. A source without the angles (a version 1-3 log) draws them at 0."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from sitl.components.surfaces import control_surfaces
from simbridge.components.base import MjcfPart
from simbridge.render.looks.base import TOKEN_INERTIAL, VISUAL, Look, f3, look

SURFACE_ANGLE = "surface_angle_rad"     # PoseSample.kind_fields key
PANEL_RGBA = "0.85 0.86 0.9 1"
FLAP_RGBA = "0.95 0.75 0.1 1"


def joint_name(s) -> str:
    return f"look_flap_{s.name}"


def section_frame(s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(c, s, n) of a panel, chord and normal turned about the span by its incidence."""
    c = np.asarray(s.chord_axis_frd, float)
    n = np.asarray(s.normal_frd, float)
    sp = np.cross(n, c)
    ci, si = math.cos(s.incidence_rad), math.sin(s.incidence_rad)
    return c * ci - n * si, sp, n * ci + c * si


@look("surfaces")
class SurfaceLook(Look):
    log_fields = ("surface_angle",)

    @staticmethod
    def present(af) -> bool:
        return bool(af.component("surfaces"))

    @staticmethod
    def mjcf(af) -> MjcfPart:
        part = MjcfPart()
        for s in af.component("surfaces"):
            c, sp, _ = section_frame(s)
            axes = f'xyaxes="{f3(c)} {f3(sp)}"'
            r = np.asarray(s.position_frd_m, float)
            e = s.control.chord_fraction if s.control is not None else 0.0
            lead = r + 0.25 * s.chord_m * c
            fixed = (1.0 - e) * s.chord_m
            th = max(0.004, 0.03 * s.chord_m)        # half thickness
            part.add("vehicle", f'<geom name="look_panel_{s.name}" type="box" '
                                f'size="{0.5 * fixed!r} {0.5 * s.span_m!r} {th!r}" '
                                f'pos="{f3(lead - 0.5 * fixed * c)}" {axes} '
                                f'rgba="{PANEL_RGBA}" {VISUAL}/>')
            if s.control is None:
                continue
            flap = e * s.chord_m
            part.add("vehicle",
                     f'<body name="{joint_name(s)}" pos="{f3(lead - fixed * c)}" {axes}>\n'
                     f'  <joint name="{joint_name(s)}" type="hinge" axis="0 1 0"/>\n'
                     f'  {TOKEN_INERTIAL}\n'
                     f'  <geom name="look_flapgeom_{s.name}" type="box" '
                     f'size="{0.5 * flap!r} {0.5 * s.span_m!r} {0.8 * th!r}" '
                     f'pos="{-0.5 * flap!r} 0 0" rgba="{FLAP_RGBA}" {VISUAL}/>\n</body>')
        return part

    def __init__(self, af, model):
        self.qadr = []
        for s in control_surfaces(af.component("surfaces")):
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name(s))
            if jid < 0:
                raise ValueError(f"render model has no control-surface joint {joint_name(s)}")
            self.qadr.append(int(model.jnt_qposadr[jid]))

    def pose(self, model, data, s) -> None:
        ang = s.kind_fields.get(SURFACE_ANGLE, ())
        qpos = data.qpos
        for j, adr in enumerate(self.qadr):
            a = float(ang[j]) if j < len(ang) else 0.0
            qpos[adr] = a if math.isfinite(a) else 0.0
