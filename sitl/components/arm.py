"""Articulated arm: a planar chain of box links on torque-driven hinge joints under the base
(seed 001 Sec. II / IV, Kobilarov's hexrotor with a 2-link arm).

    arm:
      shoulder_frd_m: [0, 0, 0]          # joint 1's axis point, from the base CoM (body origin)
      links:                             # shoulder outwards; link k hangs from joint k
        - name: upper
          mass_kg: 0.2
          length_m: 0.3
          box_m: [0.05, 0.05]            # cross-section (body x, body y at r = 0): inertia
          joint:
            range_deg: [-172, 172]       # hard stops
            torque_limit_nm: 2.0         # motor stall torque (the command is clamped to it)
            rate_limit_rad_s: 10.0       # motor no-load speed (absent: no back-EMF limit)
            damping_nm_s_rad: 0.01       # viscous joint friction
            channel: 6                   # 0-based output channel of the torque command
            pwm: {center_us: 1500, us_per_nm: 250}   # torque = (pwm - center) / us_per_nm
            encoder: {noise_rad: 0.0, rate_noise_rad_s: 0.0}

Geometry. Every joint turns about the body's lateral axis: the MuJoCo hinge axis is FRD -y,
so that the joint angle is the seed's r (a turn by r about y of the paper's z-up base frame
FLU is a turn by -r about y_FRD; HEXARM_NOTES 1.1). At r = 0 the arm hangs straight down
(+z FRD); a positive r swings it aft. Link k of length l_k has its CoM at l_k/2 along its own
+z (FRD at r = 0) from its joint, the next joint (or the tip) at l_k. In FRD, with
s_k = sin(r_1 + .. + r_k), c_k = cos(r_1 + .. + r_k), the FK of eq. 26-28 reads

    joint_{k+1} = joint_k + l_k (-s_k, 0, c_k),   CoM_k = joint_k + (l_k / 2) (-s_k, 0, c_k)

(`Arm.points_frd`). Each link is a solid box l x w_x x w_y; its principal inertia about its
CoM in its own axes is m/12 (w_y^2 + l^2, w_x^2 + l^2, w_x^2 + w_y^2) (`ArmLink.inertia_kg_m2`).

Mass bookkeeping. The airframe's `mass_kg` is the whole vehicle (base + links: what hover
thrust balances); its `inertia_kg_m2` is the base's principal inertia about the base CoM (the
body origin). The links' masses come out of the total (the base keeps mass_kg - sum m_k, its
CoM at the origin), their inertia is the boxes'.

Torque commands: per joint a PWM channel, torque = (pwm - center_us) / us_per_nm with the PWM
clamped to 1000..2000 us (unset channel, 0 us: no torque), then clamped to +-torque_limit.
The motor (simbridge/components/arm.py) has a DC motor's torque-speed line: at joint rate w the
torque it can drive is torque_limit (1 - w / rate_limit) in the direction of motion (braking is
never limited below the stall torque), so the joint cannot be driven past its no-load speed.

Encoders: the JSON key "joints" carries {"angle": [...], "rate": [...], "torque": [...]}
(joint order = link order; rad, rad/s, applied N m), angle and rate with white noise of the
given standard deviation per frame.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl.components.registry import MAX_CHANNEL, component
from sitl.components.source import Section

PWM_MIN_US, PWM_MAX_US = 1000.0, 2000.0
JOINT_AXIS_FRD = (0.0, -1.0, 0.0)      # every joint: r about the body's lateral axis (seed's r)


@dataclass(frozen=True)
class TorquePwm:
    """Joint torque command <-> PWM: pwm = center_us + us_per_nm * torque."""
    center_us: float = 1500.0
    us_per_nm: float = 250.0

    def torque_to_pwm(self, torque_nm: float) -> float:
        return min(PWM_MAX_US, max(PWM_MIN_US, self.center_us + self.us_per_nm * torque_nm))

    def pwm_to_torque(self, pwm_us: float) -> float:
        """Inverse of torque_to_pwm; an unset channel (0 us) is no torque."""
        if pwm_us <= 0.0:
            return 0.0
        return (min(PWM_MAX_US, max(PWM_MIN_US, pwm_us)) - self.center_us) / self.us_per_nm


@dataclass(frozen=True)
class ArmJoint:
    range_rad: tuple[float, float]
    torque_limit_nm: float
    rate_limit_rad_s: float | None          # None: no back-EMF limit
    damping_nm_s_rad: float
    channel: int
    pwm: TorquePwm
    encoder_noise_rad: float
    encoder_rate_noise_rad_s: float


@dataclass(frozen=True)
class ArmLink:
    name: str
    mass_kg: float
    length_m: float
    box_m: tuple[float, float]              # cross-section widths along link x, y
    joint: ArmJoint                         # the joint it turns on (at its upper end)

    @property
    def inertia_kg_m2(self) -> tuple[float, float, float]:
        """Principal inertia of the solid box about its CoM, link axes (x, y, z = along it)."""
        m, l = self.mass_kg, self.length_m
        wx, wy = self.box_m
        return (m * (wy * wy + l * l) / 12.0, m * (wx * wx + l * l) / 12.0,
                m * (wx * wx + wy * wy) / 12.0)


@dataclass(frozen=True)
class Arm:
    shoulder_frd_m: tuple[float, float, float]
    links: tuple[ArmLink, ...]

    @property
    def n(self) -> int:
        return len(self.links)

    @property
    def joints(self) -> tuple[ArmJoint, ...]:
        return tuple(k.joint for k in self.links)

    @property
    def mass_kg(self) -> float:
        return float(sum(k.mass_kg for k in self.links))

    @property
    def channels(self) -> tuple[int, ...]:
        return tuple(j.channel for j in self.joints)

    def points_frd(self, r) -> tuple[np.ndarray, np.ndarray]:
        """(link CoMs (n, 3), joints then the tip (n + 1, 3)), body FRD from the base CoM, at
        joint angles r (eq. 26-28 in FRD, see the module docstring)."""
        p = np.asarray(self.shoulder_frd_m, float)
        coms, pts = [], [p]
        a = 0.0
        for link, q in zip(self.links, r):
            a += float(q)
            u = np.array([-math.sin(a), 0.0, math.cos(a)])
            coms.append(p + 0.5 * link.length_m * u)
            p = p + link.length_m * u
            pts.append(p)
        return np.array(coms), np.array(pts)


def _joint(j: Section) -> ArmJoint:
    lo, hi = j.vec("range_deg", 2)
    if not -360.0 <= lo < hi <= 360.0:
        raise j.error("range_deg", f"must be [lo, hi] with -360 <= lo < hi <= 360, got {[lo, hi]}")
    rate = j.raw("rate_limit_rad_s", None)
    if rate is not None:
        rate = j.num("rate_limit_rad_s", positive=True)
    pw = j.section("pwm")
    pwm = TorquePwm(center_us=pw.num("center_us", 1500.0, positive=True),
                    us_per_nm=pw.num("us_per_nm", 250.0, positive=True))
    if not PWM_MIN_US < pwm.center_us < PWM_MAX_US:
        raise pw.error("center_us", f"must be inside {PWM_MIN_US:g}..{PWM_MAX_US:g} us")
    pw.done()
    enc = j.section("encoder")
    out = ArmJoint(range_rad=(math.radians(lo), math.radians(hi)),
                   torque_limit_nm=j.num("torque_limit_nm", positive=True),
                   rate_limit_rad_s=rate,
                   damping_nm_s_rad=j.num("damping_nm_s_rad", 0.0, nonneg=True),
                   channel=j.integer("channel", lo=0, hi=MAX_CHANNEL), pwm=pwm,
                   encoder_noise_rad=enc.num("noise_rad", 0.0, nonneg=True),
                   encoder_rate_noise_rad_s=enc.num("rate_noise_rad_s", 0.0, nonneg=True))
    enc.done()
    if not (out.range_rad[0] <= 0.0 <= out.range_rad[1]):
        raise j.error("range_deg", "must contain 0 (the hanging pose the vehicle starts in)")
    j.done()
    return out


@component("arm")
def parse_arm(top: Section, parsed: dict) -> Arm | None:
    """The `arm` section (None without one)."""
    if not top.has("arm"):
        top.raw("arm", None)                # a known section (for error messages)
        return None
    a = top.section("arm")
    links = []
    for i, item in enumerate(a.seq("links")):
        s = Section(item, f"arm.links[{i}]", a.file, a.line_of("links"))
        box = s.vec("box_m", 2)
        if min(box) <= 0:
            raise s.error("box_m", f"widths must be > 0, got {list(box)}")
        links.append(ArmLink(name=s.text("name", f"link{i + 1}"),
                             mass_kg=s.num("mass_kg", positive=True),
                             length_m=s.num("length_m", positive=True), box_m=box,
                             joint=_joint(s.section("joint"))))
        s.done()
    if not links:
        raise a.error("links", "an arm needs at least one link")
    names = [k.name for k in links]
    if len(set(names)) != len(names):
        raise a.error("links", f"link names must be distinct, got {names}")
    chans = [k.joint.channel for k in links]
    taken = [r.channel for r in parsed.get("rotors") or ()] + \
        [ax.channel for h in parsed.get("hinges") or () for ax in h.axes]
    if len(set(chans)) != len(chans) or set(chans) & set(taken):
        raise a.error("links", f"joint channels must be distinct and not used by rotors or "
                      f"servos ({sorted(taken)}), got {chans}")
    arm = Arm(shoulder_frd_m=a.vec("shoulder_frd_m", 3, (0.0, 0.0, 0.0)), links=tuple(links))
    a.done()
    return arm
