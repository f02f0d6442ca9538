"""Frame helper for the hot path: rotation matrix of a unit quaternion, as 9 plain floats."""
from __future__ import annotations


def quat_to_rot(w: float, x: float, y: float, z: float) -> tuple[float, ...]:
    """R (row major) of q = (w, x, y, z) rotating FRD -> NED: v_ned = R v_frd."""
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
            2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
            2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))
