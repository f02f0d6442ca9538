"""Second-order time jets (value, first and second time derivative) of vectors and scalars, for the
analytic derivatives the Prop. 2 law needs (omega_d, omega_d_dot, u_d_dot, u_d_ddot, r_d_dot,
r_d_ddot): each quantity is a triple (a, a', a'') and each operation applies the product and chain
rules exactly (no finite differences)."""
from __future__ import annotations

import math

import numpy as np

from autopilot.control.hexarm.model import cross3


def dot(a, b):
    return (a[0] @ b[0], a[1] @ b[0] + a[0] @ b[1],
            a[2] @ b[0] + 2.0 * (a[1] @ b[1]) + a[0] @ b[2])


def cross(a, b):
    c = cross3
    return (c(a[0], b[0]), c(a[1], b[0]) + c(a[0], b[1]),
            c(a[2], b[0]) + 2.0 * c(a[1], b[1]) + c(a[0], b[2]))


def scale(k, a):
    """Scalar jet k times vector jet a."""
    return (k[0] * a[0], k[1] * a[0] + k[0] * a[1],
            k[2] * a[0] + 2.0 * k[1] * a[1] + k[0] * a[2])


def norm(a):
    """|a| as a scalar jet."""
    s = math.sqrt(float(a[0] @ a[0]))
    s1 = float(a[0] @ a[1]) / s
    s2 = (float(a[1] @ a[1]) + float(a[0] @ a[2]) - s1 * s1) / s
    return (s, s1, s2)


def normalize(a):
    """a/|a| and |a| (jets)."""
    s = norm(a)
    n0 = a[0] / s[0]
    n1 = (a[1] - n0 * s[1]) / s[0]
    n2 = (a[2] - 2.0 * n1 * s[1] - n0 * s[2]) / s[0]
    return (n0, n1, n2), s


def neg(a):
    return (-a[0], -a[1], -a[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def const(a):
    a = np.asarray(a, float)
    z = np.zeros_like(a)
    return (a, z, z.copy())
