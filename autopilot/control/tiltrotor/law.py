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
    """Steps 1-4 of the module docstring for one required force (NED, N). (Plain floats
    inside: R_d = R_z(yaw) R_y(theta) R_x(phi) written out, the model through wrench_xyz.)"""
    f_req = np.asarray(f_req_ned, float)
    v_air = np.asarray(v_air_ned, float)
    theta_w, alpha_d, k = wing_pitch(model, f_req, v_air, lim)
    # braking pitch: up to Q_ANGLE_MAX in hover, the wing's AoA limit once it flies
    V, _, gamma = air_path(v_air)
    theta_hi = min(lim.angle_max, k * (gamma + lim.aoa_max) + (1.0 - k) * lim.angle_max)
    fx, fy, fz = f_req.tolist()
    vx, vy, vz = v_air.tolist()
    cz, sz = math.cos(yaw), math.sin(yaw)
    h0, h1, h2 = cz * fx + sz * fy, -sz * fx + cz * fy, fz          # f_h = R_z^T f_req
    g0 = g1 = g2 = 0.0                                              # F_0 in NED
    R = ((cz, -sz, 0.0), (sz, cz, 0.0), (0.0, 0.0, 1.0))
    theta = phi = 0.0
    dl = model.lift_curve(V)[1] if k >= 1.0 else 0.0
    amax = lim.angle_max
    for i in range(max(1, passes)):
        # what the rotors must give, in the yaw frame: f_h - R_z^T F_0
        e0 = h0 - (cz * g0 + sz * g1)
        e2 = h2 - g2
        theta_mc = math.atan2(-e0, max(-e2, 0.0))
        theta = min(theta_hi, max(-amax, max(theta_w, theta_mc)))
        ct, st = math.cos(theta), math.sin(theta)
        u1, u2 = h1, st * h0 + ct * h2                              # R_y(theta)^T f_h
        phi = math.atan2(u1, max(-u2, 1e-6))
        phi = min(amax, max(-amax, phi))
        cp, sp = math.cos(phi), math.sin(phi)
        R = ((cz * ct, cz * st * sp - sz * cp, cz * st * cp + sz * sp),
             (sz * ct, sz * st * sp + cz * cp, sz * st * cp - cz * sp),
             (-st, ct * sp, ct * cp))
        if lim.aero_ff:
            (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
            (b0, b1, b2), _ = model.wrench_xyz(r00 * vx + r10 * vy + r20 * vz,
                                               r01 * vx + r11 * vy + r21 * vz,
                                               r02 * vx + r12 * vy + r22 * vz)
            g0 = r00 * b0 + r01 * b1 + r02 * b2
            g1 = r10 * b0 + r11 * b1 + r12 * b2
            g2 = r20 * b0 + r21 * b1 + r22 * b2
            if dl > 1e-9 and theta == theta_w and i < passes - 1:
                # the wing flies this pitch: correct the linear fit with the model's own force
                # at R_d (its nonlinear terms, the tail, a bank) so that what is left to the
                # rotors has no body-z component (rz > 0, down, is beyond s_0 = 90 deg; rz < 0
                # is lift the wing can take): the rotors push along x, the wing the rest
                rz = (fx - g0) * r02 + (fy - g1) * r12 + (fz - g2) * r22
                a_new = alpha_d - rz / dl
                a_new = min(lim.aoa_max, max(lim.aoa_min, a_new))
                theta_w += a_new - alpha_d
                alpha_d = a_new
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R
    d0, d1, d2 = fx - g0, fy - g1, fz - g2
    fb0 = r00 * d0 + r10 * d1 + r20 * d2                            # R_d^T (F_req - F_0)
    fb2 = r02 * d0 + r12 * d1 + r22 * d2
    s0 = math.atan2(fb0, -fb2)
    s0 = min(lim.tilt_max, max(0.0, s0))
    # T_c >= thrust_min: a zero thrust has no direction, and the allocation slews the tilt to
    # the wrench's direction; braking beyond the drag (fb_x < 0, s_0 clipped to 0) must turn
    # the rotors up (ArduPlane's back transition) even while the wing still carries the weight
    thrust = max(lim.thrust_min, fb0 * math.sin(s0) - fb2 * math.cos(s0))
    force = np.array((thrust * math.sin(s0), 0.0, thrust * -math.cos(s0)))
    f0_frd = np.array((r00 * g0 + r10 * g1 + r20 * g2, r01 * g0 + r11 * g1 + r21 * g2,
                       r02 * g0 + r12 * g1 + r22 * g2))
    return ThrustVector(np.array(R), phi, theta, yaw, s0, thrust, force, f0_frd, alpha_d, k)
