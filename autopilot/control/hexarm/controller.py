"""`HexarmController`: the hexarm's registered controller ("hexarm", seed 001 Prop. 2 or the
baseline), from (estimate, setpoint) to the base wrench and the joint torques.

Inputs: `Estimate.pos_ned_m`/`vel_ned_m_s` are the system CoM (seed eq. 5-8), `q_ned_frd`/
`omega_frd_rad_s` the base, `joint_angle_rad`/`joint_rate_rad_s` the encoders. CoM and yaw
references come from `TargetTracker`: a target step (no feed-forward) or a jump becomes a
7th-order blend from the current reference state over ARM_MOVE_T seconds (0 = raw step), a
target moving with feed-forward or a velocity-driven axis (use_position False) is tracked
directly; a new `ArmTarget.seq` is a 7th-order move of the joints or the tip. Tip targets
(`ArmTargetKind.TIP`) go through the CoM-relative IK (eq. 29-33), which also sets the heading;
joint targets keep the heading of `sp.yaw_rad`. ARM_COUPLING selects Prop. 2 (1) or the
baseline (0); ARM_MASS_SCALE scales the model's link masses (model-mismatch studies).
Thrust is dynamically extended (Prop. 2): u and u-dot are controller states integrated here
from the law's u-ddot, over the time between calls.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.hexarm.baseline import BaselineLaw
from autopilot.control.hexarm.model import (G_NED, ArmModel, ArmModelParams, base_state_from_com,
                                            tip_from_com_frd)
from autopilot.control.hexarm.prop2 import HexarmReference, Prop2Gains, Prop2Law
from autopilot.control.hexarm.reference import SepticProfile
from autopilot.control.hexarm.target_tracker import TargetTracker
from autopilot.types import (NO_ALLOCATION_STATUS, AllocatorStatus, ArmTargetKind, Estimate,
                             Setpoint, SetpointKind, Wrench)
from sitl.geometry import quat_from_matrix, quat_to_matrix, rot_x, rot_y, rot_z, wrap_pi


@dataclass(frozen=True, slots=True)
class HexarmConfig:
    gains: Prop2Gains = Prop2Gains()
    coupling: bool = True            # ARM_COUPLING: Prop. 2 (True) or the baseline
    mass_scale: float = 1.0          # ARM_MASS_SCALE
    move_t_s: float = 1.0            # ARM_MOVE_T (Fig. 3 manoeuvre: 2 s)
    thrust_min_n: float = 0.5        # HXA_U_MIN: floor of the thrust state (u > 0 in the seed)
    ik_elbow: int = -1               # ARM_IK_ELBOW: tip IK's elbow branch from a straight elbow


def hexarm_config_from_params(p) -> HexarmConfig:
    return HexarmConfig(
        gains=Prop2Gains(k_x=p["HXA_KX"], k_v=p["HXA_KV"], k_R=p["HXA_KR"], k_w=p["HXA_KW"],
                         k_r=p["HXA_KJ"], k_rd=p["HXA_KJD"], k_u=p["HXA_KU"], k_ud=p["HXA_KUD"],
                         k_w_yaw=p["HXA_KW_YAW"]),
        coupling=bool(int(p["ARM_COUPLING"])), mass_scale=float(p["ARM_MASS_SCALE"]),
        move_t_s=float(p["ARM_MOVE_T"]), thrust_min_n=float(p["HXA_U_MIN"]),
        ik_elbow=int(p["ARM_IK_ELBOW"]))


def arm_params_of(airframe) -> ArmModelParams:
    """The airframe's arm as the model's parameters (the notes' defaults without an airframe)."""
    return ArmModelParams() if airframe is None else ArmModelParams.from_airframe(airframe)


def joint_damping_of(airframe) -> np.ndarray:
    """The arm joints' viscous friction b [N m s/rad] the airframe states (its `arm` section);
    zeros without one. The controller adds b r_d_dot to tau_r (feed-forward along the joint
    reference, not b r_dot: the friction left over, -b e_rdot, adds to the law's joint damping
    k_rd, so V-dot (eq. 43) only gains -b |e_rdot|^2; cancelling b r_dot instead removes
    passive damping the delayed joint loop of the realistic hexarm needs)."""
    comp = getattr(airframe, "component", None)
    arm = comp("arm") if comp is not None else None
    if arm is None:
        return np.zeros(2)
    b = [float(getattr(j, "damping_nm_s_rad", 0.0) or 0.0) for j in arm.joints[:2]]
    return np.array(b + [0.0] * (2 - len(b)))


def _euler_of(R: np.ndarray) -> tuple[float, float, float]:
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = math.asin(max(-1.0, min(1.0, -R[2, 0])))
    yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


class HexarmController:
    """Controller contract (`autopilot.control.base.Controller`) for the hexarm.

    Telemetry (read each step): last_lyapunov_v, last_lyapunov_vdot (predicted, eq. 43),
    last_tip_ned_m, last_tip_target_ned_m, last_joint_target_rad, last_com_target_ned_m,
    tip_clamped / last_clamp_reason, last_attitude_target, last_thrust_n,
    last_joint_torque_nm, last_error (dict of the current errors)."""
    param_prefixes = ("ARM_", "HXA_")
    accepts_full_attitude = False

    def __init__(self, airframe, config: HexarmConfig, model_params: ArmModelParams | None = None):
        self.af = airframe
        self.true_params = model_params if model_params is not None else arm_params_of(airframe)
        self.cfg = config
        self.max_thrust = (airframe.max_thrust_n() if airframe is not None
                           else 4.0 * self.true_params.m * float(G_NED[2]))
        self.joint_damping = joint_damping_of(airframe)
        self._build()
        self.reset()

    # -- contract ------------------------------------------------------------------------------
    def configure(self, params) -> None:
        old = self.cfg
        self.cfg = hexarm_config_from_params(params)
        if (old.mass_scale != self.cfg.mass_scale or old.gains != self.cfg.gains
                or old.coupling != self.cfg.coupling):
            self._build()

    def reset(self) -> None:
        self._u: float | None = None
        self._udot = 0.0
        self._last_t: float | None = None
        self._x_trk: TargetTracker | None = None
        self._yaw_trk: TargetTracker | None = None
        self._r_prof: SepticProfile | None = None
        self._y_prof: SepticProfile | None = None
        self._arm_seq = None
        self._arm_kind = ArmTargetKind.NONE
        self._x_ref = None
        self.prop2.ik.reset()
        self.baseline.ik.reset()
        self.last_thrust_n = 0.0
        self.last_attitude_target = (0.0, 0.0, 0.0)
        self._Rd = np.eye(3)
        self.last_lyapunov_v = 0.0
        self.last_lyapunov_vdot = 0.0
        self.last_tip_ned_m = (0.0, 0.0, 0.0)
        self.last_tip_target_ned_m = (0.0, 0.0, 0.0)
        self.last_joint_target_rad = (0.0, 0.0)
        self.last_com_target_ned_m = (0.0, 0.0, 0.0)
        self.last_joint_torque_nm = (0.0, 0.0)
        self.tip_clamped = False
        self.last_clamp_reason = ""
        self.last_error: dict = {}

    def attitude_target_q(self):
        return quat_from_matrix(self._Rd)

    # -- internals -----------------------------------------------------------------------------
    def _build(self):
        old = getattr(self, "prop2", None), getattr(self, "baseline", None)
        self.model_params = self.true_params.with_arm_mass_scale(self.cfg.mass_scale)
        self.model = ArmModel(self.model_params)
        self.prop2 = Prop2Law(self.model, self.cfg.gains)
        self.baseline = BaselineLaw(ArmModel(self.model_params), self.cfg.gains)
        # a parameter change in flight keeps the IK's branch (no jump to another solution)
        for law, prev in zip((self.prop2, self.baseline), old):
            if prev is not None:
                law.ik.sigma, law.ik.elbow = prev.ik.sigma, prev.ik.elbow
                law.ik.last_r, law.ik.last_b1 = prev.ik.last_r, prev.ik.last_b1

    def _retarget(self, prof, t, target):
        """A septic from the current reference state to `target`."""
        s = prof.eval(t)
        return SepticProfile(t, s[0], target, self.cfg.move_t_s, s[1], s[2], s[3])

    def _targets(self, t, est, sp, R, r):
        """Setpoints to references: CoM and yaw through `TargetTracker` (steps get the septic,
        moving targets are tracked directly), joint and tip targets (new `seq`) a septic."""
        T = self.cfg.move_t_s
        if self._x_trk is None:
            x_now = np.array(est.pos_ned_m, float)
            self._x_trk = TargetTracker(3)
            self._x_trk.reset(t, x_now)
            self._yaw_trk = TargetTracker(1)
            self._yaw_trk.reset(t, [_euler_of(R)[2]])
            self._r_prof = SepticProfile(t, r, r, 0.0)
            # (re)starting from the state: the arm target in force is applied again as a move
            self._arm_kind = ArmTargetKind.NONE
            self._arm_seq = None
            self._last_rd = r.copy()
        uxy = sp.use_position_xy
        self._x_trk.update(t, sp.pos_ned_m, sp.vel_ned_m_s, sp.accel_ned_m_s2,
                           (uxy, uxy, sp.use_position_z), T)
        self._x_trk.leash(t, est.pos_ned_m, (uxy, uxy, sp.use_position_z))
        y_ex = float(self._yaw_trk.target_at(t)[0][0])
        self._yaw_trk.update(t, [y_ex + wrap_pi(sp.yaw_rad - y_ex)], [sp.yaw_rate_rad_s], [0.0],
                             (True,), T)
        arm = sp.arm
        if arm is not None and arm.kind != ArmTargetKind.NONE and arm.seq != self._arm_seq:
            self._arm_seq = arm.seq
            if arm.kind == ArmTargetKind.JOINTS:
                start = self._r_prof.eval(t) if self._arm_kind != ArmTargetKind.TIP else None
                if start is None:         # leaving tip mode: from the IK's joint reference
                    r0 = np.asarray(self._last_rd, float)
                    self._r_prof = SepticProfile(t, r0, np.array(arm.joint_rad, float), T)
                    yaw0 = _euler_of(self._Rd)[2]
                    trk = self._yaw_trk
                    trk.p = yaw0 + ((trk.p - yaw0 + math.pi) % (2.0 * math.pi) - math.pi)
                    trk.restart(t, [[yaw0], [0.0], [0.0], [0.0]], T)
                else:
                    self._r_prof = self._retarget(self._r_prof, t, np.array(arm.joint_rad, float))
                self._arm_kind = ArmTargetKind.JOINTS
            else:
                if arm.tip_ned_m is not None:
                    y_t = np.array(arm.tip_ned_m, float)
                else:                     # body offset from the CoM target, axes at this instant
                    y_t = self._x_trk.p + R @ np.array(arm.tip_frd_m, float)
                if self._arm_kind == ArmTargetKind.TIP and self._y_prof is not None:
                    self._y_prof = self._retarget(self._y_prof, t, y_t)
                else:                     # from the tip reference of the current joint reference
                    y0 = np.array(self.last_tip_target_ned_m, float)
                    if not np.any(y0):
                        y0 = np.asarray(est.pos_ned_m, float) + R @ tip_from_com_frd(
                            self.model_params, r)
                    self._y_prof = SepticProfile(t, y0, y_t, T)
                    law = self.prop2 if self.cfg.coupling else self.baseline
                    law.ik.start(R, np.asarray(self._last_rd, float), self.cfg.ik_elbow)
                self._arm_kind = ArmTargetKind.TIP

    def update(self, est: Estimate, sp: Setpoint,
               alloc: AllocatorStatus = NO_ALLOCATION_STATUS) -> Wrench:
        t = est.time_s
        self._dt = 0.0 if self._last_t is None else max(0.0, min(0.1, t - self._last_t))
        self._last_t = t
        r = np.array(est.joint_angle_rad[:2] if est.joint_angle_rad else (0.0, 0.0), float)
        rdot = np.array(est.joint_rate_rad_s[:2] if est.joint_rate_rad_s else (0.0, 0.0), float)
        if sp.kind == SetpointKind.IDLE:
            self.reset()
            self._last_t = t
            return Wrench(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0))
        if not all(map(math.isfinite, est.pos_ned_m + est.vel_ned_m_s + est.q_ned_frd
                       + est.omega_frd_rad_s + tuple(r) + tuple(rdot))):
            return self._restart(t)
        R = quat_to_matrix(est.q_ned_frd)
        if not hasattr(self, "_last_rd") or self._x_trk is None:
            self._last_rd = r.copy()
        if sp.kind != SetpointKind.POSITION:
            return self._attitude_mode(t, est, sp, R, r, rdot)
        omega = np.array(est.omega_frd_rad_s, float)
        x = np.array(est.pos_ned_m, float)
        v = np.array(est.vel_ned_m_s, float)
        self._targets(t, est, sp, R, r)
        xd = self._x_trk.eval(t)
        if self._arm_kind == ArmTargetKind.TIP:
            ref = HexarmReference(xd=xd, tip_d=self._y_prof.eval(t)[0:3])
        else:
            ref = HexarmReference(xd=xd, yaw_d=self._yaw_trk.eval(t)[0:3, 0],
                                  r_d=self._r_prof.eval(t)[0:3])
        if self._u is None:
            self._u = self.model_params.m * float(G_NED[2])
            self._udot = 0.0
        if self.cfg.coupling:
            self.model.evaluate_reduced(r)
            try:
                out = self.prop2.step(R, omega, x, v, r, rdot, self._u, self._udot, ref)
            except (ZeroDivisionError, ValueError, np.linalg.LinAlgError):
                return self._restart(t)          # alpha = 0 (free fall commanded): singular

            dt = self._dt
            # thrust over the coming step: mean of the extended state's polynomial
            u_out = self._u + self._udot * dt / 2.0 + out.uddot * dt * dt / 6.0
            self._u += self._udot * dt + 0.5 * out.uddot * dt * dt
            self._udot += out.uddot * dt
            umin, umax = self.cfg.thrust_min_n, self.max_thrust
            if self._u < umin or self._u > umax:
                self._u = min(umax, max(umin, self._u))
                self._udot = 0.0
            u_out = min(umax, max(umin, u_out))
            tau, tau_r, Rd, r_d = out.tau, out.tau_r, out.R_d, out.r_d
            ik = self.prop2.ik
            self.last_lyapunov_v = out.V
            self.last_lyapunov_vdot = out.Vdot
            self.last_error = {"e_x": out.e_x.copy(), "e_R": out.e_R.copy(), "e_r": out.e_r.copy(),
                               "e_u": self._u - out.u_d}
        else:
            x0, v0 = base_state_from_com(self.model_params, R, x, v, omega, r, rdot)
            try:
                out = self.baseline.step(R, omega, x0, v0, r, rdot, ref)
            except (ZeroDivisionError, ValueError, np.linalg.LinAlgError):
                return self._restart(t)
            u_out = min(self.max_thrust, max(self.cfg.thrust_min_n, out.u))
            self._u, self._udot = u_out, 0.0
            tau, tau_r, Rd, r_d = out.tau, out.tau_r, out.R_d, out.r_d
            ik = self.baseline.ik
            self.last_lyapunov_v = float("nan")
            self.last_lyapunov_vdot = float("nan")
            self.last_error = {"e_x": x - xd[0], "e_r": r - r_d}
        if out.r_d_dot is not None:      # the plant's joint friction along the reference
            tau_r = tau_r + self.joint_damping * out.r_d_dot
        if not (math.isfinite(u_out) and np.all(np.isfinite(tau)) and np.all(np.isfinite(tau_r))):
            return self._restart(t)      # a singular point of the law (alpha = 0, a half turn)
        self._Rd = Rd
        self._last_rd = np.asarray(r_d, float).copy()
        self.last_thrust_n = float(u_out)
        self.last_attitude_target = _euler_of(Rd)
        self.last_com_target_ned_m = tuple(float(a) for a in xd[0])
        self.last_joint_target_rad = (float(r_d[0]), float(r_d[1]))
        tipc = tip_from_com_frd(self.true_params, r)
        self.last_tip_ned_m = tuple(float(a) for a in x + R @ tipc)
        if self._arm_kind == ArmTargetKind.TIP:
            self.tip_clamped = ik.clamped
            self.last_clamp_reason = ik.clamp_reason
            ytgt = xd[0] + Rd @ tip_from_com_frd(self.model_params, r_d) if ik.clamped else \
                self._y_prof.eval(t)[0]
        else:
            self.tip_clamped = False
            ytgt = xd[0] + Rd @ tip_from_com_frd(self.model_params, r_d)
        self.last_tip_target_ned_m = tuple(float(a) for a in ytgt)
        self.last_joint_torque_nm = (float(tau_r[0]), float(tau_r[1]))
        return Wrench(t, (0.0, 0.0, -float(u_out)), tuple(float(a) for a in tau),
                      self.last_joint_torque_nm)

    def _restart(self, t: float) -> Wrench:
        """A non-finite estimate or law output: forget references and thrust state (the next
        good state restarts them) and send hover thrust with no torque this step."""
        self.reset()
        self._last_t = t
        u_hover = self.model_params.m * float(G_NED[2])
        return Wrench(t, (0.0, 0.0, -u_hover), (0.0, 0.0, 0.0), (0.0, 0.0))

    def _attitude_mode(self, t, est, sp, R, r, rdot) -> Wrench:
        """STABILIZE / ALT_HOLD: the baseline's attitude law on (roll, pitch, yaw) of the
        setpoint, thrust from the stick (or hover thrust), joints held with gravity compensation."""
        Rd = rot_z(sp.yaw_rad) @ rot_y(sp.pitch_rad) @ rot_x(sp.roll_rad)
        g = self.cfg.gains
        E = Rd.T @ R
        S = 0.5 * (E - E.T)
        e_R = np.array([S[2, 1], S[0, 2], S[1, 0]])
        omega = np.array(est.omega_frd_rad_s, float)
        tau = -g.k_R * e_R - g.kw_vec() * omega
        if sp.kind == SetpointKind.ATTITUDE:
            u = sp.thrust_norm * self.max_thrust
        else:
            m = self.model_params.m
            vz = est.vel_ned_m_s[2]
            u = m * (float(G_NED[2]) + g.k_v * (vz + sp.climb_rate_m_s)) / max(0.5, R[2, 2])
        u = min(self.max_thrust, max(0.0, u))
        self._u, self._udot = max(u, self.cfg.thrust_min_n), 0.0
        r_d = np.asarray(self._last_rd, float)
        gen = self.baseline._joint_gravity(r, R.T @ G_NED)
        tau_r = -g.k_r * (r - r_d) - g.k_rd * rdot - gen
        self._Rd = Rd
        self.last_thrust_n = float(u)
        self.last_attitude_target = (sp.roll_rad, sp.pitch_rad, sp.yaw_rad)
        self._x_trk = None         # position references restart from the state on return
        self.last_joint_torque_nm = (float(tau_r[0]), float(tau_r[1]))
        return Wrench(t, (0.0, 0.0, -float(u)), tuple(float(a) for a in tau),
                      self.last_joint_torque_nm)
