"""The aerodynamic model the tilt-rotor controller carries: F_0(R, v^a) and Gamma_0(R, v^a) of
seed 002 §3.1 / §4.3 (body, wing and tails with the surfaces at neutral), and the control
surfaces' torque per radian (the allocation's surface columns, proportional to dynamic pressure).

Built from the airframe file (its `surfaces`, `aero_models` and `body` sections: what a real
autopilot would get from the vehicle's wind-tunnel or design data), evaluated with the
controller's own coefficient fit, not the simulator's:

    C_L(alpha) = w(alpha) (C_L0 cos(alpha) + C_La sin(alpha) cos(alpha))
                 + (1 - w(alpha)) 2 sign(alpha) sin^2(alpha) cos(alpha)
    C_D(alpha) = C_D0 + w(alpha) C_L^2 / (pi e AR) + C_D,fp sin^2(alpha)
    C_m(alpha) = C_m0 cos^2(alpha)
    w(alpha)   = 1 / (1 + exp(STALL_SHARPNESS (|alpha| - alpha_s)))       (alpha_s: stall_deg)

(seed eq. 2 per panel; body-axes form of notes §3.1: F_x = q S (C_L sin a - C_D cos a),
F_z = q S (-C_L cos a - C_D sin a)). It is the attached-flow line near alpha = 0, a logistic
stall at the file's stall angle into the flat plate, and the flat plate at +-90 deg (vertical
climb/descent in hover); beyond 90 deg (flow from behind) the flat plate alone. Simpler than the
simulator's (no renormalised blend, no post-stall C_m): the model error the feedback absorbs,
as are the rotation rates and the slipstream it leaves out (panel velocity = the body's v^a).
Body drag: -c_i v_i |v_i| per body axis (the airframe's drag_coeff_n_s2_m2).
"""
from __future__ import annotations

import math

import numpy as np

RHO = 1.225                    # sea-level density [kg/m^3]
STALL_SHARPNESS = 25.0         # 1/rad: the stall logistic goes 0.9 -> 0.1 over 10 deg


class _Panel:
    """One panel's geometry and coefficients (the AeroModel stacks them into arrays)."""
    __slots__ = ("r", "c", "n", "s", "area", "chord", "cl0", "cla", "clmax", "stall", "k_ind", "cd0",
                 "cdfp", "cm0", "tau", "cmd", "channel", "ratio")

    def __init__(self, surf):
        m = surf.model
        c = np.asarray(surf.chord_axis_frd, float)
        n = np.asarray(surf.normal_frd, float)
        i = surf.incidence_rad                      # leading edge toward -n (up) by i
        self.c = math.cos(i) * c - math.sin(i) * n
        self.n = math.sin(i) * c + math.cos(i) * n
        self.s = np.cross(self.n, self.c)           # span axis (moment axis of C_m)
        self.r = np.asarray(surf.position_frd_m, float)
        self.area = surf.span_m * surf.chord_m
        self.chord = surf.chord_m
        self.cl0, self.cla = m.cl0, m.cl_alpha_per_rad
        self.clmax = m.cl0 + m.cl_alpha_per_rad * m.stall_rad
        self.stall = m.stall_rad
        self.k_ind = 1.0 / (math.pi * m.oswald * m.aspect_ratio)
        self.cd0, self.cdfp, self.cm0 = m.cd0, m.cd_flat_plate, m.cm0
        ctl = surf.control
        self.tau = ctl.tau if ctl is not None else 0.0
        self.cmd = ctl.cm_delta_per_rad if ctl is not None else 0.0
        self.channel = ctl.channel if ctl is not None else None
        self.ratio = 1.0


class AeroModel:
    """F_0, Gamma_0 (body axes FRD) and the surface columns of one airframe (the panels as
    arrays: one vectorised evaluation per call)."""

    def __init__(self, airframe):
        surfs = airframe.component("surfaces") or ()
        self.panels = [_Panel(s) for s in surfs]
        self.body_drag = np.asarray(airframe.body.drag_coeff_n_s2_m2, float)
        # control channels in ascending order; a channel's input u is the deflection of its
        # first surface (others on the same lead move by their PWM ratio: a reversed aileron -1)
        chans: dict[int, list] = {}
        pwm: dict[int, object] = {}
        rng: dict[int, tuple[float, float]] = {}
        for s, p in zip(surfs, self.panels):
            if p.channel is None:
                continue
            ctl = s.control
            if p.channel not in chans:
                chans[p.channel], pwm[p.channel] = [], ctl.pwm
                rng[p.channel] = ctl.servo.range_rad
            p.ratio = pwm[p.channel].us_per_rad / ctl.pwm.us_per_rad
            chans[p.channel].append(p)
        self.channels = tuple(sorted(chans))
        self.channel_pwm = tuple(pwm[c] for c in self.channels)
        self.channel_range = tuple(rng[c] for c in self.channels)
        ps = self.panels
        arr = lambda f: np.array([f(p) for p in ps], float)   # noqa: E731
        self._C = arr(lambda p: p.c).reshape(-1, 3)
        self._N = arr(lambda p: p.n).reshape(-1, 3)
        self._S = arr(lambda p: p.s).reshape(-1, 3)
        self._r = arr(lambda p: p.r).reshape(-1, 3)
        self._area, self._chord = arr(lambda p: p.area), arr(lambda p: p.chord)
        self._cl0, self._cla = arr(lambda p: p.cl0), arr(lambda p: p.cla)
        self._clmax, self._kind = arr(lambda p: p.clmax), arr(lambda p: p.k_ind)
        self._stall = arr(lambda p: p.stall)
        self._cd0, self._cdfp, self._cm0 = arr(lambda p: p.cd0), arr(lambda p: p.cdfp), \
            arr(lambda p: p.cm0)
        self._tau, self._cmd = arr(lambda p: p.tau), arr(lambda p: p.cmd)
        # r x (a c + b n + e s) = a (r x c) + b (r x n) + e s: the crosses once
        self._rC = np.cross(self._r, self._C) if ps else self._C
        self._rN = np.cross(self._r, self._N) if ps else self._N
        # channel map: (n_channels x n_panels) of the PWM ratios
        self._chmap = np.zeros((len(self.channels), len(ps)))
        for j, p in enumerate(ps):
            if p.channel is not None:
                self._chmap[self.channels.index(p.channel), j] = p.ratio
        # the controlled panels as plain floats for surface_rows (the allocation's per-frame
        # path: a handful of panels, where numpy's per-call overhead is the cost)
        self._ctl_panels = tuple(
            (self.channels.index(p.channel), p.ratio, *map(float, p.c), *map(float, p.n),
             *map(float, self._rC[j]), *map(float, self._rN[j]), *map(float, p.s),
             0.5 * RHO * p.area, p.chord, p.cla * p.tau, p.cmd, p.stall)
            for j, p in enumerate(ps) if p.channel is not None)
        self._all_panels = tuple(
            (*map(float, p.c), *map(float, p.n), *map(float, self._rC[j]),
             *map(float, self._rN[j]), *map(float, p.s), 0.5 * RHO * p.area, p.chord, p.cl0,
             p.cla, p.k_ind, p.cd0, p.cdfp, p.cm0, p.stall)
            for j, p in enumerate(ps))
        self._drag3 = tuple(float(x) for x in self.body_drag)
        self._lift1 = None

    def _attached(self, sa, ca):
        """w(alpha): 1 attached, 0 stalled or flow from behind."""
        a = np.abs(np.arctan2(sa, ca))
        x = np.clip(STALL_SHARPNESS * (a - self._stall), -50.0, 50.0)
        return np.where(ca > 0.0, 1.0 / (1.0 + np.exp(x)), 0.0)

    def _flow(self, v):
        vc, vn = self._C @ v, self._N @ v
        a = np.arctan2(vn, vc)
        qs = 0.5 * RHO * (vc * vc + vn * vn) * self._area
        return np.sin(a), np.cos(a), qs

    def wrench(self, v_frd) -> tuple[np.ndarray, np.ndarray]:
        """(F_0, Gamma_0) in body axes at body air velocity v_frd (seed §3.1, surfaces neutral);
        per panel in scalar arithmetic (six panels: numpy's per-call overhead would be the
        cost)."""
        vx, vy, vz = v_frd.tolist() if isinstance(v_frd, np.ndarray) else map(float, v_frd)
        f, t = self.wrench_xyz(vx, vy, vz)
        return np.array(f), np.array(t)

    def wrench_xyz(self, vx: float, vy: float, vz: float
                   ) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """wrench() on floats: ((F_x, F_y, F_z), (G_x, G_y, G_z))."""
        dx, dy, dz = self._drag3
        fx, fy, fz = -dx * vx * abs(vx), -dy * vy * abs(vy), -dz * vz * abs(vz)
        tx = ty = tz = 0.0
        atan2, sin, cos, exp = math.atan2, math.sin, math.cos, math.exp
        for (cx, cy, cz, nx, ny, nz, rcx, rcy, rcz, rnx, rny, rnz, sx, sy, sz, hq, chord, cl0,
             cla_, kind, cd0, cdfp, cm0, stall) in self._all_panels:
            vc = cx * vx + cy * vy + cz * vz
            vn = nx * vx + ny * vy + nz * vz
            a = atan2(vn, vc)
            sa, ca = sin(a), cos(a)
            if ca > 0.0:
                x = STALL_SHARPNESS * (abs(atan2(sa, ca)) - stall)
                w = 1.0 / (1.0 + exp(50.0 if x > 50.0 else (-50.0 if x < -50.0 else x)))
            else:
                w = 0.0
            qs = hq * (vc * vc + vn * vn)
            cla = cl0 * ca + cla_ * sa * ca
            cl = w * cla + (1.0 - w) * 2.0 * sa * abs(sa) * ca
            cd = cd0 + w * kind * cla * cla + cdfp * sa * sa
            # lift along sin(a) c - cos(a) n (perpendicular to v in the (c, n) plane, -n at
            # a = 0), drag along -(cos(a) c + sin(a) n)
            kc = qs * (cl * sa - cd * ca)
            kn = qs * (-cl * ca - cd * sa)
            km = qs * chord * (cm0 * ca * ca)
            fx += kc * cx + kn * nx
            fy += kc * cy + kn * ny
            fz += kc * cz + kn * nz
            tx += kc * rcx + kn * rnx + km * sx
            ty += kc * rcy + kn * rny + km * sy
            tz += kc * rcz + kn * rnz + km * sz
        return (fx, fy, fz), (tx, ty, tz)

    def surface_columns(self, v_frd) -> np.ndarray:
        """3 x n_channels: torque per radian of each control channel at v_frd (propto q; the
        small-deflection slope: lift change C_La tau delta cos^2(alpha) along the lift
        direction, and C_md delta about the span)."""
        v = np.asarray(v_frd, float)
        if not self.channels:
            return np.zeros((3, 0))
        sa, ca, qs = self._flow(v)
        w = self._attached(sa, ca)
        dcl = w * self._cla * self._tau * ca * ca
        cmd = w * self._cmd
        k = qs * dcl
        tp = (k * sa)[:, None] * self._rC - (k * ca)[:, None] * self._rN \
            + (qs * self._chord * cmd)[:, None] * self._S
        return tp.T @ self._chmap.T

    def surface_rows(self, v_frd) -> tuple[list, list, list]:
        """surface_columns(v_frd) as three row lists of floats (roll, pitch, yaw torque per
        radian of each channel), computed per controlled panel in scalar arithmetic."""
        m = len(self.channels)
        r0, r1, r2 = [0.0] * m, [0.0] * m, [0.0] * m
        vx, vy, vz = float(v_frd[0]), float(v_frd[1]), float(v_frd[2])
        atan2, sin, cos, exp = math.atan2, math.sin, math.cos, math.exp
        for (j, ratio, cx, cy, cz, nx, ny, nz, rcx, rcy, rcz, rnx, rny, rnz, sx, sy, sz,
             hq, chord, clat, cmd, stall) in self._ctl_panels:
            vc = cx * vx + cy * vy + cz * vz
            vn = nx * vx + ny * vy + nz * vz
            a = atan2(vn, vc)
            sa, ca = sin(a), cos(a)
            if ca > 0.0:
                x = STALL_SHARPNESS * (abs(atan2(sa, ca)) - stall)
                w = 1.0 / (1.0 + exp(50.0 if x > 50.0 else (-50.0 if x < -50.0 else x)))
            else:
                w = 0.0
            qs = hq * (vc * vc + vn * vn)
            k = qs * (w * clat * ca * ca)
            ks, kc, km = ratio * (k * sa), ratio * (k * ca), ratio * (qs * chord * (w * cmd))
            r0[j] += ks * rcx - kc * rnx + km * sx
            r1[j] += ks * rcy - kc * rny + km * sy
            r2[j] += ks * rcz - kc * rnz + km * sz
        return r0, r1, r2

    def lift_curve(self, speed: float) -> tuple[float, float]:
        """(L(0), dL/d alpha) [N, N/rad] of the model at airspeed `speed`, wings level: what
        the pitch law inverts for its AoA (propto speed^2: computed once at 1 m/s)."""
        if self._lift1 is None:
            def lift(alpha):
                v = np.array([math.cos(alpha), 0.0, math.sin(alpha)])
                f, _ = self.wrench(v)
                return float(-f[2] * math.cos(alpha) + f[0] * math.sin(alpha))
            h = 0.01
            self._lift1 = (lift(0.0), (lift(h) - lift(-h)) / (2 * h))
        k = speed * speed
        return self._lift1[0] * k, self._lift1[1] * k
