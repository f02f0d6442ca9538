"""Seed 002 §4.3, tilt-rotors: F = F_0(R, v^a) - T_c R Q(s_0) e_3, one thrust-vector law from
hover to cruise.

Frames: NED world, FRD body (the seed's frames: its I is NED, e_3 down). Q(s_0) = R_y(-s_0)
(tiltrotor.yaml: the rotors tilt about -y), so -T_c Q(s_0) e_3 = T_c (sin s_0, 0, -cos s_0) in
body axes: s_0 = 0 lifts straight up, s_0 = 90 deg pushes forward. Given the force the
translational loop asks for (m v-dot = m g e_3 + F, seed eq. 1),

    F_req = m a_d - m g e_3,

the law picks the attitude and (s_0, T_c) so that F_0(R_d, v^a) - T_c R_d Q(s_0) e_3 = F_req:

1. pitch: held where the wing lifts (§4.3 "kept at a constant value ... so as to best benefit
   from lift"): theta_w = k(V) (alpha_d + gamma), alpha_d the angle of attack at which the
   model's lift carries the lift-direction component of F_req, clipped to [TR_AOA_MIN,
   TR_AOA_MAX] (so the rotors carry the rest at low speed and the wing never goes near its
   stall), gamma the air-path angle, k a smooth ramp of the horizontal airspeed from 0 at
   0.3 AIRSPEED_MIN to 1 at AIRSPEED_MIN (no wing at hover nor in a vertical climb: level with
   s_0 = 0). s_0 cannot point the thrust
   backwards (s_0 >= 0), so when F_req needs a rearward thrust component (braking harder than
   the drag) the pitch rises to the multicopter pitch theta_mc that points the lift axis along
   it: theta = max(theta_w, theta_mc), clipped to Q_ANGLE_MAX and, as the wing flies (k), to
   gamma + TR_AOA_MAX (a wing pitched into its stall loses the lift the law counts on).
2. roll: s_0 turns the thrust only in the body x-z plane, so the lateral part of F_req comes from
   banking; the wing's lift banks with the body too, so the bank is computed from the whole F_req
   (in hover it is the multicopter's, in cruise the coordinated turn's tan(phi) = a_lat / g).
3. yaw: the sideslip kept small (§4.3) by heading into the air-relative velocity once the
   airspeed counts (ramp 0.3 -> 0.7 AIRSPEED_MIN); the setpoint's heading below.
4. s_0, T_c: the body-axes thrust the attitude leaves, R_d^T (F_req - F_0(R_d, v^a)), gives
   s_0 = atan2(F_x, -F_z) in [0, tilt_max] and T_c its length along Q(s_0) e_3, at least
   thrust_min (its lateral part, small, is dropped). F_0 depends on R_d (seed eq. 10's difficulty); with the pitch held
   the dependence is mild and a fixed-point iteration of three passes settles it, the first
   two also correcting alpha_d by the model's own force at R_d (Newton on the linear fit's
   slope) once the wing flies (k = 1), toward no body-z share left to the rotors (a downward
   one, beyond s_0 = 90 deg, is what the linear fit's over-predicted lift would leave).

Printed-formula notes: the seed writes the tilt-rotor force without the control-surface forces
(negligible, §4.3) and its Q(s_0) abstractly; the sign of Q's rotation is the airframe's
geometry (above), not the seed's. Eq. 1 (not printed in the extraction) is read as
m v-dot = m g e_3 + F, R-dot = R S(omega), as §3 defines the symbols.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from autopilot.control.tiltrotor.model import AeroModel
from sitl.geometry import rot_x, rot_y, rot_z

G = 9.80665
E3 = np.array([0.0, 0.0, 1.0])


def smoothstep(x: float) -> float:
    x = min(1.0, max(0.0, x))
    return x * x * (3.0 - 2.0 * x)


@dataclass(frozen=True)
class ThrustVectorLimits:
    v_min: float = 10.0             # AIRSPEED_MIN [m/s]: the wing counts from here
    aoa_min: float = math.radians(-3.0)
    aoa_max: float = math.radians(8.0)
    angle_max: float = math.radians(30.0)   # Q_ANGLE_MAX: roll and braking pitch
    tilt_max: float = math.radians(90.0)
    thrust_min: float = 0.0         # [N] T_c never below (the tilt stays defined; see solve)
    aero_ff: bool = True            # F_0 from the model (False: ignored, for comparisons)


@dataclass(frozen=True)
class ThrustVector:
    R_d: np.ndarray                 # desired attitude (FRD -> NED)
    roll: float
    pitch: float
    yaw: float
    tilt: float                     # s_0 [rad]
    thrust: float                   # T_c [N]
    force_frd: np.ndarray           # T_c (sin s_0, 0, -cos s_0)
    f0_frd: np.ndarray              # F_0(R_d, v^a) the law compensated
    aoa_target: float               # alpha_d (before the k(V) ramp)
    wing_weight: float              # k(V)


def air_path(v_air_ned) -> tuple[float, float, float]:
    """(|v^a|, horizontal speed, path angle gamma: positive climbing)."""
    vx, vy, vz = (float(v_air_ned[0]), float(v_air_ned[1]), float(v_air_ned[2]))
    vh = math.hypot(vx, vy)
    return math.sqrt(vh * vh + vz * vz), vh, math.atan2(-vz, vh) if vh > 1e-6 else 0.0


def lift_axis(v_air_ned) -> np.ndarray:
    """Upward unit vector perpendicular to v^a = V (cos(gamma) h, -sin(gamma)) in its vertical
    plane: (-sin(gamma) h, -cos(gamma)) (climbing, it leans back against the path)."""
    _, vh, gamma = air_path(v_air_ned)
    h = np.array([v_air_ned[0], v_air_ned[1], 0.0]) / vh if vh > 1e-6 else np.zeros(3)
    return np.array([-math.sin(gamma) * h[0], -math.sin(gamma) * h[1], -math.cos(gamma)])


def wing_pitch(model: AeroModel, f_req_ned, v_air_ned, lim: ThrustVectorLimits
               ) -> tuple[float, float, float]:
    """(theta_w, alpha_d, k): step 1's pitch that holds the wing at the AoA carrying the lift
    share of F_req (the model's lift curve linearised at alpha = 0)."""
    V, vh, gamma = air_path(v_air_ned)
    k = smoothstep((vh - 0.3 * lim.v_min) / (0.7 * lim.v_min))   # horizontal: not in a climb
    if k <= 0.0:
        return 0.0, 0.0, 0.0
    l_req = float(np.asarray(f_req_ned) @ lift_axis(v_air_ned))
    l0, dl = model.lift_curve(V)
    alpha = (l_req - l0) / dl if dl > 1e-9 else lim.aoa_max
    alpha = min(lim.aoa_max, max(lim.aoa_min, alpha))
    return k * (alpha + gamma), alpha, k


def solve(model: AeroModel, f_req_ned, v_air_ned, yaw: float, lim: ThrustVectorLimits,
          passes: int = 3) -> ThrustVector:
    """Steps 1-4 of the module docstring for one required force (NED, N)."""
    f_req = np.asarray(f_req_ned, float)
    v_air = np.asarray(v_air_ned, float)
    theta_w, alpha_d, k = wing_pitch(model, f_req, v_air, lim)
    # braking pitch: up to Q_ANGLE_MAX in hover, the wing's AoA limit once it flies
    _, _, gamma = air_path(v_air)
    theta_hi = min(lim.angle_max, k * (gamma + lim.aoa_max) + (1.0 - k) * lim.angle_max)
    Rz = rot_z(yaw)
    f_h = Rz.T @ f_req
    f0_ned = np.zeros(3)
    R_d = Rz
    theta = phi = 0.0
    dl = model.lift_curve(float(np.linalg.norm(v_air)))[1] if k >= 1.0 else 0.0
    for i in range(max(1, passes)):
        ft_h = f_h - Rz.T @ f0_ned                     # what the rotors must give (yaw frame)
        theta_mc = math.atan2(-ft_h[0], max(-ft_h[2], 0.0))
        theta = min(theta_hi, max(-lim.angle_max, max(theta_w, theta_mc)))
        u = rot_y(theta).T @ f_h
        phi = math.atan2(u[1], max(-u[2], 1e-6))
        phi = min(lim.angle_max, max(-lim.angle_max, phi))
        R_d = Rz @ rot_y(theta) @ rot_x(phi)
        if lim.aero_ff:
            f0_b, _ = model.wrench(R_d.T @ v_air)
            f0_ned = R_d @ f0_b
            if dl > 1e-9 and theta == theta_w and i < passes - 1:
                # the wing flies this pitch: correct the linear fit with the model's own force
                # at R_d (its nonlinear terms, the tail, a bank) so that what is left to the
                # rotors has no body-z component (rz > 0, down, is beyond s_0 = 90 deg; rz < 0
                # is lift the wing can take): the rotors push along x, the wing the rest
                rz = float((f_req - f0_ned) @ R_d[:, 2])
                a_new = alpha_d - rz / dl
                a_new = min(lim.aoa_max, max(lim.aoa_min, a_new))
                theta_w += a_new - alpha_d
                alpha_d = a_new
    fb = R_d.T @ (f_req - f0_ned)
    s0 = math.atan2(fb[0], -fb[2])
    s0 = min(lim.tilt_max, max(0.0, s0))
    # T_c >= thrust_min: a zero thrust has no direction, and the allocation slews the tilt to
    # the wrench's direction; braking beyond the drag (fb_x < 0, s_0 clipped to 0) must turn
    # the rotors up (ArduPlane's back transition) even while the wing still carries the weight
    thrust = max(lim.thrust_min, fb[0] * math.sin(s0) - fb[2] * math.cos(s0))
    force = thrust * np.array([math.sin(s0), 0.0, -math.cos(s0)])
    return ThrustVector(R_d, phi, theta, yaw, s0, thrust, force, R_d.T @ f0_ned, alpha_d, k)
