"""The arm's look: the physics' own link bodies (simbridge/components/arm.py: a hinge joint per
link about FRD -y, box geoms) are already in the render model; this look only poses them. Pose:
every arm joint at its logged (measured) angle, `PoseSample.kind_fields["joint_angle_rad"]` (the
flight log's `joint_angle`, version 3; the live viewer's JSON "joints" angles). A source without
the angles (a version-2 log) leaves the arm at rest (0: hanging straight down)."""
from __future__ import annotations

import math

import mujoco

from simbridge.components.arm import body_name
from simbridge.render.looks.base import Look, look

JOINT_ANGLE = "joint_angle_rad"     # PoseSample.kind_fields key


@look("arm")
class ArmLook(Look):
    log_fields = ("joint_angle",)

    @staticmethod
    def present(af) -> bool:
        return af.component("arm") is not None

    def __init__(self, af, model):
        self.qadr = []
        for link in af.component("arm").links:
            name = body_name(link)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if jid < 0:
                raise ValueError(f"render model has no arm joint {name}")
            self.qadr.append(int(model.jnt_qposadr[jid]))

    def pose(self, model, data, s) -> None:
        ang = s.kind_fields.get(JOINT_ANGLE, ())
        qpos = data.qpos
        for j, adr in enumerate(self.qadr):
            a = float(ang[j]) if j < len(ang) else 0.0
            qpos[adr] = a if math.isfinite(a) else 0.0
