"""Hinges: servo-driven joints of 1 or 2 DOF that carry rotors (later surfaces).

    hinges:
      m1:                                   # name; rotors say `mount: m1`
        pivot_frd_m: [x, y, z]              # where the axes meet (body FRD, m)
        ideal: false                        # true: angles follow the command within a substep
        axes:                               # outer axis first, then the inner one
          beta:  {axis_frd: [..], channel: 8, servo: {max_rate_deg_s: 400, time_constant_s: 0.02,
                  range_deg: [lo, hi]}, pwm: {center_us: 1500, us_per_rad: 159.15},
                  stage: {mass_kg: 0.03, inertia_kg_m2: 1.5e-5}}
          alpha: {...}

Geometry (seed 000 eq. 2/9/16 generalised). Every `axis_frd` is given at zero angles, in body
FRD. Joint angles q = (q_outer, q_inner) are right-handed turns about them; the outer axis is
fixed in the body, the inner one turns with the outer stage. A vector v of the inner stage (a
rotor axis) is, at angles q,

    v(q) = Rot(o, q_outer) Rot(n, q_inner) v(0)              o, n: outer, inner axis at q = 0

(`Hinge.rotation`), and the live inner axis is Rot(o, q_outer) n. A 1-DOF hinge has the outer
axis only. The axes of a 2-DOF hinge must be perpendicular (a gimbal). BioTetra module i
(sitl/tilt_modules.py): o = beta axis B_i e_y, n = alpha axis -B_i e_x, rotor axis B_i e_z, so
v(alpha, beta) = B_i R_Y(beta) R_X(-alpha) e_z = B_i (cos a sin b, sin a, cos a cos b) (eq. 16).

Hinge frame (`Hinge.frame_frd`): the rotation H (columns x, y, z in FRD) with y = outer axis and,
for 2 DOF, x = -inner axis (z = x cross y); for 1 DOF, z = the first carried rotor's axis made
perpendicular to y. In it v(q) = H R_Y(q_outer) R_X(-q_inner) H^T v(0): the form the physics
evaluates per substep (BioTetra: H = B_i).

PWM: pwm = center_us + us_per_rad * wrap_pi(angle) (servo outputs 1000..2000 us); the inverse
clamps the PWM to 1000..2000 us, an unset channel (0 us) reads as 0 rad. A servo with `range_deg`
clamps its target to the range; without it the servo turns continuously (slip ring) and goes to
the equivalent of the command nearest its current angle.

Servo order: the measured angles (JSON key "servos") and `servo_angles` everywhere list every
hinge axis of the airframe in ascending output channel (`servo_axes`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import numpy as np

from sitl.components.registry import MAX_CHANNEL, component
from sitl.components.source import Section
from sitl.geometry import skew, wrap_pi

PWM_MIN_US, PWM_MAX_US = 1000.0, 2000.0


def rot_about(axis: Sequence[float], angle: float) -> np.ndarray:
    """Rotation matrix of a right-handed turn by `angle` about the unit `axis` (Rodrigues)."""
    c, s = math.cos(angle), math.sin(angle)
    k = skew(axis)
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


@dataclass(frozen=True)
class ServoSpec:
    max_rate_rad_s: float                        # slew-rate limit
    time_constant_s: float                       # first-order position loop inside the rate limit
    range_rad: tuple[float, float] | None        # None: continuous rotation (slip ring)


@dataclass(frozen=True)
class PwmMap:
    """Servo PWM <-> joint angle: pwm = center_us + us_per_rad * wrap_pi(angle)."""
    center_us: float = 1500.0
    us_per_rad: float = 500.0 / math.pi

    def angle_to_pwm(self, angle_rad: float) -> float:
        return self.center_us + self.us_per_rad * wrap_pi(angle_rad)

    def pwm_to_angle(self, pwm_us: float) -> float:
        """Inverse of angle_to_pwm; an unset channel (0 us) reads as 0 rad (servo centred)."""
        if pwm_us <= 0.0:
            return 0.0
        return (min(PWM_MAX_US, max(PWM_MIN_US, pwm_us)) - self.center_us) / self.us_per_rad


@dataclass(frozen=True)
class HingeAxis:
    name: str
    axis_frd: tuple[float, float, float]   # unit, body FRD at zero angles
    channel: int                           # 0-based servo output channel
    servo: ServoSpec
    pwm: PwmMap
    stage_mass_kg: float                   # what this axis moves besides the inner stages
    stage_inertia_kg_m2: float             # isotropic, about the pivot (CoM on the pivot)


@dataclass(frozen=True)
class Hinge:
    name: str
    pivot_frd_m: tuple[float, float, float]
    axes: tuple[HingeAxis, ...]            # outer first; 1 or 2
    ideal: bool                            # servos follow commands within the substep
    frame_frd: tuple[tuple[float, ...], ...]  # H (3x3, rows), see the module docstring

    @property
    def dof(self) -> int:
        return len(self.axes)

    def rotation(self, angles: Sequence[float]) -> np.ndarray:
        """Rot(o, q_outer) Rot(n, q_inner): inner-stage vectors at zero angles -> at `angles`."""
        r = rot_about(self.axes[0].axis_frd, angles[0])
        if self.dof == 2:
            r = r @ rot_about(self.axes[1].axis_frd, angles[1])
        return r

    def live_axes_frd(self, angles: Sequence[float]) -> list[np.ndarray]:
        """Each joint axis at `angles` (the inner one turned by the outer angle); the derivative
        of a carried vector v(q) by q_k is live_axes_frd(q)[k] x v(q)."""
        out = [np.asarray(self.axes[0].axis_frd, float)]
        if self.dof == 2:
            out.append(rot_about(self.axes[0].axis_frd, angles[0])
                       @ np.asarray(self.axes[1].axis_frd, float))
        return out

    def local(self, v_frd: Sequence[float]) -> np.ndarray:
        """H^T v: a body vector at zero angles in the hinge frame."""
        return np.asarray(self.frame_frd, float).T @ np.asarray(v_frd, float)


def _frame(sec: Section, axes: list[HingeAxis], first_rotor_axis) -> tuple:
    y = np.asarray(axes[0].axis_frd, float)
    if len(axes) == 2:
        n = np.asarray(axes[1].axis_frd, float)
        if abs(float(n @ y)) > 1e-9:
            raise sec.error("axes", "the inner axis must be perpendicular to the outer one")
        x = -n
    else:
        z = np.asarray(first_rotor_axis if first_rotor_axis is not None else (0.0, 0.0, -1.0))
        z = z - (z @ y) * y
        if np.linalg.norm(z) < 1e-9:          # a rotor along the hinge axis: any perpendicular
            z = np.cross(y, (1.0, 0.0, 0.0) if abs(y[0]) < 0.9 else (0.0, 1.0, 0.0))
        z = z / np.linalg.norm(z)
        x = np.cross(y, z)
    z = np.cross(x, y)
    h = np.column_stack([x, y, z])
    return tuple(tuple(float(v) for v in row) for row in h)


def _axis(name: str, a: Section) -> HingeAxis:
    sv = a.section("servo")
    rng = sv.raw("range_deg", None)
    if rng is not None:
        lo, hi = sv.vec("range_deg", 2)
        if not lo < hi:
            raise sv.error("range_deg", "must be [lo, hi] with lo < hi")
        rng = (math.radians(lo), math.radians(hi))
    servo = ServoSpec(max_rate_rad_s=math.radians(sv.num("max_rate_deg_s", 360.0, positive=True)),
                      time_constant_s=sv.num("time_constant_s", 0.02, positive=True),
                      range_rad=rng)
    sv.done()
    pw = a.section("pwm")
    pwm = PwmMap(center_us=pw.num("center_us", 1500.0, positive=True),
                 us_per_rad=pw.num("us_per_rad", 500.0 / math.pi))
    if pwm.us_per_rad == 0.0:
        raise pw.error("us_per_rad", "must not be 0")
    pw.done()
    st = a.section("stage")
    out = HingeAxis(name=str(name), axis_frd=a.unit3("axis_frd"),
                    channel=a.integer("channel", lo=0, hi=MAX_CHANNEL), servo=servo, pwm=pwm,
                    stage_mass_kg=st.num("mass_kg", 0.0, nonneg=True),
                    stage_inertia_kg_m2=st.num("inertia_kg_m2", 0.0, nonneg=True))
    st.done()
    a.done()
    return out


@component("hinges")
def parse_hinges(top: Section, parsed: dict) -> tuple[Hinge, ...]:
    """The hinge mapping (name -> pivot, ideal, axes outer..inner)."""
    rotors_raw = top.d.get("rotors") or []
    out = []
    for name, h in top.section("hinges").items():
        ax = h.section("axes")
        axes = [_axis(k, a) for k, a in ax.items()]
        if not 1 <= len(axes) <= 2:
            raise h.error("axes", f"1 or 2 axes (outer, inner), got {len(axes)}")
        first = next((r.get("axis_frd", (0.0, 0.0, -1.0)) for r in rotors_raw
                      if isinstance(r, dict) and r.get("mount") == name), None)
        pivot = h.vec("pivot_frd_m")
        ideal = h.boolean("ideal", False)
        out.append(Hinge(name=str(name), pivot_frd_m=pivot, axes=tuple(axes), ideal=ideal,
                         frame_frd=_frame(h, axes, first)))
        h.done()
    return tuple(out)


@dataclass(frozen=True)
class ServoRef:
    """One servo (hinge axis) of the airframe: hinge index, axis index in it, the axis."""
    hinge: int
    index: int
    axis: HingeAxis


def servo_axes(hinges: Sequence[Hinge]) -> tuple[ServoRef, ...]:
    """Every hinge axis, in ascending output channel: the order of the "servos" JSON key and of
    every `servo_angles` list."""
    refs = [ServoRef(h, k, a) for h, hg in enumerate(hinges) for k, a in enumerate(hg.axes)]
    return tuple(sorted(refs, key=lambda r: r.axis.channel))


def hinge_angles(hinges: Sequence[Hinge], servo_angles: Sequence[float]) -> list[list[float]]:
    """Per hinge its joint angles (outer, inner) from a servo-ordered list."""
    out = [[0.0] * h.dof for h in hinges]
    for ref, q in zip(servo_axes(hinges), servo_angles):
        out[ref.hinge][ref.index] = float(q)
    return out


def rotor_poses(rotors, hinges: Sequence[Hinge],
                servo_angles: Sequence[float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(positions (n, 3), unit thrust axes (n, 3)), body FRD, of every rotor at the given servo
    angles (servo order, `servo_axes`; None = all zero). A rotor on a hinge turns with it
    (v(q) = Rot(o, q_o) Rot(n, q_i) v(0)); it sits on the pivot, so its position is fixed."""
    by_name = {h.name: i for i, h in enumerate(hinges)}
    q = hinge_angles(hinges, servo_angles or [0.0] * sum(h.dof for h in hinges))
    rots: dict[int, np.ndarray] = {}
    pos = np.array([r.position_frd_m for r in rotors], float).reshape(-1, 3)
    ax = np.array([r.axis_frd for r in rotors], float).reshape(-1, 3)
    for i, r in enumerate(rotors):
        if r.mount is not None:
            h = by_name[r.mount]
            if h not in rots:
                rots[h] = hinges[h].rotation(q[h])
            ax[i] = rots[h] @ ax[i]
    return pos, ax
