"""A reference point that moves toward a goal within speed, acceleration and jerk limits.

The position loop then tracks (ref, ref velocity, ref acceleration) with feed-forward instead of a
step, which is what makes GUIDED/RTL fly at WPNAV_SPEED and stop on the target without overshoot.
Horizontal and vertical axes are shaped separately (ArduPilot: WPNAV_SPEED vs _UP/_DN).

Per axis group: the wanted velocity points at the goal with magnitude
min(speed, sqrt(2 a' d), k_p d) (a' = 0.7 a leaves room for the jerk limit, the linear zone makes
the final approach a critically damped second-order system: k_v = 4 k_p); the reference
acceleration k_v (v_wanted - v) is limited to `accel` and its rate of change to `jerk`.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

K_P = 1.0       # 1/s, final-approach gain
K_V = 4.0       # 1/s, velocity-tracking gain (critically damped with K_P)


@dataclass(frozen=True, slots=True)
class ShaperLimits:
    speed_xy: float
    speed_up: float
    speed_dn: float
    accel_xy: float
    accel_z: float
    jerk_xy: float = 5.0
    jerk_z: float = 5.0


class TargetShaper:
    def __init__(self):
        self.pos = [0.0, 0.0, 0.0]
        self.vel = [0.0, 0.0, 0.0]
        self.acc = (0.0, 0.0, 0.0)     # acceleration of the last step (feed-forward)
        self.jerk = (0.0, 0.0, 0.0)
        self.goal = [0.0, 0.0, 0.0]

    def reset(self, pos, vel=(0.0, 0.0, 0.0)) -> None:
        self.pos = [float(v) for v in pos]
        self.vel = [float(v) for v in vel]
        self.acc = (0.0, 0.0, 0.0)
        self.jerk = (0.0, 0.0, 0.0)
        self.goal = list(self.pos)

    def set_goal(self, goal) -> None:
        self.goal = [float(v) for v in goal]

    def reached(self, tol: float = 0.05) -> bool:
        return (math.dist(self.pos, self.goal) < tol
                and abs(self.vel[0]) + abs(self.vel[1]) + abs(self.vel[2]) < 0.05)

    def accel_ff(self, lead_s: float) -> tuple[float, float, float]:
        """Acceleration feed-forward with a jerk lead that covers the attitude loop's lag."""
        a, j = self.acc, self.jerk
        return (a[0] + lead_s * j[0], a[1] + lead_s * j[1], a[2] + lead_s * j[2])

    def step(self, dt: float, lim: ShaperLimits):
        """Advance by dt; returns (pos, vel) of the reference (self.acc holds the accel)."""
        if dt <= 0:
            return tuple(self.pos), tuple(self.vel)
        ax0, ay0, az0 = self.acc
        # horizontal
        dx, dy = self.goal[0] - self.pos[0], self.goal[1] - self.pos[1]
        dist = math.hypot(dx, dy)
        if dist > 1e-9:
            vw = min(lim.speed_xy, math.sqrt(1.4 * lim.accel_xy * dist), K_P * dist)
            wx, wy = vw * dx / dist, vw * dy / dist
        else:
            wx = wy = 0.0
        ax, ay = K_V * (wx - self.vel[0]), K_V * (wy - self.vel[1])
        an = math.hypot(ax, ay)
        if an > lim.accel_xy:
            ax, ay = ax * lim.accel_xy / an, ay * lim.accel_xy / an
        jx, jy = ax - ax0, ay - ay0
        jn = math.hypot(jx, jy)
        jmax = lim.jerk_xy * dt
        if jn > jmax:
            ax, ay = ax0 + jx * jmax / jn, ay0 + jy * jmax / jn
        # vertical (NED: positive = down)
        dz = self.goal[2] - self.pos[2]
        vmax = lim.speed_dn if dz > 0 else lim.speed_up
        vw = min(vmax, math.sqrt(1.4 * lim.accel_z * abs(dz)), K_P * abs(dz))
        az = K_V * (math.copysign(vw, dz) - self.vel[2])
        az = max(-lim.accel_z, min(lim.accel_z, az))
        jz = lim.jerk_z * dt
        az = max(az0 - jz, min(az0 + jz, az))
        self.jerk = ((ax - ax0) / dt, (ay - ay0) / dt, (az - az0) / dt)
        self.acc = (ax, ay, az)
        for i, a in enumerate(self.acc):
            self.vel[i] += a * dt
            self.pos[i] += self.vel[i] * dt
        if dist < 0.005 and math.hypot(self.vel[0], self.vel[1]) < 0.02:
            self.pos[0], self.pos[1] = self.goal[0], self.goal[1]
        if abs(dz) < 0.005 and abs(self.vel[2]) < 0.02:
            self.pos[2] = self.goal[2]
        return tuple(self.pos), tuple(self.vel)
