"""Effectiveness blocks: the ONE place the autopilot reads an airframe's actuator geometry.

An airframe's actuators become an `EffectivenessLayout`: rotors (each with its own coefficients,
position, axis, spin and output channel) and hinges carrying a rotor (1 or 2 DOF, with their
servos' channels, specs and feedback indices). From it `effectiveness_matrix` stacks one block
of columns per rotor, mapping the virtual inputs v to the body wrench (F_frd, tau_frd) = B v:

  * fixed rotor (one column, v = W^2):      [b a ; b r x a - spin d a]
    (OS4 eq. 4/6, seed 002 Sec. 4.1: thrust, lever torque and drag torque of rotor i);
  * rotor on a 1-DOF hinge (two columns, v = the thrust force in the plane the hinge sweeps,
    on the basis e1 = axis at zero angle, e2 = hinge axis x e1):
        [E ; (r^ - spin k2 I) E],  E = [e1 e2],  angle = atan2(v2, v1), f = |v|;
  * rotor on a 2-DOF hinge (three columns, v = the thrust force in the module base frame, seed
    000 eq. 17-18): [B_i ; (r^ - spin k2 I) B_i], recovered by eq. 16 (`TiltedRotor`).
k2 = d / b is the drag-to-thrust ratio (the drag term, TILT_ALLOC_DRAG, optional for hinges).

The airframe's components (`sitl/components`: rotors, hinges) are read here; nothing else in
autopilot/allocation reads the airframe.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl.airframe import Airframe
from sitl.components import PwmMap, ServoSpec, TorquePwm


@dataclass(frozen=True)
class RotorSpec:
    """One rotor and its model (thrust f = b W^2 along the axis, drag torque d W^2)."""
    name: str
    position_frd_m: tuple[float, float, float]
    axis_frd: tuple[float, float, float]      # thrust axis at zero hinge angle
    spin: int                                 # +1: angular velocity along the thrust axis
    channel: int
    thrust_coeff_b: float
    drag_coeff_d: float
    max_speed_rad_s: float


@dataclass(frozen=True)
class HingeSpec:
    """A 1- or 2-DOF servo hinge carrying rotor `rotor`.

    dof 2: thrust direction base_frd @ (cos a sin b, sin a, cos a cos b) (seed 000 eq. 16),
           servos (alpha, beta); dof 1: direction cos(q) basis[:, 0] + sin(q) basis[:, 1]."""
    name: str
    rotor: int
    dof: int
    basis_frd: np.ndarray                    # 3x3 (dof 2: B_i) or 3x2 (dof 1: [e1 e2])
    servos: tuple[int, ...]                  # servo indices (dof of them), alpha first
    specs: tuple[ServoSpec, ...]
    ideal: bool = False                      # servos follow their command instantly


@dataclass(frozen=True)
class JointSpec:
    """An arm joint's torque motor: not in B (the joints act inside the vehicle); the allocator
    passes the controller's joint torque through, clamped to the stall torque, to `channel`."""
    name: str
    channel: int
    torque_limit_nm: float
    pwm: TorquePwm


@dataclass(frozen=True)
class EffectivenessLayout:
    rotors: tuple[RotorSpec, ...]
    hinges: tuple[HingeSpec, ...]
    servo_channels: tuple[int, ...]          # by servo index
    servo_pwm: tuple[PwmMap, ...] = ()       # by servo index (angle <-> PWM)
    joints: tuple[JointSpec, ...] = ()       # arm joint motors (sitl/components/arm.py)

    @property
    def hinge_of(self) -> dict[int, HingeSpec]:
        return {h.rotor: h for h in self.hinges}


def _cross_matrix(p) -> np.ndarray:
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def rotor_block(r: RotorSpec, hinge: HingeSpec | None, hinge_drag: bool = True) -> np.ndarray:
    """The 6 x k columns of one rotor (k = 1 fixed, 2 or 3 on a hinge); see the module doc."""
    p = np.asarray(r.position_frd_m, float)
    if hinge is None:
        a = np.asarray(r.axis_frd, float)
        b, d = r.thrust_coeff_b, r.drag_coeff_d
        return np.concatenate([b * a, b * np.cross(p, a) - r.spin * d * a]).reshape(6, 1)
    k2 = r.drag_coeff_d / r.thrust_coeff_b if hinge_drag else 0.0
    e = np.asarray(hinge.basis_frd, float)
    return np.vstack([e, (_cross_matrix(p) - r.spin * k2 * np.eye(3)) @ e])


def effectiveness_matrix(layout: EffectivenessLayout, hinge_drag: bool = True) -> np.ndarray:
    """B (6 x m): the rotor blocks side by side, in rotor order."""
    hinges = layout.hinge_of
    return np.hstack([rotor_block(r, hinges.get(i), hinge_drag)
                      for i, r in enumerate(layout.rotors)])


def _hinge_basis(h, axis0: np.ndarray) -> np.ndarray:
    """The virtual-force basis of rotor axis `axis0` (at zero angles) on hinge h.

    2 DOF: v(q) = H R_Y(q_outer) R_X(-q_inner) H^T a0 (sitl/components/hinges.py) with
    H^T a0 = +-e_z for a rotor perpendicular to both axes at zero: basis +-H, so that
    v = basis (cos a sin b, sin a, cos a cos b), alpha = q_inner, beta = q_outer (eq. 16).
    1 DOF: v(q) = Rot(o, q) a0 = cos q a0 + sin q (o x a0) for a0 perpendicular to o."""
    if h.dof == 2:
        hm = np.asarray(h.frame_frd, float)
        c = hm.T @ axis0
        if abs(abs(c[2]) - 1.0) > 1e-9:
            raise ValueError(f"hinge {h.name}: the rotor axis must be perpendicular to both "
                             "hinge axes at zero angles")
        return hm * float(np.sign(c[2]))
    o = np.asarray(h.axes[0].axis_frd, float)
    if abs(float(o @ axis0)) > 1e-9:
        raise ValueError(f"hinge {h.name}: the rotor axis must be perpendicular to the hinge axis")
    return np.column_stack([axis0, np.cross(o, axis0)])


def layout_of(airframe: Airframe) -> EffectivenessLayout:
    """The layout of an airframe's components (sitl/components): rotors with their own model,
    channel and `mount`; hinges of 1 or 2 DOF. Servo indices follow the airframe's servo order
    (every hinge axis in ascending channel, the "servos" feedback order)."""
    servo_refs = airframe.servos
    index = {(ref.hinge, ref.index): j for j, ref in enumerate(servo_refs)}
    hinge_no = {h.name: k for k, h in enumerate(airframe.hinges)}
    rotors, hinges = [], []
    for i, r in enumerate(airframe.rotors):
        m = r.model
        rotors.append(RotorSpec(r.name or f"rotor{i + 1}", tuple(r.position_frd_m),
                                tuple(r.axis_frd), int(r.spin), int(r.channel), m.thrust_coeff_b,
                                m.drag_coeff_d, m.max_speed_rad_s))
        if r.mount is None:
            continue
        k = hinge_no[r.mount]
        h = airframe.hinges[k]
        basis = _hinge_basis(h, np.asarray(r.axis_frd, float))
        if h.dof == 2:      # (alpha = inner, beta = outer), as eq. 16 names them
            servos, axes = (index[(k, 1)], index[(k, 0)]), (h.axes[1], h.axes[0])
        else:
            servos, axes = (index[(k, 0)],), (h.axes[0],)
        hinges.append(HingeSpec(h.name, i, h.dof, basis, servos,
                                tuple(a.servo for a in axes), bool(h.ideal)))
    arm = airframe.component("arm")
    joints = () if arm is None else tuple(
        JointSpec(k.name, k.joint.channel, k.joint.torque_limit_nm, k.joint.pwm)
        for k in arm.links)
    return EffectivenessLayout(tuple(rotors), tuple(hinges),
                               tuple(ref.axis.channel for ref in servo_refs),
                               tuple(ref.axis.pwm for ref in servo_refs), joints)
