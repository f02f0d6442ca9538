"""Hinges (sitl/components/hinges.py) in the physics: servo joints and their commands.

Bodies. Per hinge one body per axis, nested outer -> inner, all at the pivot, each on a MuJoCo
hinge joint about its `axis_frd` (the inner one is turned with the outer body), carrying its
stage mass (`stage:`, CoM on the pivot, isotropic inertia, so the assembly's mass properties do
not depend on the angles); the carried rotors' sites sit in the innermost body. The hub gives
the stage masses up (simbridge.model_builder.hub_inertial). An `ideal` hinge has no bodies.

Servo model (docs/simbridge.md) as a MuJoCo position actuator, torque = kp (ctrl - q) - kv qdot,
a velocity loop (time constant tv, the servo motor's lag) inside the position loop T:
    I qddot = kv (v_cmd - qdot),   v_cmd = sat_R((theta_cmd - q) / (T + tv))
With kv = I (1/T + 1/tv) and kp = kv / (T + tv) = I / (T tv) the unsaturated closed loop is two
first-order lags in series, 1 / ((T s + 1)(tv s + 1)); saturated, the joint moves at exactly
the slew limit R. The substep writes the saturation as ctrl = x + sat(theta_cmd - x, R (T + tv))
around the mid-substep angle x. Stable with RK4: tv = max(2 ms, 2 dt). I of axis k is the
stage inertia of that axis plus every inner one (axes orthogonal, through the common CoM).

Commands (once per frame): angle = axis.pwm.pwm_to_angle(pwm); a ranged servo clamps it, a
continuous one goes to the equivalent nearest its current angle. Ideal hinges: the angles jump
to the command at the frame start.

Per substep the component publishes, per servo (servo order, `servo_axes`): `mid` (angle at
mid-substep, extrapolated with the joint rate) and `end` (predicted to second order), and per
frame `start` (the angles before this frame's jump): what the rotors (and later surfaces) on
the hinges read.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco

from sitl.components import servo_axes, wrap_pi
from simbridge.components.base import MjcfPart, PhysicsComponent, physics

MIN_STAGE_MASS_KG = 1e-4          # a stage given as massless still needs a body to carry a joint
MIN_STAGE_INERTIA_KG_M2 = 1e-8
SERVO_VELOCITY_LOOP_S = 0.002     # servo's inner (velocity) loop time constant


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def body_name(hinge, k: int) -> str:
    return f"{hinge.name}_{hinge.axes[k].name}"


def carrier_body(af, mount: str | None) -> str:
    """The MuJoCo body a part on hinge `mount` sits in ("vehicle" for none or an ideal hinge)."""
    if mount is None:
        return "vehicle"
    h = af.hinge(mount)
    return "vehicle" if h.ideal else body_name(h, h.dof - 1)


def stage(axis) -> tuple[float, float]:
    return (max(axis.stage_mass_kg, MIN_STAGE_MASS_KG),
            max(axis.stage_inertia_kg_m2, MIN_STAGE_INERTIA_KG_M2))


@dataclass(frozen=True)
class ServoGains:
    inertia_kg_m2: float
    kp: float
    kv: float
    lead_rad: float            # R (T + tv): command offset that means "move at the rate limit"


def servo_gains(hinge, k: int, timestep_s: float) -> ServoGains:
    inertia = sum(stage(a)[1] for a in hinge.axes[k:])
    spec = hinge.axes[k].servo
    tv = max(SERVO_VELOCITY_LOOP_S, 2.0 * timestep_s)
    t = max(spec.time_constant_s, 2.0 * timestep_s)
    kv = inertia * (1.0 / t + 1.0 / tv)
    return ServoGains(inertia, kv / (t + tv), kv, spec.max_rate_rad_s * (t + tv))


@physics("hinges")
class HingePhysics(PhysicsComponent):
    has_wrench = False                  # the joint torques are MuJoCo's actuators
    @staticmethod
    def present(af) -> bool:
        return bool(af.hinges)

    @staticmethod
    def mjcf(af, timestep_s: float) -> MjcfPart:
        part = MjcfPart()
        for h in af.hinges:
            if h.ideal:
                continue
            xml = "{children:" + body_name(h, h.dof - 1) + "}"
            for k in reversed(range(h.dof)):
                a = h.axes[k]
                m, i = stage(a)
                rng = "" if a.servo.range_rad is None else \
                    f' limited="true" range="{a.servo.range_rad[0]!r} {a.servo.range_rad[1]!r}"'
                pos = _f(h.pivot_frd_m) if k == 0 else "0 0 0"
                name = body_name(h, k)
                xml = (f'<body name="{name}" pos="{pos}">\n'
                       f'  <joint name="{name}" type="hinge" axis="{_f(a.axis_frd)}"{rng}/>\n'
                       f'  <inertial pos="0 0 0" mass="{m!r}" diaginertia="{_f([i] * 3)}"/>\n'
                       f'{xml}\n</body>')
                part.moving.append((m, h.pivot_frd_m, i))
            part.add("vehicle", xml)
        for ref in servo_axes(af.hinges):
            h = af.hinges[ref.hinge]
            if h.ideal:
                continue
            g = servo_gains(h, ref.index, timestep_s)
            name = body_name(h, ref.index)
            part.actuators.append(
                f'<general name="{name}" joint="{name}" gaintype="fixed" gainprm="{g.kp!r}" '
                f'biastype="affine" biasprm="0 {-g.kp!r} {-g.kv!r}"/>')
        return part

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        refs = servo_axes(af.hinges)
        self.n = len(refs)
        self.channels = [r.axis.channel for r in refs]
        self.pwm = [r.axis.pwm for r in refs]
        self.ranges = [r.axis.servo.range_rad for r in refs]
        self.ideal = [af.hinges[r.hinge].ideal for r in refs]
        self.index = {(r.hinge, r.index): j for j, r in enumerate(refs)}   # (hinge, axis) -> servo
        self.qadr, self.vadr, self.lead, self._joints = {}, {}, {}, []
        self._a0 = 0
        self.hdt = 0.5 * timestep_s
        for j, r in enumerate(refs):
            if self.ideal[j]:
                continue
            h = af.hinges[r.hinge]
            name = body_name(h, r.index)
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if not self._joints:
                self._a0 = aid
            if jid < 0 or aid < 0 or aid != self._a0 + len(self._joints):
                raise ValueError(f"hinge model: joint/actuator {name} missing or out of order")
            self.qadr[j], self.vadr[j] = int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid])
            self.lead[j] = servo_gains(h, r.index, timestep_s).lead_rad
            self._joints.append(j)
        # per joint: (servo j, qpos address, qvel address, lead)
        self._jl = [(j, self.qadr[j], self.vadr[j], self.lead[j]) for j in self._joints]
        self._ideal_j = [j for j in range(self.n) if self.ideal[j]]
        self.has_substep = bool(self._joints)
        self._cmd = [(j, ch, (pw.center_us, pw.us_per_rad), rng) for j, (ch, pw, rng)
                     in enumerate(zip(self.channels, self.pwm, self.ranges))]
        self._a1 = self._a0 + len(self._joints)
        self._ctrl = data.ctrl
        self.reset()

    # -- state ---------------------------------------------------------------------------
    def reset(self, angles=None) -> None:
        a = [0.0] * self.n if angles is None else [float(x) for x in angles]
        if len(a) != self.n:
            raise ValueError(f"expected {self.n} servo angles, got {len(a)}")
        self.target = list(a)
        self.angles = list(a)          # ideal servos: the angles themselves
        self.start = list(a)
        self.mid = list(a)
        self.end = list(a)
        self.resynced = True

    def place(self, data, given: dict) -> None:
        """`servo_angles` (servo order): the joints there at rest, and that is the target."""
        self.resynced = True           # the state was set from outside: carried parts re-read it
        angles = given.pop("servo_angles", None)
        if angles is None:
            return
        self.reset(angles)
        for j in self._joints:
            data.qpos[self.qadr[j]] = self.target[j]
            data.qvel[self.vadr[j]] = 0.0
        for c, j in enumerate(self._joints):
            data.ctrl[self._a0 + c] = self.target[j]

    def current(self, qp: list) -> list[float]:
        """Every servo's angle now (servo order), continuous (not wrapped)."""
        out = list(self.angles)
        for j in self._joints:
            out[j] = qp[self.qadr[j]]
        return out

    def measured(self, qp: list) -> dict:
        return {"servos": self.current(qp)}

    # -- once per frame --------------------------------------------------------------------
    def begin_frame(self, frame) -> None:
        qp = frame.qpos
        cur = self.current(qp)
        pwm, npwm, tgt = frame.pwm_us, len(frame.pwm_us), self.target
        for j, ch, (c0, k), rng in self._cmd:
            # PwmMap.pwm_to_angle, inlined: unset (0 us) -> 0 rad, else clamped to 1000..2000
            x = pwm[ch] if ch < npwm else 0.0
            c = 0.0 if x <= 0.0 else (min(2000.0, max(1000.0, x)) - c0) / k
            if rng is None:
                c = cur[j] + wrap_pi(c - cur[j])
            else:
                c = min(rng[1], max(rng[0], c))
            tgt[j] = c
        self.start = cur
        self.hdt = 0.5 * frame.dt
        ang = list(self.angles)
        for j in self._ideal_j:
            ang[j] = tgt[j]
        self.angles = ang
        self.mid, self.end = list(ang), list(ang)      # joints' entries: set every substep

    # -- once per substep ------------------------------------------------------------------
    def substep(self, k, qp, qv, qa, p, q, r, rot, air):
        """Servo controls; mid-substep and end angles of the joints."""
        hdt = self.hdt
        dt = 2.0 * hdt
        tgt, mid, end = self.target, self.mid, self.end
        ctrl = []
        for j, pa, va, lim in self._jl:
            v = qv[va]
            q0 = qp[pa]
            a = q0 + hdt * v
            mid[j] = a
            end[j] = q0 + dt * (v + hdt * qa[va])
            x = tgt[j] - a
            ctrl.append(tgt[j] if -lim <= x <= lim else (a + lim if x > 0.0 else a - lim))
        self._ctrl[self._a0:self._a1] = ctrl
        return None
