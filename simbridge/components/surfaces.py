"""Lifting surfaces (sitl/components/surfaces.py) in the physics: seed 002 eq. 2 per panel, the
control-surface servos and the propeller slipstream over the panels behind a rotor.

Per panel j (section axes c, n, span s = n x c, aerodynamic centre r_j, area S, chord c_j):
    v_j   = v_air + omega x r_j (+ slipstream)          air-relative velocity at the panel (FRD)
    alpha = atan2(v.n, v.c),  q = rho (v.c^2 + v.n^2) / 2   (cross-flow: span component dropped)
    F_c   = q S (C_L sin alpha - C_D cos alpha),  F_n = q S (-C_L cos alpha - C_D sin alpha)
    M     = r_j x F + q S c_j C_m s
(notes §3.1; the coefficients at alpha + incidence with the flap, simbridge.aero.coefficients).
v_air = R^T (v - wind) comes from the step loop (wind, gusts and turbulence of
simbridge.environment.wind); omega x r_j makes the roll, pitch and yaw damping of the wing and
tails. The density follows the ISA at the vehicle's altitude (once per frame).

Slipstream (notes §3.5, momentum theory): rotor k with thrust T_k = b W_k^2 along its live axis
a_k (hinge angles at the frame start), disc area A_k = pi R_k^2 and axial inflow
V = max(0, (v_air + omega x p_k) . a_k) has a fully developed wake speed sqrt(V^2 + 2 T/(rho A)),
i.e. an increment dV = sqrt(V^2 + 2 T/(rho A)) - V of the air speed along -a_k, in a tube of the
contracted radius R_k / sqrt(2) (mass flow continuity) downstream of the disc. A panel's span
line (r_j + t s, |t| <= span/2) inside that tube is the blown part: its span fraction f and
centre t_c are found once per frame from the geometry (so tilting rotors blow the wing only as
they tilt toward it), and that part sees v_j + dV a_k (the body moves faster through its local
air) at r_j + t_c s; the rest of the panel sees v_j. At zero airspeed a flap behind a rotor
therefore makes a force and moment from the slipstream alone (tail-sitter elevons, a
tilt-rotor's wing in the forward-tilted wake). Swirl and the wake's development length are not
modelled.

Control-surface servos (massless): rate limit R and first-order lag T, dx/dt = sat_R((c - x)/T),
integrated exactly over the frame (ramp at R while |c - x| > R T, then exponential), evaluated
at mid-substep.
"""
from __future__ import annotations

import math

from sitl.components.surfaces import control_surfaces
from sitl.geometry import quat_to_rot
from simbridge.aero.coefficients import SurfaceCoefficients
from simbridge.components.base import PhysicsComponent, physics
from simbridge.environment import atmosphere

SQRT_HALF = math.sqrt(0.5)
PI, HALF_PI = math.pi, 0.5 * math.pi


def servo_position(x0: float, cmd: float, tau: float, rate: float, t: float) -> float:
    """Angle t after the command `cmd` of a servo at x0: dx/dt = sat_rate((cmd - x)/tau)."""
    e = cmd - x0
    lim = rate * tau
    if abs(e) > lim:
        t_ramp = (abs(e) - lim) / rate
        if t <= t_ramp:
            return x0 + math.copysign(rate * t, e)
        return cmd - math.copysign(lim, e) * math.exp(-(t - t_ramp) / tau)
    return cmd - e * math.exp(-t / tau)


def span_overlap(r, s, span, p, d, radius) -> tuple[float, float]:
    """(fraction of the span segment r + t s, |t| <= span/2, inside the half-infinite tube of
    `radius` around the ray p + u d, u > 0; centre t_c of that part). Unit vectors s, d."""
    w = [r[i] - p[i] for i in range(3)]
    wd = w[0] * d[0] + w[1] * d[1] + w[2] * d[2]
    if wd <= 0.0:                        # the panel centre is not downstream of the disc
        return 0.0, 0.0
    sd = s[0] * d[0] + s[1] * d[1] + s[2] * d[2]
    e0 = [w[i] - wd * d[i] for i in range(3)]        # off-axis offset of the panel centre
    e1 = [s[i] - sd * d[i] for i in range(3)]        # its change per unit span
    a = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]
    b = e0[0] * e1[0] + e0[1] * e1[1] + e0[2] * e1[2]
    c = e0[0] * e0[0] + e0[1] * e0[1] + e0[2] * e0[2] - radius * radius
    h = 0.5 * span
    if a < 1e-12:                        # span along the wake: all in or all out
        return (1.0, 0.0) if c <= 0.0 else (0.0, 0.0)
    disc = b * b - a * c
    if disc <= 0.0:
        return 0.0, 0.0
    root = math.sqrt(disc)
    lo, hi = max(-h, (-b - root) / a), min(h, (-b + root) / a)
    if hi <= lo:
        return 0.0, 0.0
    return (hi - lo) / span, 0.5 * (lo + hi)


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@physics("surfaces")
class SurfacePhysics(PhysicsComponent):
    @staticmethod
    def present(af) -> bool:
        return bool(af.component("surfaces"))

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        self.af, self.data = af, data
        self.surfaces = af.component("surfaces")
        self.coef = [SurfaceCoefficients(s.model) for s in self.surfaces]
        # per panel: (r, c, n, s, S, chord, incidence, coefficients, control index or -1)
        self.ctrl = list(control_surfaces(self.surfaces))
        cidx = {s.name: k for k, s in enumerate(self.ctrl)}
        self.panels = [(s.position_frd_m, s.chord_axis_frd, s.normal_frd, s.span_axis_frd,
                        s.area_m2, s.chord_m, s.incidence_rad, cf, cidx.get(s.name, -1))
                       for s, cf in zip(self.surfaces, self.coef)]
        self._ctl = [(s.control.tau, s.control.cm_delta_per_rad) for s in self.ctrl]
        # flat per-panel constants for the substep: geometry, then the coefficients' constants
        self._pk = []
        for (r, c, n, sp, _, chord, inc, cf, ci) in self.panels:
            if not cf._fast:
                raise ValueError("aero model blend_m too large for the fast blend")
            self._pk.append((*r, *c, *n, *sp, chord, inc, ci, cf.cl0, cf.cla, cf.k_ind, cf.cd0,
                             cf.cdfp, cf.cm0, cf.cma, cf.m, cf.a0, cf._s90, cf._norm))
        self.rotors = parts.get("rotors")
        self.hinges = parts.get("hinges")
        self.blows = any(s.slipstream for s in self.surfaces) and any(
            r.model.radius_m > 0.0 for r in af.rotors)
        self.rho = atmosphere.SEA_LEVEL_DENSITY
        self.reset()

    def reset(self) -> None:
        self.delta = [0.0] * len(self.ctrl)
        self.cmd = [0.0] * len(self.ctrl)
        self._delta_mid: list = [[0.0] * len(self.ctrl)] * 64
        self.segments = [[(s.area_m2, *s.position_frd_m, 0.0, 0.0, 0.0)] for s in self.surfaces]
        self.hdt = 0.0005

    def place(self, data, given: dict) -> None:
        d = given.pop("surface_angles", None)
        if d is not None:
            if len(d) != len(self.ctrl):
                raise ValueError(f"expected {len(self.ctrl)} surface angles, got {len(d)}")
            self.delta = [float(x) for x in d]
            self.cmd = list(self.delta)

    def measured(self, qp: list) -> dict:
        return {"surfaces": list(self.delta)} if self.ctrl else {}

    # -- once per frame --------------------------------------------------------------------
    def begin_frame(self, frame) -> None:
        qp = frame.qpos
        self.rho = atmosphere.density(frame.home_alt_m - qp[2])
        self.hdt = 0.5 * frame.dt
        pwm, npwm = frame.pwm_us, len(frame.pwm_us)
        mids = []
        for k, s in enumerate(self.ctrl):
            c = s.control
            x = pwm[c.channel] if c.channel < npwm else 0.0
            cmd = c.pwm.pwm_to_angle(x)
            lo, hi = c.servo.range_rad
            self.cmd[k] = cmd = min(hi, max(lo, cmd))
            sv = c.servo
            mids.append([servo_position(self.delta[k], cmd, sv.time_constant_s,
                                        sv.max_rate_rad_s, (i + 0.5) * frame.dt)
                         for i in range(frame.n)])
            self.delta[k] = servo_position(self.delta[k], cmd, sv.time_constant_s,
                                           sv.max_rate_rad_s, frame.n * frame.dt)
        self._delta_mid = [list(x) for x in zip(*mids)] if mids else [()] * frame.n
        if self.blows:
            self._slipstream(frame)

    def _slipstream(self, frame) -> None:
        """Per panel its segments (span fraction, span offset of the centre, velocity
        increment FRD or None) for this frame, from the rotors' thrusts and live axes."""
        af, qp = self.af, frame.qpos
        qv = self.data.qvel.tolist()
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_to_rot(qp[3], qp[4], qp[5], qp[6])
        an, ae, ad = qv[0] - frame.wind_ned[0], qv[1] - frame.wind_ned[1], qv[2] - frame.wind_ned[2]
        air = (r00 * an + r10 * ae + r20 * ad, r01 * an + r11 * ae + r21 * ad,
               r02 * an + r12 * ae + r22 * ad)
        om = qv[3:6]
        speeds = self.rotors.speeds() if self.rotors is not None else [0.0] * af.n_rotors
        pos, axes = self.rotors.live_poses(self.hinges.start if self.hinges is not None else ())
        wakes = []
        for rot, p, a, w in zip(af.rotors, pos, axes, speeds):
            rad = rot.model.radius_m
            t = rot.model.thrust_coeff_b * w * w
            if rad <= 0.0 or t <= 0.0:
                continue
            wr = _cross(om, p)
            vax = max(0.0, sum((air[i] + wr[i]) * a[i] for i in range(3)))
            dv = math.sqrt(vax * vax + 2.0 * t / (self.rho * math.pi * rad * rad)) - vax
            wakes.append((p, (-a[0], -a[1], -a[2]), SQRT_HALF * rad, (dv * a[0], dv * a[1], dv * a[2])))
        segs = []
        for s, (r, _, _, sp, *_rest) in zip(self.surfaces, self.panels):
            out, left = [], 1.0
            if s.slipstream:
                for p, d, rad, dv in wakes:
                    f, tc = span_overlap(r, sp, s.span_m, p, d, rad)
                    if f > 0.0:
                        f = min(f, left)
                        left -= f
                        out.append((f * s.area_m2, r[0] + tc * sp[0], r[1] + tc * sp[1],
                                    r[2] + tc * sp[2], dv[0], dv[1], dv[2]))
            if left > 0.0:
                out.append((left * s.area_m2, r[0], r[1], r[2], 0.0, 0.0, 0.0))
            segs.append(out)
        self.segments = segs

    # -- once per substep ------------------------------------------------------------------
    def substep(self, k, qp, qv, qa, p, q, r, rot, air):
        """The panels' wrench: SurfaceCoefficients.__call__ inlined (it runs per panel segment
        per substep)."""
        rho_h = 0.5 * self.rho
        u0, v0, w0 = air
        dm = self._delta_mid[k]
        atan2, sin, cos, exp, sqrt = math.atan2, math.sin, math.cos, math.exp, math.sqrt
        fx = fy = fz = tx = ty = tz = 0.0
        for (rx, ry, rz, cx, cy, cz, nx, ny, nz, sx, sy, sz, chord, inc, ci,
             cl0, cla, kind, cd0, cdfp, cm0, cma, m, a0, s90, norm), segs in zip(
                self._pk, self.segments):
            bu = u0 + q * rz - r * ry           # v_air + omega x r at the panel
            bv = v0 + r * rx - p * rz
            bw = w0 + p * ry - q * rx
            if ci >= 0:
                tau, cmd = self._ctl[ci]
                delta = dm[ci]
                shift = inc + tau * delta
                cmf = cmd * delta
            else:
                shift, cmf = inc, 0.0
            for fa, px, py, pz, dx, dy, dz in segs:
                vu, vv, vw = bu + dx, bv + dy, bw + dz
                vc = vu * cx + vv * cy + vw * cz
                vn = vu * nx + vv * ny + vw * nz
                v2 = vc * vc + vn * vn
                if v2 < 1e-12:
                    continue
                a = atan2(vn, vc) + shift
                if not -PI < a <= PI:
                    a = atan2(sin(a), cos(a))
                sa, ca = sin(a), cos(a)
                s2 = sa * sa
                cl = 2.0 * s2 * ca if a >= 0.0 else -2.0 * s2 * ca
                cd = cd0 + cdfp * s2
                cm = -(cl * ca + cd * sa) * (0.25 - 0.175 * (1.0 - abs(a) / HALF_PI))
                if -HALF_PI < a < HALF_PI:
                    w = (1.0 / ((1.0 + exp(m * (a - a0))) * (1.0 + exp(-m * (a + a0)))) - s90) * norm
                    if w > 0.0:
                        la = cl0 + cla * a
                        u = 1.0 - w
                        cl = w * la + u * cl
                        cd = w * (cd0 + la * la * kind) + u * cd
                        cm = w * (cm0 + cma * a + cmf) + u * cm
                vm = sqrt(v2)
                qs = rho_h * v2 * fa
                sf, cf = vn / vm, vc / vm
                fc = qs * (cl * sf - cd * cf)
                fn = qs * (-cl * cf - cd * sf)
                gx = fc * cx + fn * nx
                gy = fc * cy + fn * ny
                gz = fc * cz + fn * nz
                mm = qs * chord * cm
                fx += gx
                fy += gy
                fz += gz
                tx += py * gz - pz * gy + mm * sx
                ty += pz * gx - px * gz + mm * sy
                tz += px * gy - py * gx + mm * sz
        return fx, fy, fz, tx, ty, tz
