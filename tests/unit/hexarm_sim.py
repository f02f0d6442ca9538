"""Test helper: the hexarm in closed loop offline — an in-process MuJoCo plant (hexarm_mjcf),
truth state converted to the CoM estimate the SITL gives (seed eq. 5-8), ideal actuators (the
wrench and joint torques applied as such), the controller called at `rate_hz` with the physics
at 1 kHz (RK4) in between."""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import mujoco
import numpy as np

from autopilot.control.hexarm.controller import HexarmConfig, HexarmController
from autopilot.control.hexarm.ik import planar_ik
from autopilot.control.hexarm.model import (ArmModelParams, base_state_from_com,
                                            com_state_from_base, tip_from_com_frd)
from autopilot.control.hexarm.reference import SepticProfile
from autopilot.types import ArmTarget, ArmTargetKind, Estimate, Setpoint, SetpointKind
from sitl.geometry import quat_from_matrix
from tests.unit.hexarm_mjcf import apply_inputs, build_model, get_state, set_state

# the notes' 3-D manoeuvre (HEXARM_NOTES 1.9), written z-up there, NED here (x, -y, -z)
X0 = np.zeros(3)
XF = np.array([1.8, -0.9, 0.0])
D0 = np.array([0.1, 0.0, 0.40])
DF = np.array([0.0, -0.45, -0.05])


@dataclass
class Run:
    t: np.ndarray
    com_err: np.ndarray
    tip_err: np.ndarray
    V: np.ndarray
    Vdot: np.ndarray
    u: np.ndarray
    tau: np.ndarray
    tau_r: np.ndarray
    r: np.ndarray
    r_d: np.ndarray
    tip_from_base_end: float
    cost_us: np.ndarray
    extra: dict = field(default_factory=dict)

    def summary(self) -> str:
        rms = lambda a: float(np.sqrt(np.mean(a ** 2)))
        return (f"CoM max {self.com_err.max() * 1e3:.3f} rms {rms(self.com_err) * 1e3:.3f} mm, "
                f"tip max {self.tip_err.max() * 1e3:.3f} rms {rms(self.tip_err) * 1e3:.3f} mm, "
                f"end CoM {self.com_err[-1] * 1e3:.3f} tip {self.tip_err[-1] * 1e3:.3f} mm, "
                f"tip-base {self.tip_from_base_end:.3f} m, median cost {np.median(self.cost_us):.0f} us")


def hanging_forward_joints(p: ArmModelParams, d_frd) -> np.ndarray:
    """The elbow-down (r2 < 0) joint angles that put the tip at d_frd (x-z) from the CoM."""
    L1, L2 = p.virtual_lengths()
    s0 = np.asarray(p.shoulder_frd) * p.m0 / p.m
    sols = planar_ik(L1, L2, d_frd[0] - s0[0], d_frd[2] - s0[2])
    return np.array([s for s in sols if s[1] < 0][0])


def simulate(plant: ArmModelParams, cfg: HexarmConfig, setpoint_at, duration: float,
             r0, x0=X0, yaw0: float = 0.0, rate_hz: float = 1000.0, tip_ref=None,
             model_params: ArmModelParams | None = None, record_inputs: bool = False) -> Run:
    """setpoint_at(t) -> Setpoint. tip_ref(t) -> the tip target the error is measured against
    (None: the controller's `last_tip_target_ned_m`)."""
    m, d = build_model(plant)
    c, s = np.cos(yaw0), np.sin(yaw0)
    R0 = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    r0 = np.asarray(r0, float)
    xb, vb = base_state_from_com(plant, R0, x0, np.zeros(3), np.zeros(3), r0, np.zeros(2))
    set_state(m, d, R0, xb, vb, np.zeros(3), r0, np.zeros(2))
    ctl = HexarmController(None, cfg, model_params=model_params or plant)
    ctl.max_thrust = 60.0
    nsub = int(round(1.0 / rate_hz / m.opt.timestep))
    dt = nsub * m.opt.timestep
    n = int(round(duration / dt))
    rec = {k: [] for k in ("t", "ce", "te", "V", "Vd", "u", "tau", "taur", "r", "rd", "cost")}
    inputs = []
    for k in range(n):
        t = k * dt
        R, xb, vb, om, r, rd = get_state(m, d)
        x, v = com_state_from_base(plant, R, xb, vb, om, r, rd)
        est = Estimate(time_s=t, pos_ned_m=tuple(x), vel_ned_m_s=tuple(v),
                       q_ned_frd=quat_from_matrix(R), omega_frd_rad_s=tuple(om),
                       joint_angle_rad=tuple(r), joint_rate_rad_s=tuple(rd))
        sp = setpoint_at(t)
        if record_inputs:
            inputs.append((est, sp))
        c0 = time.perf_counter()
        w = ctl.update(est, sp)
        rec["cost"].append((time.perf_counter() - c0) * 1e6)
        tip = x + R @ tip_from_com_frd(plant, r)
        ytgt = np.asarray(tip_ref(t) if tip_ref is not None else ctl.last_tip_target_ned_m)
        rec["t"].append(t)
        rec["ce"].append(np.linalg.norm(x - np.asarray(ctl.last_com_target_ned_m)))
        rec["te"].append(np.linalg.norm(tip - ytgt))
        rec["V"].append(ctl.last_lyapunov_v)
        rec["Vd"].append(ctl.last_lyapunov_vdot)
        rec["u"].append(-w.force_frd_n[2])
        rec["tau"].append(w.torque_frd_nm)
        rec["taur"].append(w.joint_torque_nm)
        rec["r"].append(r)
        rec["rd"].append(ctl.last_joint_target_rad)
        apply_inputs(m, d, -w.force_frd_n[2], w.torque_frd_nm, w.joint_torque_nm)
        for _ in range(nsub):
            mujoco.mj_step(m, d)
    R, xb, vb, om, r, rd = get_state(m, d)
    from autopilot.control.hexarm.model import tip_frd
    a = {k: np.array(v_) for k, v_ in rec.items()}
    return Run(a["t"], a["ce"], a["te"], a["V"], a["Vd"], a["u"], a["tau"], a["taur"], a["r"],
               a["rd"], float(np.linalg.norm(tip_frd(plant, r))), a["cost"],
               {"ctl": ctl, "inputs": inputs})


def manoeuvre_setpoint(T: float = 2.0):
    """The 3-D reaching manoeuvre as target steps at t = 0 (CoM and tip, ARM_MOVE_T = T)."""
    sp = Setpoint(time_s=0.0, kind=SetpointKind.POSITION, pos_ned_m=tuple(XF), yaw_rad=0.0,
                  arm=ArmTarget(ArmTargetKind.TIP, tip_ned_m=tuple(XF + DF), seq=1))
    return lambda t: sp


def manoeuvre_tip_ref(T: float = 2.0):
    px = SepticProfile(0.0, X0 + D0, XF + DF, T)
    return lambda t: px.eval(t)[0]
