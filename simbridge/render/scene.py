"""The render model of an airframe and how it is posed.

The model is the physics' own MJCF (simbridge.model_builder.build_mjcf, composed from the
airframe's components) plus every present kind's look (simbridge.render.looks) and a scene
(checkered ground, sky, light). It is never stepped: `Poser.pose` writes the free joint from a
`PoseSample`, lets each look pose its joints, then runs MuJoCo's kinematics only.

World NED (z down): the sky gradient and the light are given in those axes; cameras are set as
look-at frames with "up" = -z (camera.py), never MuJoCo's z-up free camera."""
from __future__ import annotations

import dataclasses
import math

import mujoco

from simbridge.model_builder import build_mjcf
from simbridge.render.looks import LOOKS, PoseSample
from simbridge.components import PHYSICS

GROUND_SQUARE_M = 1.0


def scene_xml(width: int, height: int) -> str:
    return f"""
  <visual>
    <global offwidth="{max(int(width), 64)}" offheight="{max(int(height), 64)}" fovy="40"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.55 0.55 0.55" specular="0.1 0.1 0.1"/>
    <quality shadowsize="2048" offsamples="2"/>
    <map znear="0.01" zfar="500"/>
  </visual>
  <asset>
    <texture name="look_sky" type="skybox" builtin="gradient" rgb1="0.85 0.88 0.9" rgb2="0.35 0.55 0.85"
             width="256" height="256"/>
    <texture name="look_grid" type="2d" builtin="checker" rgb1="0.42 0.52 0.40" rgb2="0.36 0.46 0.34"
             mark="edge" markrgb="0.55 0.62 0.52" width="256" height="256"/>
    <material name="look_grid" texture="look_grid" texrepeat="{1.0 / (2 * GROUND_SQUARE_M)!r} {1.0 / (2 * GROUND_SQUARE_M)!r}"
              texuniform="true" reflectance="0.05"/>
  </asset>"""


def render_airframe(af):
    """`af` with every hinge drawn with bodies (an ideal hinge has none in the physics)."""
    if not any(h.ideal for h in af.hinges):
        return af
    return dataclasses.replace(af, hinges=tuple(dataclasses.replace(h, ideal=False)
                                                for h in af.hinges))


def build_render_model(af, width: int = 640, height: int = 480) -> mujoco.MjModel:
    af = render_airframe(af)
    from simbridge.components.base import MjcfPart
    sky = MjcfPart()
    sky.add("world", '<light name="look_sun" directional="true" pos="0 0 -20" dir="0.3 0.2 1" '
                     'diffuse="0.6 0.6 0.6" castshadow="true"/>')
    looks = [cls.mjcf(af) for cls in LOOKS.values() if cls.present(af)]
    xml = build_mjcf(af, 0.001, extra=[sky, *looks], scene=scene_xml(width, height))
    model = mujoco.MjModel.from_xml_string(xml)
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "ground")
    model.geom_matid[g] = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_MATERIAL, "look_grid")
    model.geom_rgba[g] = (1, 1, 1, 1)
    return model


class Poser:
    """Poses one MjData of the render model from PoseSamples (one Poser per MjData: the looks
    keep per-instance state such as the blades' spin angle)."""

    def __init__(self, af, model: mujoco.MjModel):
        af = render_airframe(af)
        self.af, self.model = af, model
        self.data = mujoco.MjData(model)
        self.looks = [cls(af, model) for cls in LOOKS.values() if cls.present(af)]
        self.unposed = sorted(k for k, cls in PHYSICS.items()
                              if k not in LOOKS and cls.present(af))
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "root")
        self._root = int(model.jnt_qposadr[jid])

    def missing_fields(self, log_fields) -> dict[str, list[str]]:
        """Per present kind, the .flight fields its look poses from that a log lacks."""
        have = set(log_fields)
        out = {lk.kind: [f for f in lk.log_fields if f not in have] for lk in self.looks}
        return {k: v for k, v in out.items() if v}

    def pose(self, s: PoseSample) -> mujoco.MjData:
        m, d = self.model, self.data
        a = self._root
        d.qpos[a:a + 3] = s.pos_ned_m
        q = [float(x) for x in s.q_ned_frd]
        n = math.sqrt(sum(x * x for x in q))
        d.qpos[a + 3:a + 7] = [x / n for x in q] if n > 0 and math.isfinite(n) else (1, 0, 0, 0)
        for lk in self.looks:
            lk.pose(m, d, s)
        d.time = s.time_s
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        return d
