"""Test helper: a MuJoCo model of the hexarm built from ArmModelParams (base free joint, two hinges
about the base's lateral axis, box-shaped links with the parameters' inertias).

The world is NED (gravity +z) and the base frame FRD, as in simbridge. The hinge axis is
(0, -1, 0) in FRD so a positive joint angle is the seed's r (a turn about y_FLU, notes 1.1).
The base's inertial frame sits at its body origin, so the free joint's position is the base CoM.
MuJoCo's free-joint qvel is (origin velocity in world axes, angular velocity in body axes)."""
from __future__ import annotations

import mujoco
import numpy as np

from autopilot.control.hexarm.model import ArmModelParams


def _v(a):
    return " ".join(f"{float(x):.17g}" for x in a)


def build_mjcf(p: ArmModelParams, gravity: float = 9.80665, timestep: float = 1e-3) -> str:
    s = np.asarray(p.shoulder_frd, float)
    return f"""
<mujoco model="hexarm_test">
  <compiler inertiafromgeom="false" angle="radian"/>
  <option timestep="{timestep}" gravity="0 0 {gravity}" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <worldbody>
    <body name="base" pos="0 0 0">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{p.m0}" diaginertia="{_v(p.J0)}"/>
      <geom type="box" size="0.1 0.1 0.02" contype="0" conaffinity="0"/>
      <body name="link1" pos="{_v(s)}">
        <joint name="r1" type="hinge" axis="0 -1 0" pos="0 0 0"/>
        <inertial pos="0 0 {p.l1 / 2}" mass="{p.m1}" diaginertia="{_v(p.J1)}"/>
        <geom type="box" size="0.025 0.025 {p.l1 / 2}" pos="0 0 {p.l1 / 2}" contype="0" conaffinity="0"/>
        <body name="link2" pos="0 0 {p.l1}">
          <joint name="r2" type="hinge" axis="0 -1 0" pos="0 0 0"/>
          <inertial pos="0 0 {p.l2 / 2}" mass="{p.m2}" diaginertia="{_v(p.J2)}"/>
          <geom type="box" size="0.025 0.025 {p.l2 / 2}" pos="0 0 {p.l2 / 2}" contype="0" conaffinity="0"/>
          <site name="tip" pos="0 0 {p.l2}"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>"""


def build_model(p: ArmModelParams, **kw):
    m = mujoco.MjModel.from_xml_string(build_mjcf(p, **kw))
    return m, mujoco.MjData(m)


def full_mass_matrix(m, d) -> np.ndarray:
    M = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):                 # older bindings: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(m, M, d.qM)
    else:                                # 4.x: mj_fullM(m, d, dst)
        mujoco.mj_fullM(m, d, M)
    return M


def quat_to_R(q) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, np.asarray(q, float))
    return R.reshape(3, 3)


def R_to_quat(R) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(R, float).reshape(9))
    return q


def set_state(m, d, R, x0, v0_world, omega, r, rdot):
    """Base CoM pose/velocity (world NED), base angular velocity (FRD), joints."""
    d.qpos[0:3] = x0
    d.qpos[3:7] = R_to_quat(R)
    d.qpos[7:9] = r
    d.qvel[0:3] = v0_world
    d.qvel[3:6] = omega
    d.qvel[6:8] = rdot
    mujoco.mj_forward(m, d)


def get_state(m, d):
    R = quat_to_R(d.qpos[3:7])
    return (R, d.qpos[0:3].copy(), d.qvel[0:3].copy(), d.qvel[3:6].copy(),
            d.qpos[7:9].copy(), d.qvel[6:8].copy())


def apply_inputs(m, d, u: float, tau, tau_r):
    """Lift u along -z_FRD and torque tau (FRD) on the base at its CoM, joint torques tau_r."""
    R = quat_to_R(d.qpos[3:7])
    d.xfrc_applied[:] = 0.0
    bid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "base")
    d.xfrc_applied[bid, 0:3] = R @ np.array([0.0, 0.0, -u])
    d.xfrc_applied[bid, 3:6] = R @ np.asarray(tau, float)
    d.qfrc_applied[:] = 0.0
    d.qfrc_applied[6:8] = tau_r
