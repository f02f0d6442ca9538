"""2-DOF tilting rotor modules (BioTetra, seed 000): the seed's geometry and the module view of
an airframe's hinges used by the autopilot's tilt allocator.

The airframe YAML describes each module as one 2-DOF hinge carrying one rotor
(sitl/components/hinges.py, sitl/params/airframes/biotetra.yaml); `tilt_modules_of(af)` presents
those hinges as the module set of eq. 16-24 (base rotations B_i = the hinge frames, positions
p_i = the pivots). The seed's own formulas stay here, for the tests that check the YAML's
numbers against them.

Frames. The seed's body frame is z-up (x forward, y left, z up: Fig. 4). We use FRD, converted
with C = diag(1, -1, -1):

  * Module positions, eq. (1): p_i = l * column i of P, in FRD p_i = C p_i.
  * Module base orientation, eq. (2)/(9): R_i = R_Z((i-1) pi/2) R_Y((-1)^(i-1) gamma) in the
    seed's frame, with cos(gamma) = sqrt(6)/3, sin(gamma) = sqrt(3)/3. Eq. (9) prints the factors
    with "^-1" (a passive-rotation reading); multiplying eq. (2)'s columns out shows the active
    product above is what the printed O matrix is (o_1 = R_Y(beta_1 + gamma) R_X(alpha_1) e_z).
  * Tilt, eq. (16): in the module base frame the thrust vector is
        u_i = (P^a, P^b, P^c) = f_i (cos a sin b, sin a, cos a cos b)
    i.e. direction g(a, b) = R_Y(b) R_X(-a) e_z: b (beta) turns about the base Y axis (outer
    servo), a (alpha) about the beta-turned X axis (inner servo). Eq. (2) writes -sin(alpha) in
    that row, eq. (16) +sin(alpha): we follow eq. (16), so alpha here is eq. (2)'s -alpha.
  * In FRD the thrust direction is d_i = B_i g(a, b) with B_i = C R_i, a proper rotation (C is
    the half turn about x). The physical hinge axes in FRD, for right-handed joint angles equal
    to (a, b), are `beta_axis_frd(i)` = B_i e_y and `alpha_axis_frd(i, b)` = -B_i R_Y(b) e_x
    (alpha's sign follows eq. 16; checked in tests/unit/test_tilt_geometry.py by finite
    differences).

At a = b = 0 each thrust axis is perpendicular to its arm (d_i . p_i = 0): the arm lies in the
rotor disk plane, as on a conventional multirotor, and the four axes are tilted by gamma from
the vertical (net thrust 4 f cos(gamma) up).

Recovery (eq. 16, with the printed "arcsin(P_i^a, f_i)" read as the typo it is):
    f = |u|, a = asin(P^b / f), b = atan2(P^a, P^c).

Servo PWM (the YAML's default `pwm` map): pwm = 1500 + PWM_PER_RAD * wrap(angle),
PWM_PER_RAD = 500 / pi (1000..2000 <-> -pi..pi). A continuous-rotation servo (no range) moves to
the equivalent of the commanded angle nearest its current one; a ranged servo clamps to its range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl.components import ServoSpec
from sitl.geometry import rot_y, rot_z, wrap_pi

COS_GAMMA = math.sqrt(6.0) / 3.0
SIN_GAMMA = math.sqrt(3.0) / 3.0
GAMMA_RAD = math.atan2(SIN_GAMMA, COS_GAMMA)      # 35.26 deg
C_FLU_TO_FRD = np.diag([1.0, -1.0, -1.0])
PWM_CENTER_US = 1500.0
PWM_PER_RAD = 500.0 / math.pi



def seed_positions_zup(l: float) -> np.ndarray:
    """Eq. (1): P = l [p_1 p_2 p_3 p_4] in the seed's z-up body frame (3 x 4)."""
    a, b = math.sqrt(6.0) / 3.0, math.sqrt(3.0) / 3.0
    return l * np.array([[a, 0.0, -a, 0.0], [0.0, a, 0.0, -a], [-b, b, -b, b]])


def seed_base_rotation_zup(i: int) -> np.ndarray:
    """Eq. (2)/(9) at zero tilt, module i = 0..3: R_Z(i pi/2) R_Y((-1)^i gamma)."""
    return rot_z(i * math.pi / 2.0) @ rot_y((-1.0) ** i * GAMMA_RAD)


def tilt_direction(alpha: float, beta: float) -> np.ndarray:
    """Eq. (16) direction in the module base frame: (cos a sin b, sin a, cos a cos b)."""
    ca = math.cos(alpha)
    return np.array([ca * math.sin(beta), math.sin(alpha), ca * math.cos(beta)])


def recover_tilt(u: np.ndarray, eps: float = 1e-12) -> tuple[float, float, float]:
    """Eq. (16) inverted: (f, alpha, beta) of one module's base-frame force; alpha in [-pi/2, pi/2].

    The other solution of the same direction is (pi - alpha, beta + pi); `TiltAllocator` picks
    between them (and unwraps) for continuity. f = 0 returns alpha = beta = 0."""
    pa, pb, pc = float(u[0]), float(u[1]), float(u[2])
    f = math.sqrt(pa * pa + pb * pb + pc * pc)
    if f < eps:
        return 0.0, 0.0, 0.0
    return f, math.asin(max(-1.0, min(1.0, pb / f))), math.atan2(pa, pc)




def angle_to_pwm(angle_rad: float) -> float:
    return PWM_CENTER_US + PWM_PER_RAD * wrap_pi(angle_rad)


def pwm_to_angle(pwm_us: float) -> float:
    """Inverse of angle_to_pwm; an unset channel (0 us) reads as 0 rad (servo centred)."""
    if pwm_us <= 0.0:
        return 0.0
    return (min(2000.0, max(1000.0, pwm_us)) - PWM_CENTER_US) / PWM_PER_RAD


@dataclass(frozen=True)
class TiltModuleSet:
    """All modules of an airframe. Arrays are (n, 3) / (n, 3, 3), FRD, SI."""
    arm_length_m: float
    positions_frd_m: np.ndarray       # p_i (FRD)
    base_frd: np.ndarray              # B_i = C R_i (module base coords -> FRD rotation)
    spin: tuple[int, ...]             # +1: rotor angular velocity along its thrust axis
    motor_channels: tuple[int, ...]
    alpha_channels: tuple[int, ...]
    beta_channels: tuple[int, ...]
    alpha_servo: ServoSpec
    beta_servo: ServoSpec
    alpha_stage_mass_kg: float        # moving mass on the inner (alpha) joint: motor + rotor
    beta_stage_mass_kg: float         # extra moving mass on the outer joint: the alpha servo
    alpha_stage_inertia_kg_m2: float  # about its hinge (point-ish masses near the axis)
    beta_stage_inertia_kg_m2: float
    ideal_actuators: bool             # servos and motors follow their command instantly

    @property
    def n(self) -> int:
        return len(self.spin)

    def thrust_dir_frd(self, i: int, alpha: float, beta: float) -> np.ndarray:
        return self.base_frd[i] @ tilt_direction(alpha, beta)

    def beta_axis_frd(self, i: int) -> np.ndarray:
        """Outer hinge axis (fixed in the body); a right-handed turn by +beta about it."""
        return self.base_frd[i][:, 1].copy()

    def alpha_axis_frd(self, i: int, beta: float) -> np.ndarray:
        """Inner hinge axis (turned by beta); a right-handed turn by +alpha about it."""
        return -(self.base_frd[i] @ rot_y(beta)[:, 0])

    def wrench_matrix(self, drag_ratio_k2: float = 0.0) -> np.ndarray:
        """A of eq. (18), 6 x 3n: body wrench (F_frd, tau_frd) = A u, u = [u_1; ...; u_n] in the
        module base frames (eq. 17). Derived from geometry (the printed B_f, B_m of eq. 19-20 are
        garbled): force B_i u_i; torque p_i x (B_i u_i) (eq. 6 first term) and, when
        drag_ratio_k2 > 0, the rotor drag torque -spin_i k2 B_i u_i that eq. (6)'s second term
        describes and the seed drops. A does not depend on the tilt angles."""
        cols = []
        for i in range(self.n):
            b = self.base_frd[i]
            p = self.positions_frd_m[i]
            px = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
            cols.append(np.vstack([b, (px - self.spin[i] * drag_ratio_k2 * np.eye(3)) @ b]))
        return np.hstack(cols)


def _uniform(values, what: str):
    first = values[0]
    if any(v != first for v in values[1:]):
        raise ValueError(f"tilt modules: every module needs the same {what}")
    return first


def tilt_modules_of(airframe) -> TiltModuleSet | None:
    """The airframe's rotors on 2-DOF hinges as the module set of eq. 16-24 (module i = rotor
    i; alpha = inner axis, beta = outer axis), or None when no rotor is on a hinge. Every rotor
    must be on its own 2-DOF hinge, with the same servo and stage data on every module (the
    allocator's assumption)."""
    if not any(r.mount for r in airframe.rotors):
        return None
    hinges = {h.name: h for h in airframe.hinges}
    mods = []
    for r in airframe.rotors:
        h = hinges.get(r.mount) if r.mount else None
        if h is None or h.dof != 2:
            raise ValueError(f"{airframe.name}: rotor {r.name} is not on a 2-DOF hinge")
        mods.append(h)
    if len({h.name for h in mods}) != len(mods):
        raise ValueError(f"{airframe.name}: one rotor per tilt module")
    beta = [h.axes[0] for h in mods]
    alpha = [h.axes[1] for h in mods]
    base = np.array([np.asarray(h.frame_frd, float) for h in mods])
    pos = np.array([h.pivot_frd_m for h in mods], float)
    return TiltModuleSet(
        arm_length_m=float(max(np.linalg.norm(p) for p in pos)), positions_frd_m=pos,
        base_frd=base, spin=tuple(r.spin for r in airframe.rotors),
        motor_channels=tuple(r.channel for r in airframe.rotors),
        alpha_channels=tuple(a.channel for a in alpha),
        beta_channels=tuple(b.channel for b in beta),
        alpha_servo=_uniform([a.servo for a in alpha], "alpha servo"),
        beta_servo=_uniform([b.servo for b in beta], "beta servo"),
        alpha_stage_mass_kg=_uniform([a.stage_mass_kg for a in alpha], "alpha stage mass"),
        beta_stage_mass_kg=_uniform([b.stage_mass_kg for b in beta], "beta stage mass"),
        alpha_stage_inertia_kg_m2=_uniform([a.stage_inertia_kg_m2 for a in alpha],
                                           "alpha stage inertia"),
        beta_stage_inertia_kg_m2=_uniform([b.stage_inertia_kg_m2 for b in beta],
                                          "beta stage inertia"),
        ideal_actuators=_uniform([h.ideal for h in mods], "ideal flag"))
