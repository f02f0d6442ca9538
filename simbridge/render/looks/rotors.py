"""The rotors' look: per rotor a propeller (two blades and a translucent disc, radius from the
rotor spacing) on a display-only spin joint about its thrust axis, an arm from the hub for rotors
fixed to the body. Pose: the blades turn at a rate proportional to the logged rotor speed,
BLADE_REV_S revolutions per second at the rotor's maximum speed (true speeds, 50-200 rev/s,
alias at any video frame rate); the disc grows more opaque with speed, so a stopped rotor is
plain to see."""
from __future__ import annotations

import math

import mujoco
import numpy as np

from simbridge.components.base import MjcfPart
from simbridge.components.hinges import carrier_body
from simbridge.render.looks.base import TOKEN_INERTIAL, VISUAL, Look, f3, look

BLADE_REV_S = 2.0              # displayed revolutions per second at the rotor's max speed
DISC_ALPHA = (0.06, 0.35)      # disc opacity at rest, at max speed


def prop_radius_m(af) -> float:
    """Half the smallest rotor spacing (less a margin), at most 0.7 of the arm length."""
    p = np.array([r.position_frd_m for r in af.rotors], float)
    arm = max(af.arm_length_m, 0.05)
    if len(p) < 2:
        return 0.5 * arm
    d = min(np.linalg.norm(p[i] - p[j]) for i in range(len(p)) for j in range(i + 1, len(p)))
    return float(min(0.45 * d, 0.7 * arm))


@look("rotors")
class RotorLook(Look):
    @staticmethod
    def mjcf(af) -> MjcfPart:
        part = MjcfPart()
        rad = prop_radius_m(af)
        s = max(af.arm_length_m, 0.05)
        for i, r in enumerate(af.rotors):
            parent = carrier_body(af, r.mount)
            pos = np.asarray(r.position_frd_m, float)
            if parent == "vehicle":
                part.add("vehicle", f'<geom name="look_arm{i}" type="capsule" size="{0.025 * s + 0.002!r}" '
                                    f'fromto="0 0 0 {f3(pos)}" rgba="0.2 0.2 0.22 1" {VISUAL}/>')
            else:
                pos = pos - np.asarray(af.hinge(r.mount).pivot_frd_m, float)
            up = 0.04 * s            # the propeller a little above its motor
            part.add(parent,
                     f'<body name="look_prop{i}" pos="{f3(pos + up * np.asarray(r.axis_frd, float))}" '
                     f'zaxis="{f3(r.axis_frd)}">\n'
                     f'  <joint name="look_prop{i}" type="hinge" axis="0 0 1"/>\n  {TOKEN_INERTIAL}\n'
                     f'  <geom name="look_disc{i}" type="cylinder" size="{rad!r} 0.001" '
                     f'rgba="0.7 0.8 0.9 {DISC_ALPHA[0]}" {VISUAL}/>\n'
                     f'  <geom name="look_blade{i}" type="box" size="{0.95 * rad!r} {0.07 * rad!r} 0.003" '
                     f'rgba="0.1 0.1 0.1 1" {VISUAL}/>\n'
                     f'  <geom name="look_motor{i}" type="cylinder" size="{0.12 * rad!r} {up!r}" '
                     f'pos="0 0 {-up!r}" rgba="0.3 0.3 0.3 1" {VISUAL}/>\n</body>')
        return part

    def __init__(self, af, model):
        n = af.n_rotors
        jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"look_prop{i}") for i in range(n)]
        self.qadr = [int(model.jnt_qposadr[j]) for j in jid]
        self.disc = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"look_disc{i}")
                     for i in range(n)]
        self.spin = [r.spin for r in af.rotors]
        self.max_speed = [max(r.model.max_speed_rad_s, 1e-6) for r in af.rotors]
        self.angle = [0.0] * n
        self.last_t = None

    def pose(self, model, data, s) -> None:
        w = s.rotor_speed_rad_s
        dt = 0.0 if self.last_t is None else min(max(s.time_s - self.last_t, 0.0), 0.5)
        self.last_t = s.time_s
        lo, hi = DISC_ALPHA
        for i, adr in enumerate(self.qadr):
            x = float(w[i]) if i < len(w) else 0.0
            frac = min(max(x / self.max_speed[i], 0.0), 1.0) if math.isfinite(x) else 0.0
            self.angle[i] = (self.angle[i] + self.spin[i] * 2 * math.pi * BLADE_REV_S * frac * dt) \
                % (2 * math.pi)
            data.qpos[adr] = self.angle[i]
            model.geom_rgba[self.disc[i], 3] = lo + (hi - lo) * frac
