"""Small float-only quaternion helpers (w, x, y, z; q_ned_frd rotates FRD vectors into NED).

Used for initialisation, tests, diagnostics and the full-pose control and commander; the
estimator's per-frame path inlines its math.
Euler conversions live in `autopilot.control.attitude_math` (quat_to_euler, euler_to_quat).
"""
from __future__ import annotations

import math

Quat = tuple[float, float, float, float]


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product a * b (apply b first, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_conj(q: Quat) -> Quat:
    w, x, y, z = q
    return (w, -x, -y, -z)


def quat_normalize(q: Quat) -> Quat:
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if not n > 1e-12:                 # also catches NaN
        return (1.0, 0.0, 0.0, 0.0)
    if w < 0.0:                       # canonical sign (w >= 0)
        n = -n
    return (w / n, x / n, y / n, z / n)


def quat_from_axis_angle(axis: tuple[float, float, float], angle_rad: float) -> Quat:
    ax, ay, az = axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n < 1e-12:
        return (1.0, 0.0, 0.0, 0.0)
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), ax * s, ay * s, az * s)


def quat_angle_between(a: Quat, b: Quat) -> float:
    """Smallest rotation angle [rad] taking attitude a to attitude b (sign-invariant)."""
    d = abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3])
    na = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2 + a[3] ** 2)
    nb = math.sqrt(b[0] ** 2 + b[1] ** 2 + b[2] ** 2 + b[3] ** 2)
    c = d / (na * nb) if na > 0.0 and nb > 0.0 else 1.0
    return 2.0 * math.acos(min(1.0, c))


def rotate_ned_to_frd(q: Quat, v: tuple[float, float, float]) -> tuple[float, float, float]:
    """R(q)^T v: an NED vector expressed in body FRD."""
    w, x, y, z = q
    vx, vy, vz = v
    return ((1 - 2 * (y * y + z * z)) * vx + 2 * (x * y + w * z) * vy + 2 * (x * z - w * y) * vz,
            2 * (x * y - w * z) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z + w * x) * vz,
            2 * (x * z + w * y) * vx + 2 * (y * z - w * x) * vy + (1 - 2 * (x * x + y * y)) * vz)


def rotation_tuple(w: float, x: float, y: float, z: float) -> tuple:
    """Row-major 3x3 rotation (FRD -> NED) of a unit quaternion, as a flat 9-tuple of floats."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
            2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
            2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))
