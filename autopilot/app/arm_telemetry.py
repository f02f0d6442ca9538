"""The arm's state for telemetry (issue #10): `ArmTelemetrySource` keeps the pipeline's last
frame, estimate, setpoint and wrench of an airframe with an arm and builds, on demand (at the
telemetry rate, not per step), the `ArmTelemetry` the arm component streams as NAMED_VALUE_FLOAT
(autopilot/mavlink/arm_component.py).

With the hexarm's controller (`autopilot.control.hexarm.controller.HexarmController`) it reads
its telemetry attributes (ARM_INTERFACE.md): last_joint_target_rad, last_tip_ned_m,
last_tip_target_ned_m, last_com_target_ned_m, last_lyapunov_v / _vdot, last_thrust_n,
tip_clamped / last_clamp_reason. With another controller (an arm airframe flown by a controller
that leaves the arm limp, as the plumbing tests do) only the joints, their torques and TIP_DIST.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.control.hexarm.controller import HexarmController
from autopilot.control.hexarm.model import ArmModelParams, tip_frd
from autopilot.types import ArmTargetKind, SetpointKind
from autopilot.vehicle_api import ArmTelemetry


def _vec(v):
    return tuple(float(x) for x in v)


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


class ArmTelemetrySource:
    def __init__(self, controller, airframe):
        self.ctl = controller if isinstance(controller, HexarmController) else None
        self.params = ArmModelParams.from_airframe(airframe)
        self.frame = self.est = self.sp = self.wrench = None

    def note(self, frame, est, sp, wrench) -> None:
        """Per step: keep references (no work)."""
        self.frame, self.est, self.sp, self.wrench = frame, est, sp, wrench

    def clamp(self) -> tuple[bool, str]:
        """(the tip target was clamped to the workspace, why)."""
        if self.ctl is None:
            return False, ""
        return bool(self.ctl.tip_clamped), str(self.ctl.last_clamp_reason or "")

    def tip_dist(self, r) -> float | None:
        """|tip - base centre| [m] at joint angles r (seed 001 eq. 26-28, model.tip_frd)."""
        if len(r) < 2:
            return None
        return float(np.linalg.norm(tip_frd(self.params, np.asarray(r[:2], float))))

    def __call__(self) -> ArmTelemetry | None:
        est, sp, wr, ctl = self.est, self.sp, self.wrench, self.ctl
        if est is None:
            return None
        r = tuple(est.joint_angle_rad)
        applied = tuple(self.frame.joint_torque_nm) if self.frame is not None else ()
        flying = ctl is not None and sp is not None and sp.kind != SetpointKind.IDLE
        tip_mode = flying and sp.arm is not None and sp.arm.kind == ArmTargetKind.TIP
        return ArmTelemetry(
            time_s=est.time_s, joint_rad=r, joint_rate_rad_s=tuple(est.joint_rate_rad_s),
            joint_torque_nm=applied or (tuple(wr.joint_torque_nm) if wr is not None else ()),
            joint_target_rad=_vec(ctl.last_joint_target_rad) if flying else None,
            tip_ned_m=_vec(ctl.last_tip_ned_m) if flying else None,
            tip_target_ned_m=_vec(ctl.last_tip_target_ned_m) if tip_mode else None,
            tip_dist_m=self.tip_dist(r),
            lyapunov_v=_num(ctl.last_lyapunov_v) if flying else None,
            lyapunov_vdot=_num(ctl.last_lyapunov_vdot) if flying else None,
            com_target_ned_m=_vec(ctl.last_com_target_ned_m) if flying else None,
            thrust_n=_num(ctl.last_thrust_n) if flying else None,
            torque_frd_nm=_vec(wr.torque_frd_nm) if flying and wr is not None else None)
