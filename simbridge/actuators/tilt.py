"""Tilt-rotor modules (BioTetra, seed 000): servo commands and the rotor wrench on live axes.

Geometry, frames and PWM mapping are sitl/tilt_modules.py's (shared with the autopilot's
allocator). Per module i with joint angles (a, b) = (alpha_i, beta_i) (eq. 16 convention), motor
speed W_i, spin s_i, module position p_i and base rotation B_i (FRD):

    g_i = (cos a sin b, sin a, cos a cos b)          thrust direction in the module base frame
    d_i = B_i g_i                                    live thrust axis, FRD (eq. 2 / 9)
    thrust         F_i = k1 W_i^2 d_i                (eq. 3, 5)
    torque         p_i x F_i - s_i k1 k2 W_i^2 d_i   (eq. 6 with the drag term the seed drops)
    rotor momentum H_i = s_i J_r W_i d_i
    gyroscopic     -omega x H - dH/dt|body,   H = sum_i H_i
                   dH_i/dt|body = s_i J_r (Wdot_i d_i + W_i d_i'): motor spin-up and the rotor
                   momentum turned by the servos, d_i' = B_i (adot dg/da + bdot dg/db) (the
                   seed's neglected "gyro moment and rotation of the servo motor", Sec. V-B).
The force and the first torque are `TiltModuleSet.wrench_matrix(k2)` applied to u_i = k1 W^2 g_i
(eq. 17-18, k2 = drag_coeff_d / thrust_coeff_b); all terms of a substep are one 12 x 9n product
with the base-frame vectors [k1 W_mid^2 g_mid; H; dH/dt] of all modules.

Time discretisation (the command is held over a frame, MuJoCo integrates RK4 with the applied
force held over a substep): thrust at mid-substep (angles extrapolated half a substep with the
joint rates, motor speed W_mid of the exact lag). dH/dt|body over a substep is the momentum
change (H_end - H_ref) / dt with H_end predicted to second order from the joint state and
H_ref the previous substep's H_end, so the impulses telescope: the momentum the rotors exchange
with the body never drifts (total angular momentum, bodies + rotors, stays within one
prediction error, ~1e-6 N m s after 2 s of 3 rad/s module swings at 1 kHz; the ideal variant
likewise). H in the omega x H term is (H_ref + H_end) / 2.

The rotor loads are applied to the hub at its origin (the vehicle CoM): the servos are rigid
against rotor loads (the thrust passes through the hinge point p_i; the drag and gyroscopic
torques are carried by the servo gears). Their own motion is MuJoCo's: each joint is driven by
a position actuator (simbridge.model_builder.ServoGains) whose torque reacts on the hub.

Servo commands (once per frame): angle = pwm_to_angle(pwm) in [-pi, pi]; a ranged servo clamps
it to its range, a continuous one goes to the equivalent nearest its current angle. With
`ideal_actuators` there are no joints: the angles jump to the command at the frame start; the
first substep of the frame carries the rotor momentum jump (conserving angular momentum).
"""
from __future__ import annotations

import math

import mujoco
import numpy as np

from sitl.airframe import Airframe
from sitl.geometry import wrap_pi
from sitl.tilt_modules import TiltModuleSet, pwm_to_angle
from simbridge.model_builder import servo_gains


class TiltActuators:
    """Servo targets of the 2n tilt joints (order alpha_1..alpha_n, beta_1..beta_n) and the
    per-substep rotor wrench of the modules."""

    def __init__(self, af: Airframe, tm: TiltModuleSet, model, timestep_s: float):
        self.tm, self.n = tm, tm.n
        n = self.n
        self.ideal = tm.ideal_actuators
        self.channels = list(tm.alpha_channels) + list(tm.beta_channels)
        self.ranges = [tm.alpha_servo.range_rad] * n + [tm.beta_servo.range_rad] * n
        rm = af.rotor
        self.k1 = rm.thrust_coeff_b
        self.sjr = [s * rm.rotor_inertia_kg_m2 for s in tm.spin]
        blk = np.zeros((12, 9 * n))
        blk[0:6, 0:3 * n] = tm.wrench_matrix(drag_ratio_k2=rm.drag_coeff_d / rm.thrust_coeff_b)
        bs = np.hstack(list(tm.base_frd))
        blk[6:9, 3 * n:6 * n] = bs
        blk[9:12, 6 * n:9 * n] = bs
        self._blk = blk
        self._vec = np.zeros(9 * n)
        self._out = np.zeros(12)
        if not self.ideal:
            names = [f"m{i}_alpha" for i in range(n)] + [f"m{i}_beta" for i in range(n)]
            jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, nm) for nm in names]
            aid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, nm) for nm in names]
            if min(jid) < 0 or aid != list(range(2 * n)):
                raise ValueError("tilt model: joints/actuators missing or out of order")
            self.qadr = [int(model.jnt_qposadr[j]) for j in jid]
            self.vadr = [int(model.jnt_dofadr[j]) for j in jid]
            self.lead = [g.lead_rad for g in servo_gains(tm, timestep_s)]
            self._idx = [(self.qadr[i], self.vadr[i], self.qadr[n + i], self.vadr[n + i])
                         for i in range(n)]
        self.reset()

    def reset(self, angles=None) -> None:
        """Targets (and ideal angles) to `angles` (2n values), default all zero."""
        a = [0.0] * (2 * self.n) if angles is None else [float(x) for x in angles]
        if len(a) != 2 * self.n:
            raise ValueError(f"expected {2 * self.n} servo angles, got {len(a)}")
        self.target = list(a)
        self.angles = list(a)          # ideal actuators: the angles themselves
        self._start = list(a)          # ideal: the angles before this frame's jump
        self.resync()

    def resync(self) -> None:
        """Forget the rotor-momentum reference (after the state was set from outside): the next
        substep takes it from the actual state."""
        self._href = None

    def measured(self, qp: list[float]) -> list[float]:
        """Joint angles [rad] (alpha_1..n, beta_1..n), continuous (not wrapped)."""
        if self.ideal:
            return list(self.angles)
        return [qp[k] for k in self.qadr]

    # -- once per frame ----------------------------------------------------------------------
    def set_commands(self, pwm_us, qp: list[float]) -> None:
        """Servo targets from this frame's PWM; `qp` is qpos at the frame start."""
        cur = self.measured(qp)
        npwm = len(pwm_us)
        tgt = self.target
        for j, ch in enumerate(self.channels):
            c = pwm_to_angle(pwm_us[ch]) if ch < npwm else 0.0
            rng = self.ranges[j]
            if rng is None:
                c = cur[j] + wrap_pi(c - cur[j])
            else:
                c = min(rng[1], max(rng[0], c))
            tgt[j] = c
        if self.ideal:
            self._start = self.angles
            self.angles = list(tgt)

    # -- once per substep --------------------------------------------------------------------
    def substep(self, qp: list[float], qv: list[float], qa: list[float], hdt: float,
                wm: list[float], wd: list[float], ctrl) -> list[float]:
        """Write the servo actuator controls and return the rotor terms of this substep,
        [F(3), T(3), H(3), dH/dt|body(3)] in FRD.

        F and T at mid-substep (angles extrapolated half a substep with the joint rates, motor
        speed W_mid), H = (H_ref + H_end) / 2. dH/dt|body is the change of the rotors' body-frame momentum over the
        substep, (H_end - H_ref) / dt: H_end predicted from the joint state to second order
        (q + dt qdot + dt^2 qddot / 2, W_end exact), H_ref the previous substep's H_end, so the
        impulses telescope and the momentum the rotors exchange with the body does not drift
        (ideal actuators: the first substep of a frame carries the jump of the axes)."""
        if self.ideal:
            if self._href is None:
                self._href = self._momentum(self._start, [w - hdt * r for w, r in zip(wm, wd)])
            self._start = self.angles
            return self._wrench(self.angles, self.angles, wm, wd, hdt)
        if self._href is None:
            self._href = self._momentum([qp[k] for k in self.qadr],
                                        [w - hdt * r for w, r in zip(wm, wd)])
        # one pass per module: servo controls (alpha, beta), mid and end angles, the vectors
        tgt, lead, href, k1, sjr = self.target, self.lead, self._href, self.k1, self.sjr
        cos, sin = math.cos, math.sin
        dt = 2.0 * hdt
        inv_dt = 1.0 / dt
        ca_ctrl, cb_ctrl, u, h, e, hend = [], [], [], [], [], []
        n = self.n
        for i, (pa, va, pb, vb) in enumerate(self._idx):
            v, acc = qv[va], qa[va]
            q0 = qp[pa]
            a = q0 + hdt * v
            a1 = q0 + dt * (v + hdt * acc)
            x, lim = tgt[i] - a, lead[i]
            ca_ctrl.append(tgt[i] if -lim <= x <= lim else (a + lim if x > 0.0 else a - lim))
            v, acc = qv[vb], qa[vb]
            q0 = qp[pb]
            b = q0 + hdt * v
            b1 = q0 + dt * (v + hdt * acc)
            x, lim = tgt[n + i] - b, lead[n + i]
            cb_ctrl.append(tgt[n + i] if -lim <= x <= lim else (b + lim if x > 0.0 else b - lim))
            c = cos(a)
            gx, gy, gz = c * sin(b), sin(a), c * cos(b)
            w = wm[i]
            k = k1 * w * w
            u += (k * gx, k * gy, k * gz)
            c = cos(a1)
            k = sjr[i] * (w + hdt * wd[i])
            ex, ey, ez = k * c * sin(b1), k * sin(a1), k * c * cos(b1)
            j = 3 * i
            rx, ry, rz = href[j], href[j + 1], href[j + 2]
            hend += (ex, ey, ez)
            h += (0.5 * (ex + rx), 0.5 * (ey + ry), 0.5 * (ez + rz))
            e += ((ex - rx) * inv_dt, (ey - ry) * inv_dt, (ez - rz) * inv_dt)
        ctrl[:] = ca_ctrl + cb_ctrl
        self._href = hend
        vec = self._vec
        vec[:] = u + h + e
        np.dot(self._blk, vec, out=self._out)
        return self._out.tolist()

    def _momentum(self, ang, w) -> list[float]:
        """Rotor momenta s J_r W g per module, base frames, flat."""
        n, out = self.n, []
        for i in range(n):
            gx, gy, gz = _g(ang[i], ang[n + i])
            k = self.sjr[i] * w[i]
            out += (k * gx, k * gy, k * gz)
        return out

    def _wrench(self, mid, end, wm, wd, hdt) -> list[float]:
        n, k1, sjr = self.n, self.k1, self.sjr
        cos, sin = math.cos, math.sin
        inv_dt = 0.5 / hdt
        href = self._href
        u, hend = [], []
        same = mid is end
        for i in range(n):
            a, b = mid[i], mid[n + i]
            ca = cos(a)
            gx, gy, gz = ca * sin(b), sin(a), ca * cos(b)
            w = wm[i]
            k = k1 * w * w
            u += (k * gx, k * gy, k * gz)
            if not same:
                a, b = end[i], end[n + i]
                ca = cos(a)
                gx, gy, gz = ca * sin(b), sin(a), ca * cos(b)
            hs = sjr[i] * (w + hdt * wd[i])
            hend += (hs * gx, hs * gy, hs * gz)
        h = [(x + y) * 0.5 for x, y in zip(hend, href)]
        e = [(x - y) * inv_dt for x, y in zip(hend, href)]
        self._href = hend
        vec = self._vec
        vec[:] = u + h + e
        np.dot(self._blk, vec, out=self._out)
        return self._out.tolist()


def _g(a: float, b: float) -> tuple[float, float, float]:
    ca = math.cos(a)
    return ca * math.sin(b), math.sin(a), ca * math.cos(b)
