"""OS4 Lyapunov attitude law (seed 003, eq. 13-16).

Seed eq. 13: V = 1/2 [(phi-phi_d)^2 + phi'^2 + (theta-theta_d)^2 + theta'^2 + (psi-psi_d)^2 + psi'^2].
For a symmetric cross (Ix = Iy) the gyroscopic and rotor-inertia terms of eq. 12 cancel in
dV/dt (eq. 14), and eq. 15 makes dV/dt = -(l k1/Ix) phi'^2 - (l k2/Iy) theta'^2 - (k3/Iz) psi'^2
(eq. 16), negative semi-definite; LaSalle gives asymptotic stability.

Eq. 13 weighs the angle errors by 1, which makes the closed loop phi'' = -(phi-phi_d) - ... a
1 rad/s oscillator: far too slow to fly a position loop on. We weigh them by kp
(V = 1/2 sum(kp e^2 + rate^2)); the same derivation then gives
    U2 = -(Ix/l) kp_rp e_phi - k1 phi',   U3 = -(Iy/l) kp_rp e_theta - k2 theta',
    U4 = -Iz kp_y e_psi - k3 (psi' - psi'_d)
and kp = 1 is the seed's law exactly. Body torques: tau = (l U2, l U3, U4) (eq. 4/5).
The seed's frame is z-up; written in FRD with ZYX Euler angles the law keeps its form
(eq. 5 has the same structure in any right-handed body frame).
"""
from __future__ import annotations

from dataclasses import dataclass

from sitl.geometry import euler_rates, quat_to_euler, wrap_pi


@dataclass(frozen=True, slots=True)
class Os4AttitudeGains:
    kp_rp: float     # OS4_ATT_KP_RP
    kp_y: float      # OS4_ATT_KP_Y
    k1: float        # OS4_ATT_K1
    k2: float        # OS4_ATT_K2
    k3: float        # OS4_ATT_K3


def os4_attitude_torque(q_ned_frd, omega_frd, roll_d: float, pitch_d: float, yaw_d: float,
                        yaw_rate_d: float, inertia, arm_length_m: float,
                        g: Os4AttitudeGains) -> tuple[float, float, float]:
    """Body torque (FRD, N m) of eq. 15 for the attitude target (roll_d, pitch_d, yaw_d)."""
    roll, pitch, yaw = quat_to_euler(q_ned_frd)
    droll, dpitch, dyaw = euler_rates(roll, pitch, *omega_frd)
    ix, iy, iz = inertia
    l = arm_length_m
    u2 = -(ix / l) * g.kp_rp * (roll - roll_d) - g.k1 * droll
    u3 = -(iy / l) * g.kp_rp * (pitch - pitch_d) - g.k2 * dpitch
    u4 = -iz * g.kp_y * wrap_pi(yaw - yaw_d) - g.k3 * (dyaw - yaw_rate_d)
    return l * u2, l * u3, u4


def os4_lyapunov(q_ned_frd, omega_frd, roll_d: float, pitch_d: float, yaw_d: float,
                 kp_rp: float = 1.0, kp_y: float = 1.0) -> float:
    """V of eq. 13 (with the kp weights; kp = 1 is the seed's function)."""
    roll, pitch, yaw = quat_to_euler(q_ned_frd)
    dr, dp, dy = euler_rates(roll, pitch, *omega_frd)
    return 0.5 * (kp_rp * (roll - roll_d) ** 2 + dr * dr + kp_rp * (pitch - pitch_d) ** 2
                  + dp * dp + kp_y * wrap_pi(yaw - yaw_d) ** 2 + dy * dy)
