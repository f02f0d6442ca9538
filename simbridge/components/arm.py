"""The arm (sitl/components/arm.py) in the physics: link bodies, hinge joints, torque motors,
encoders.

Bodies. A chain under the vehicle body: link k is a MuJoCo body at its joint (link 1 at
`shoulder_frd_m`, link k+1 at (0, 0, l_k) of link k), with a hinge joint about FRD -y (so the
joint angle is the seed's r: 0 hanging straight down, positive swings aft), range and viscous
damping from the YAML, its inertial at (0, 0, l_k/2) with the box's principal inertia, and a
box geom that touches the ground (and nothing of the vehicle). A site `arm_tip` marks the end of
the last link. The hub gives up the links' masses (not their inertia: the YAML's inertia is the
base's; sitl/components/arm.py), so the base is mass_kg - sum m_k with its CoM at the origin.

Motors. One MuJoCo `motor` actuator per joint (the reaction torque acts on the parent body, the
internal force of the chain is MuJoCo's). The command (once per frame) is the PWM decoded by
the joint's TorquePwm and clamped to +-torque_limit; per substep the applied torque is that
command clamped to the motor's torque-speed line at the joint's current rate w (a DC motor:
available drive torque torque_limit (1 - |w| / rate_limit) in the direction of motion, full
torque to brake):
    hi = T (1 - w / W) clamped to [0, T],   lo = -T (1 + w / W) clamped to [-T, 0]

Encoders (per frame): JSON key "joints" = {"angle": [...], "rate": [...], "torque": [...]}
(joint order), angle and rate plus white noise (`encoder:` of each joint) from the run's
NormalStream, torque the one applied in the last substep (what a current sensor would read).
"""
from __future__ import annotations

import mujoco

from simbridge.components.base import MjcfPart, PhysicsComponent, physics
from sitl.components.arm import JOINT_AXIS_FRD
from simbridge.components.body import CONTACT_SOLIMP, CONTACT_SOLREF, GEAR_FRICTION

TIP_SITE = "arm_tip"


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def body_name(link) -> str:
    return f"arm_{link.name}"


def motor_limits(torque_limit: float, rate_limit: float | None, rate: float
                 ) -> tuple[float, float]:
    """(lo, hi) torque the motor can apply at joint rate `rate` (DC motor torque-speed line)."""
    if rate_limit is None:
        return -torque_limit, torque_limit
    hi = torque_limit * min(1.0, max(0.0, 1.0 - rate / rate_limit))
    lo = -torque_limit * min(1.0, max(0.0, 1.0 + rate / rate_limit))
    return lo, hi


@physics("arm")
class ArmPhysics(PhysicsComponent):
    has_wrench = False                  # the joint torques are MuJoCo's actuators

    @staticmethod
    def present(af) -> bool:
        return af.component("arm") is not None

    @staticmethod
    def mjcf(af, timestep_s: float) -> MjcfPart:
        arm = af.component("arm")
        part = MjcfPart()
        xml = f'<site name="{TIP_SITE}" pos="0 0 {arm.links[-1].length_m!r}" size="0.01"/>'
        for k in reversed(range(arm.n)):
            link = arm.links[k]
            j = link.joint
            name = body_name(link)
            pos = _f(arm.shoulder_frd_m) if k == 0 else f"0 0 {arm.links[k - 1].length_m!r}"
            half = (0.5 * link.box_m[0], 0.5 * link.box_m[1], 0.5 * link.length_m)
            xml = (f'<body name="{name}" pos="{pos}">\n'
                   f'  <joint name="{name}" type="hinge" axis="{_f(JOINT_AXIS_FRD)}" '
                   f'limited="true" range="{j.range_rad[0]!r} {j.range_rad[1]!r}" '
                   f'damping="{j.damping_nm_s_rad!r}"/>\n'
                   f'  <inertial pos="0 0 {half[2]!r}" mass="{link.mass_kg!r}" '
                   f'diaginertia="{_f(link.inertia_kg_m2)}"/>\n'
                   f'  <geom name="{name}" type="box" size="{_f(half)}" pos="0 0 {half[2]!r}" '
                   f'contype="1" conaffinity="0" condim="3" friction="{GEAR_FRICTION}" '
                   f'solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"/>\n'
                   f'{xml}\n</body>')
            # the hub gives up the link's mass only (mass_kg is the total, inertia_kg_m2 the
            # base's): a point mass at the origin with no inertia in hub_inertial's terms
            part.moving.append((link.mass_kg, (0.0, 0.0, 0.0), 0.0))
        part.add("vehicle", xml)
        for link in arm.links:
            name = body_name(link)
            part.actuators.append(f'<motor name="{name}" joint="{name}" gear="1"/>')
        return part

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        arm = af.component("arm")
        self.arm = arm
        self.n = arm.n
        self.joints = arm.joints
        self.qadr, self.vadr = [], []
        a0 = None
        for k, link in enumerate(arm.links):
            name = body_name(link)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if a0 is None:
                a0 = aid
            if jid < 0 or aid < 0 or aid != a0 + k:
                raise ValueError(f"arm model: joint/actuator {name} missing or out of order")
            self.qadr.append(int(model.jnt_qposadr[jid]))
            self.vadr.append(int(model.jnt_dofadr[jid]))
        self._a0, self._a1 = a0, a0 + self.n
        self._ctrl = data.ctrl
        self._qvel = data.qvel
        self._cmd = [(j.channel, j.pwm.center_us, j.pwm.us_per_nm, j.torque_limit_nm)
                     for j in self.joints]
        self._lim = [(va, j.torque_limit_nm, j.rate_limit_rad_s)
                     for va, j in zip(self.vadr, self.joints)]
        self._noise = [(j.encoder_noise_rad, j.encoder_rate_noise_rad_s) for j in self.joints]
        self._noisy = any(a > 0 or b > 0 for a, b in self._noise)
        # without a speed limit the applied torque is the frame's command: set in begin_frame
        self.has_substep = any(j.rate_limit_rad_s is not None for j in self.joints)
        self.reset()

    def reset(self) -> None:
        self.command = [0.0] * self.n          # decoded, clamped to the stall torque
        self.applied = [0.0] * self.n
        self._ctrl[self._a0:self._a1] = self.applied

    def place(self, data, given: dict) -> None:
        """`joint_angles` (joint order): the joints there at rest; commands zeroed."""
        angles = given.pop("joint_angles", None)
        if angles is None:
            return
        if len(angles) != self.n:
            raise ValueError(f"expected {self.n} joint angles, got {len(angles)}")
        self.reset()
        for pa, va, q in zip(self.qadr, self.vadr, angles):
            data.qpos[pa] = float(q)
            data.qvel[va] = 0.0
        data.ctrl[self._a0:self._a1] = self.applied

    # -- once per frame ----------------------------------------------------------------------
    def begin_frame(self, frame) -> None:
        pwm, npwm = frame.pwm_us, len(frame.pwm_us)
        cmd = self.command
        for k, (ch, c0, kus, lim) in enumerate(self._cmd):
            x = pwm[ch] if ch < npwm else 0.0
            t = 0.0 if x <= 0.0 else (min(2000.0, max(1000.0, x)) - c0) / kus
            cmd[k] = min(lim, max(-lim, t))
        if not self.has_substep:
            self.applied = list(cmd)
            self._ctrl[self._a0:self._a1] = cmd

    # -- once per substep --------------------------------------------------------------------
    def substep(self, k, qp, qv, qa, p, q, r, rot, air):
        """Motor torques within the torque-speed line at the current joint rates."""
        out = self.applied
        cmd = self.command
        for i, (va, lim, wmax) in enumerate(self._lim):
            c = cmd[i]
            if wmax is not None:             # motor_limits, inlined (hot loop)
                w = qv[va] / wmax
                if c > 0.0:
                    hi = lim if w <= 0.0 else (lim * (1.0 - w) if w < 1.0 else 0.0)
                    c = hi if c > hi else c
                elif c < 0.0:
                    lo = -lim if w >= 0.0 else (-lim * (1.0 + w) if w > -1.0 else 0.0)
                    c = lo if c < lo else c
            out[i] = c
        self._ctrl[self._a0:self._a1] = out
        return None

    # -- per frame ---------------------------------------------------------------------------
    def true_state(self, qp: list) -> tuple[list[float], list[float]]:
        qv = self._qvel
        return [qp[a] for a in self.qadr], [float(qv[a]) for a in self.vadr]

    def measured(self, qp: list) -> dict:
        angle, rate = self.true_state(qp)
        if self._noisy:
            draws = self.normals.take(2 * self.n)
            for i, (sa, sr) in enumerate(self._noise):
                angle[i] += sa * draws[2 * i]
                rate[i] += sr * draws[2 * i + 1]
        return {"joints": {"angle": angle, "rate": rate, "torque": list(self.applied)}}
