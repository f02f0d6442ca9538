"""A reference point that moves toward a goal within speed and acceleration limits.

The position loop then tracks (ref, ref velocity) with feed-forward instead of a step, which is
what makes GUIDED/RTL fly at WPNAV_SPEED and stop on the target without overshoot.
Horizontal and vertical axes are shaped separately (ArduPilot: WPNAV_SPEED vs _UP/_DN).
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class ShaperLimits:
    speed_xy: float
    speed_up: float
    speed_dn: float
    accel_xy: float
    accel_z: float


class TargetShaper:
    def __init__(self):
        self.pos = [0.0, 0.0, 0.0]
        self.vel = [0.0, 0.0, 0.0]
        self.acc = (0.0, 0.0, 0.0)     # acceleration of the last step (feed-forward)
        self.goal = [0.0, 0.0, 0.0]

    def reset(self, pos, vel=(0.0, 0.0, 0.0)) -> None:
        self.pos = [float(v) for v in pos]
        self.vel = [float(v) for v in vel]
        self.acc = (0.0, 0.0, 0.0)
        self.goal = list(self.pos)

    def set_goal(self, goal) -> None:
        self.goal = [float(v) for v in goal]

    def reached(self, tol: float = 0.05) -> bool:
        return (math.dist(self.pos, self.goal) < tol
                and abs(self.vel[0]) + abs(self.vel[1]) + abs(self.vel[2]) < 0.05)

    def step(self, dt: float, lim: ShaperLimits):
        """Advance by dt; returns (pos, vel) of the reference."""
        if dt <= 0:
            return tuple(self.pos), tuple(self.vel)
        # horizontal
        dx, dy = self.goal[0] - self.pos[0], self.goal[1] - self.pos[1]
        dist = math.hypot(dx, dy)
        if dist > 1e-6:
            vdes = min(lim.speed_xy, math.sqrt(2.0 * lim.accel_xy * dist))
            tvx, tvy = vdes * dx / dist, vdes * dy / dist
        else:
            tvx = tvy = 0.0
        ex, ey = tvx - self.vel[0], tvy - self.vel[1]
        e = math.hypot(ex, ey)
        dv = lim.accel_xy * dt
        if e > dv:
            ex, ey = ex * dv / e, ey * dv / e
        self.vel[0] += ex
        self.vel[1] += ey
        stepx, stepy = self.vel[0] * dt, self.vel[1] * dt
        if dist > 1e-6 and math.hypot(stepx, stepy) >= dist and vdes <= dv * 2:
            self.pos[0], self.pos[1] = self.goal[0], self.goal[1]
            self.vel[0] = self.vel[1] = 0.0
        else:
            self.pos[0] += stepx
            self.pos[1] += stepy
        # vertical (NED: positive = down)
        dz = self.goal[2] - self.pos[2]
        vmax = lim.speed_dn if dz > 0 else lim.speed_up
        vdes = math.copysign(min(vmax, math.sqrt(2.0 * lim.accel_z * abs(dz))), dz) if abs(dz) > 1e-6 else 0.0
        ez = vdes - self.vel[2]
        dvz = lim.accel_z * dt
        ez = max(-dvz, min(dvz, ez))
        self.vel[2] += ez
        stepz = self.vel[2] * dt
        if abs(dz) > 1e-6 and abs(stepz) >= abs(dz) and abs(vdes) <= dvz * 2:
            self.pos[2] = self.goal[2]
            self.vel[2] = 0.0
        else:
            self.pos[2] += stepz
        self.acc = (ex / dt, ey / dt, ez / dt)
        return tuple(self.pos), tuple(self.vel)
