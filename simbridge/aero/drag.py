"""Quadratic body drag per body axis (seed 002: F0(va) = -c0 va |va|).

F_frd = -c .* v_air_frd .* |v_air_frd| with v_air = v - wind (NED, rotated into FRD). Applied at
the CoM, so it makes no torque. Written for plain floats: it runs in every physics substep.
"""
from __future__ import annotations


def body_drag(cx: float, cy: float, cz: float,
              u: float, v: float, w: float) -> tuple[float, float, float]:
    """Drag force [N, FRD] for air-relative body velocity (u, v, w) [m/s, FRD]."""
    return -cx * u * abs(u), -cy * v * abs(v), -cz * w * abs(w)
