"""Geometry shared by both processes: gravity, finiteness, quaternions, rotations, angles.

Conventions (the whole tree's): world NED, body FRD; a quaternion is q = (w, x, y, z), unit,
Hamilton product, and q_ned_frd rotates FRD vectors into NED: v_ned = R(q) v_frd, with R the
usual rotation matrix of q. Euler angles are ZYX (yaw, then pitch, then roll), as ArduPilot's
and MAVLink's ATTITUDE.

The quaternion and vector functions take and return plain floats and tuples: they run in the
control and physics hot paths, where numpy costs about ten times as much on 3-vectors. The
matrix helpers (`rot_x`, `skew`, `quat_to_matrix`, ...) return numpy arrays for set-up code.
"""
from __future__ import annotations

import math

import numpy as np

G = 9.80665                     # standard gravity [m/s^2] (ISO 80000-3; ArduPilot GRAVITY_MSS)

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]

Q_IDENTITY: Quat = (1.0, 0.0, 0.0, 0.0)


# -- finiteness -----------------------------------------------------------------------------------
def finite(*values) -> bool:
    """True when every value is a real number (int or float) and finite: the check for numbers
    that arrive from the network or a file before they reach stored state."""
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def finite3(v) -> bool:
    """True when the 3 components of v are finite (no NaN, no inf); hot-path form, any sequence."""
    s = v[0] + v[1] + v[2]
    return s - s == 0.0         # NaN and +-inf give NaN


# -- angles -------------------------------------------------------------------------------------
def wrap_pi(a):
    """Angle wrapped to [-pi, pi); works on floats and numpy arrays."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# -- quaternions --------------------------------------------------------------------------------
def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b (apply b first, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_conj(q: Quat) -> Quat:
    """Conjugate (the inverse of a unit quaternion)."""
    w, x, y, z = q
    return (w, -x, -y, -z)


def quat_normalize(q: Quat) -> Quat:
    """Unit quaternion with w >= 0 (canonical sign); identity when q is zero or not finite."""
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 1e-12:                 # also catches NaN
        return Q_IDENTITY
    if w < 0.0:
        n = -n
    return (w / n, x / n, y / n, z / n)


def quat_from_axis_angle(axis: Vec3, angle_rad: float) -> Quat:
    """Rotation by angle_rad about `axis` (any length; identity for a zero axis)."""
    ax, ay, az = axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n < 1e-12:
        return Q_IDENTITY
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), ax * s, ay * s, az * s)


def quat_angle_between(a: Quat, b: Quat) -> float:
    """Smallest rotation angle [rad] taking attitude a to attitude b (sign-invariant)."""
    d = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
    na = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2 + a[3] ** 2)
    nb = math.sqrt(b[0] ** 2 + b[1] ** 2 + b[2] ** 2 + b[3] ** 2)
    c = d / (na * nb) if na > 0.0 and nb > 0.0 else 1.0
    return 2.0 * math.acos(min(1.0, c))


def rotate_frd_to_ned(q: Quat, v: Vec3) -> Vec3:
    """R(q) v: a body FRD vector expressed in NED (q = q_ned_frd, unit)."""
    w, x, y, z = q
    vx, vy, vz = v
    return ((1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - w * z) * vy + 2 * (x * z + w * y) * vz,
            2 * (x * y + w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - w * x) * vz,
            2 * (x * z - w * y) * vx + 2 * (y * z + w * x) * vy + (1 - 2 * (x * x + y * y)) * vz)


def rotate_ned_to_frd(q: Quat, v: Vec3) -> Vec3:
    """R(q)^T v: an NED vector expressed in body FRD (q = q_ned_frd, unit)."""
    w, x, y, z = q
    vx, vy, vz = v
    return ((1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz,
            2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz,
            2 * (x * z + w * y) * vx + 2 * (y * z - w * x) * vy + (1 - 2 * (x * x + y * y)) * vz)


def quat_to_rot(w: float, x: float, y: float, z: float) -> tuple[float, ...]:
    """R of the unit quaternion (w, x, y, z), row major, as 9 plain floats: v_ned = R v_frd."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
            2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
            2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))


def quat_to_matrix(q: Quat) -> np.ndarray:
    """3x3 rotation matrix R(q) (numpy): v_ned = R @ v_frd."""
    return np.array(quat_to_rot(*q)).reshape(3, 3)


def quat_from_matrix(r) -> Quat:
    """Unit quaternion (w >= 0) of a 3x3 rotation matrix (Shepperd's method: the largest of
    w, x, y, z is found first, so no division by a small number)."""
    r00, r01, r02 = float(r[0][0]), float(r[0][1]), float(r[0][2])
    r10, r11, r12 = float(r[1][0]), float(r[1][1]), float(r[1][2])
    r20, r21, r22 = float(r[2][0]), float(r[2][1]), float(r[2][2])
    tr = r00 + r11 + r22
    if tr >= r00 and tr >= r11 and tr >= r22:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + tr))
        q = (0.25 * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s)
    elif r00 >= r11 and r00 >= r22:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r00 - r11 - r22))
        q = ((r21 - r12) / s, 0.25 * s, (r01 + r10) / s, (r02 + r20) / s)
    elif r11 >= r22:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r11 - r00 - r22))
        q = ((r02 - r20) / s, (r01 + r10) / s, 0.25 * s, (r12 + r21) / s)
    else:
        s = 2.0 * math.sqrt(max(0.0, 1.0 + r22 - r00 - r11))
        q = ((r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25 * s)
    return quat_normalize(q)


# -- Euler angles (ZYX) -------------------------------------------------------------------------
def quat_to_euler(q: Quat) -> Vec3:
    """(roll, pitch, yaw) ZYX Euler angles [rad] of q_ned_frd; pitch in [-pi/2, pi/2]."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_to_euler_array(q: np.ndarray) -> np.ndarray:
    """`quat_to_euler` of each row of an (N, 4) array: (N, 3) roll, pitch, yaw [rad]."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=1)


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    """q_ned_frd of ZYX Euler angles [rad]: q = q_z(yaw) q_y(pitch) q_x(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)


def euler_rates(roll: float, pitch: float, p: float, q: float, r: float) -> Vec3:
    """ZYX Euler-angle rates from body rates (p, q, r) [rad/s] (the x8, x10, x12 of OS4 eq. 11);
    cos(pitch) is held away from 0 at the gimbal lock."""
    sr, cr = math.sin(roll), math.cos(roll)
    cp = math.cos(pitch)
    if abs(cp) < 1e-3:
        cp = 1e-3 if cp >= 0 else -1e-3
    tp = math.sin(pitch) / cp
    t = q * sr + r * cr
    return p + t * tp, q * cr - r * sr, t / cp


# -- rotation matrices (numpy, set-up code) -----------------------------------------------------
def rot_x(a: float) -> np.ndarray:
    """Rotation by a [rad] about x (active: rot_x(a) @ v turns v by a)."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(a: float) -> np.ndarray:
    """Rotation by a [rad] about y."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(a: float) -> np.ndarray:
    """Rotation by a [rad] about z."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(v) -> np.ndarray:
    """The cross-product matrix [v]x (hat map): skew(v) @ u = v x u."""
    x, y, z = float(v[0]), float(v[1]), float(v[2])
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
