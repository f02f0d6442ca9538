"""The hinges' look: an arm from the hub to each pivot, on the outer stage an axle along the
outer axis, on the inner stage a module frame along the inner axis and a motor pod along the
carried rotor's axis. Pose: every hinge joint at its logged (measured) servo angle.

The render model always has the hinge joints: an `ideal` hinge (no bodies in the physics) is
drawn as if it were not ideal (scene.render_airframe), so its module still visibly turns."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from sitl.components import servo_axes
from simbridge.components.base import MjcfPart
from simbridge.components.hinges import body_name
from simbridge.render.looks.base import VISUAL, Look, f3, look


@look("hinges")
class HingeLook(Look):
    @staticmethod
    def present(af) -> bool:
        return bool(af.hinges)

    @staticmethod
    def mjcf(af) -> MjcfPart:
        part = MjcfPart()
        s = max(af.arm_length_m, 0.05)
        r = 0.025 * s + 0.002
        for h in af.hinges:
            piv = np.asarray(h.pivot_frd_m, float)
            part.add("vehicle", f'<geom name="look_{h.name}_arm" type="capsule" size="{r!r}" '
                                f'fromto="0 0 0 {f3(0.82 * piv)}" rgba="0.2 0.2 0.22 1" {VISUAL}/>')
            outer = np.asarray(h.axes[0].axis_frd, float) * 0.22 * s
            part.add(body_name(h, 0), f'<geom name="look_{h.name}_axle" type="capsule" '
                                      f'size="{0.6 * r!r}" fromto="{f3(-outer)} {f3(outer)}" '
                                      f'rgba="0.55 0.55 0.6 1" {VISUAL}/>')
            inner = np.asarray(h.axes[-1].axis_frd, float) * 0.16 * s
            rotor_axis = None
            for rt in af.rotors:
                if rt.mount == h.name:
                    rotor_axis = np.asarray(rt.axis_frd, float)
                    break
            last = body_name(h, h.dof - 1)
            part.add(last, f'<geom name="look_{h.name}_frame" type="capsule" size="{0.8 * r!r}" '
                           f'fromto="{f3(-inner)} {f3(inner)}" rgba="0.1 0.35 0.85 1" {VISUAL}/>')
            if rotor_axis is not None:
                pod = -rotor_axis * 0.18 * s
                part.add(last, f'<geom name="look_{h.name}_pod" type="capsule" size="{1.2 * r!r}" '
                               f'fromto="{f3(pod)} 0 0 0" rgba="0.1 0.35 0.85 1" {VISUAL}/>')
        return part

    def __init__(self, af, model):
        self.qadr = []
        for ref in servo_axes(af.hinges):
            name = body_name(af.hinges[ref.hinge], ref.index)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"render model has no hinge joint {name}")
            self.qadr.append(int(model.jnt_qposadr[jid]))

    def pose(self, model, data, s) -> None:
        ang = s.servo_angle_rad
        qpos = data.qpos
        for j, adr in enumerate(self.qadr):
            a = float(ang[j]) if j < len(ang) else 0.0
            qpos[adr] = a if math.isfinite(a) else 0.0
