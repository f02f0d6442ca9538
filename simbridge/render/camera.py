"""Cameras as look-at frames in the NED world ("up" = -z): chase, fixed, top.

chase  behind and above the vehicle, looking at it; its azimuth turns (time constant
       CHASE_TAU_S) towards the course over ground when the vehicle moves faster than
       CHASE_MIN_SPEED_M_S and holds otherwise, so a vehicle turning on the spot is seen turning
fixed  a fixed point beside the start, looking at the vehicle (a tower view)
top    straight above the vehicle, north up, east right
Distance: CHASE_ARMS arm lengths (at least MIN_DISTANCE_M)."""
from __future__ import annotations

import math

import numpy as np

from sitl.geometry import wrap_pi

CAMERAS = ("chase", "fixed", "top")
CHASE_TAU_S = 1.5
CHASE_MIN_SPEED_M_S = 1.0
CHASE_ELEVATION_RAD = math.radians(22.0)
CHASE_ARMS = 7.0
MIN_DISTANCE_M = 1.2
TOP_HEIGHT = 1.6                # top camera height, in chase distances
UP = np.array([0.0, 0.0, -1.0])


def yaw_of(q) -> float:
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class Camera:
    def __init__(self, kind: str, arm_length_m: float, start_pos, start_q, distance_m=None):
        if kind not in CAMERAS:
            raise ValueError(f"unknown camera {kind!r} (have: {', '.join(CAMERAS)})")
        self.kind = kind
        self.dist = float(distance_m or max(MIN_DISTANCE_M, CHASE_ARMS * arm_length_m))
        self.az = yaw_of(start_q)
        self.last_t = None
        p0 = np.asarray(start_pos, float)
        self.fixed_eye = p0 + self.dist * np.array([-1.6, -1.2, -0.9])

    def frame(self, t: float, pos, vel) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(eye, target, up) at time t for the vehicle at pos with velocity vel (NED)."""
        pos = np.asarray(pos, float)
        if self.kind == "top":
            return pos + np.array([0.0, 0.0, -TOP_HEIGHT * self.dist]), pos, np.array([1.0, 0.0, 0.0])
        if self.kind == "fixed":
            return self.fixed_eye, pos, UP
        dt = 0.0 if self.last_t is None else max(0.0, t - self.last_t)
        self.last_t = t
        vn, ve = float(vel[0]), float(vel[1])
        if math.hypot(vn, ve) > CHASE_MIN_SPEED_M_S:
            k = 1.0 - math.exp(-dt / CHASE_TAU_S)
            self.az = wrap_pi(self.az + k * wrap_pi(math.atan2(ve, vn) - self.az))
        c, e = math.cos(self.az), CHASE_ELEVATION_RAD
        back = np.array([-math.cos(e) * c, -math.cos(e) * math.sin(self.az), -math.sin(e)])
        return pos + self.dist * back, pos, UP


def apply(scene, eye, target, up) -> None:
    """Point the scene's (mono) camera pair: eye, looking at target, up orthogonalised."""
    f = np.asarray(target, float) - np.asarray(eye, float)
    f /= np.linalg.norm(f) or 1.0
    u = np.asarray(up, float) - (np.asarray(up, float) @ f) * f
    u /= np.linalg.norm(u) or 1.0
    for cam in scene.camera:
        cam.pos[:] = eye
        cam.forward[:] = f
        cam.up[:] = u
