"""Position loop by thrust vectoring (seed 002 Sec. 4.1, eq. 6-8) with OS4 height control
(seed 003 eq. 17-18) on the vertical axis.

World NED, e3 = down. Seed 002 eq. 6: m p~'' = m g e3 + F0 - m p_r'' - T_c R e3. Choosing the
commanded acceleration a = p_r'' - beta/m (beta a second-order linear law, here a P-PI cascade
horizontally and eq. 18's k4/k5 law vertically) and eq. 7 gives the thrust vector
    T_c R e3 = m (g e3 - a) + F0          (eq. 7)
whose direction is the desired body z axis (R e3)_d (eq. 8). Its magnitude is taken from OS4's
eq. 17 with the *current* attitude, U1 = m (g - a_d) / (cos phi cos theta), so the height loop is
exactly linearised (eq. 18) while the vehicle tilts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sitl.geometry import G, quat_to_euler


@dataclass(frozen=True, slots=True)
class PositionGains:
    pos_xy_p: float        # PSC_POSXY_P [1/s]
    vel_xy_p: float        # PSC_VELXY_P [1/s]
    vel_xy_i: float        # PSC_VELXY_I [1/s^2]
    vel_xy_imax: float     # [m/s^2]
    k4: float              # OS4_ALT_K4 [1/s^2]
    k5: float              # OS4_ALT_K5 [1/s]
    vel_z_i: float         # PSC_VELZ_I [1/s^2]
    acc_z_imax: float      # [m/s^2]
    speed_xy_max: float    # [m/s]
    accel_xy_max: float    # [m/s^2]
    angle_max: float       # [rad]


@dataclass(slots=True)
class PositionState:
    """Explicit controller state: the integrators (anti-windup frozen on saturation)."""
    i_x: float = 0.0
    i_y: float = 0.0
    i_z: float = 0.0

    def reset(self) -> None:
        self.i_x = self.i_y = self.i_z = 0.0


def commanded_accel(pos, vel, sp_pos, sp_vel, sp_acc, use_xy_pos: bool, use_z_pos: bool,
                    g: PositionGains, st: PositionState, dt: float,
                    freeze_integrators: bool) -> tuple[float, float, float]:
    """NED acceleration command a = p_r'' - beta/m (seed 002 eq. 7's right-hand side)."""
    # horizontal: P on position -> velocity command (limited), PI on velocity -> accel
    if use_xy_pos:
        vx = sp_vel[0] + g.pos_xy_p * (sp_pos[0] - pos[0])
        vy = sp_vel[1] + g.pos_xy_p * (sp_pos[1] - pos[1])
    else:
        vx, vy = sp_vel[0], sp_vel[1]
    vn = math.hypot(vx, vy)
    if vn > g.speed_xy_max:
        vx *= g.speed_xy_max / vn
        vy *= g.speed_xy_max / vn
    ex, ey = vx - vel[0], vy - vel[1]
    if not freeze_integrators and dt > 0:
        st.i_x = _clamp(st.i_x + g.vel_xy_i * ex * dt, g.vel_xy_imax)
        st.i_y = _clamp(st.i_y + g.vel_xy_i * ey * dt, g.vel_xy_imax)
    ax = sp_acc[0] + g.vel_xy_p * ex + st.i_x
    ay = sp_acc[1] + g.vel_xy_p * ey + st.i_y
    an = math.hypot(ax, ay)
    if an > g.accel_xy_max:
        ax *= g.accel_xy_max / an
        ay *= g.accel_xy_max / an
    # vertical: OS4 eq. 18, U1hat = -k4 (z - z_d) - k5 (z' - z_d') (+ integrator for model error)
    ez = (sp_pos[2] - pos[2]) if use_z_pos else 0.0
    evz = sp_vel[2] - vel[2]
    if not freeze_integrators and dt > 0:
        st.i_z = _clamp(st.i_z + g.vel_z_i * (evz + (g.k4 / max(g.k5, 1e-6)) * ez) * dt,
                        g.acc_z_imax)
    az = sp_acc[2] + g.k4 * ez + g.k5 * evz + st.i_z
    return ax, ay, az


def thrust_vector(accel_ned, yaw_d: float, q_ned_frd, mass_kg: float, angle_max: float,
                  max_thrust_n: float, drag_ned_n=(0.0, 0.0, 0.0)) -> tuple[float, float, float, bool]:
    """(roll_d, pitch_d, thrust_n, tilt_limited) from a commanded NED acceleration.

    Direction: eq. 8, (R e3)_d = (m g e3 + F0 - m a)/|...|, F0 = the modelled body drag.
    The lean is limited to angle_max by shortening the horizontal part (height has priority).
    Magnitude: eq. 17 with the current attitude, T = m (g - a_z) / (cos phi cos theta).
    """
    tx = -accel_ned[0] + drag_ned_n[0] / mass_kg
    ty = -accel_ned[1] + drag_ned_n[1] / mass_kg
    tz = G - accel_ned[2] + drag_ned_n[2] / mass_kg
    if tz < 0.1 * G:          # never command a thrust that points up (denominator of eq. 8)
        tz = 0.1 * G
    limited = False
    th = math.hypot(tx, ty)
    hmax = tz * math.tan(angle_max)
    if th > hmax:
        tx *= hmax / th
        ty *= hmax / th
        limited = True
    n = math.sqrt(tx * tx + ty * ty + tz * tz)
    zx, zy, zz = tx / n, ty / n, tz / n
    cy, sy = math.cos(yaw_d), math.sin(yaw_d)
    u = cy * zx + sy * zy          # = sin(theta) cos(phi)
    v = -sy * zx + cy * zy         # = -sin(phi)
    roll_d = -math.asin(max(-1.0, min(1.0, v)))
    pitch_d = math.atan2(u, zz)
    roll, pitch, _ = quat_to_euler(q_ned_frd)
    c = math.cos(roll) * math.cos(pitch)
    cmin = math.cos(min(angle_max + 0.2, 1.3))
    if c < cmin:
        c = cmin
    thrust = mass_kg * tz / c
    if thrust > max_thrust_n:
        thrust = max_thrust_n
        limited = True
    return roll_d, pitch_d, thrust, limited


def body_drag_ned(q_ned_frd, vel_ned, coeff_frd) -> tuple[float, float, float]:
    """F0 of seed 002 eq. 7: quadratic drag per body axis, -c v|v| in FRD, rotated to NED
    (ground velocity: the controller does not know the wind)."""
    w, x, y, z = q_ned_frd
    vn, ve, vd = vel_ned
    # R^T v (NED -> FRD)
    u = (1 - 2 * (y * y + z * z)) * vn + 2 * (x * y + w * z) * ve + 2 * (x * z - w * y) * vd
    v = 2 * (x * y - w * z) * vn + (1 - 2 * (x * x + z * z)) * ve + 2 * (y * z + w * x) * vd
    s = 2 * (x * z + w * y) * vn + 2 * (y * z - w * x) * ve + (1 - 2 * (x * x + y * y)) * vd
    cx, cy, cz = coeff_frd
    fx, fy, fz = -cx * u * abs(u), -cy * v * abs(v), -cz * s * abs(s)
    return ((1 - 2 * (y * y + z * z)) * fx + 2 * (x * y - w * z) * fy + 2 * (x * z + w * y) * fz,
            2 * (x * y + w * z) * fx + (1 - 2 * (x * x + z * z)) * fy + 2 * (y * z - w * x) * fz,
            2 * (x * z - w * y) * fx + 2 * (y * z + w * x) * fy + (1 - 2 * (x * x + y * y)) * fz)


def _clamp(v: float, lim: float) -> float:
    return lim if v > lim else -lim if v < -lim else v
