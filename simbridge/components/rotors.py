"""Rotors (sitl/components/rotors.py) in the physics: motors and the rotor wrench.

Per rotor i with unit axis a_i, position r_i, spin s_i, speed W_i (OS4 seed 003 eq. 4-10):
    thrust  b W^2 a,  lever r x f,  drag torque -s d W^2 a,  inertial -s J_r dW/dt a,
    gyroscopic -omega x H - dH/dt|body with the rotor momentum H = s J_r W a.
Motors: simbridge.actuators.RotorSet (exact first-order lag over the frame).

Fixed rotors (no `mount`): all state-independent terms of a frame come out of one matrix
product (`RotorSet.plan`), handed to the step loop as the frame plan; the loop applies
-omega x H. Rotors on a hinge (BioTetra,
seed 000; the tricopter's tail): the axis a(q) = H R_Y(q_outer) R_X(-q_inner) H^T a(0) is
re-evaluated every substep from the hinge's angles (simbridge.components.hinges: mid-substep
for the thrust, end of substep for the momentum), written g = H^T a in the hinge frame so that
    [F; T; H; dH/dt] = blk [u; h; e],  u_i = b W_mid^2 g_i,  h, e: momenta in hinge frames
(the force and first torque are eq. 17-18's A u with the drag term of eq. 6: T_i = (p_i x -
s_i d/b) H_i u_i). dH/dt|body is the momentum change over the substep (H_end - H_ref)/dt with
H_end predicted to second order and H_ref the previous substep's H_end: the impulses telescope,
total angular momentum (bodies + rotors) does not drift; H in omega x H is (H_ref + H_end)/2.
The thrust passes through the pivot, so the loads are applied to the hub at the CoM (the servos
are rigid against rotor loads, their own motion is MuJoCo's).

A rotor whose 1-based instance is in the frame's `motor_off` gets speed command 0 (faults).

Power (the battery's load, once per frame): sum d W^3 (drag torque x speed) for rotors without
a `radius_m`. With a radius (disc area A), the shaft power follows momentum theory with the axial
inflow V = max(0, (v_air + omega x p) . a) through the disc: the ideal power T (V + v_i),
v_i = -V/2 + sqrt(V^2/4 + T/(2 rho A)), divided by the hover figure of merit the static model
implies (d W^3 = T v_h / FM, v_h = sqrt(T/(2 rho A))), i.e. P = d W^3 (V + v_i) / v_h: d W^3 in
hover, the useful power T V plus the induced power in cruise (several times the static d W^3
at the same speed): what energy conservation asks of a rotor whose thrust stays b W^2 in inflow.

Advance ratio (rotor models with `thrust_advance`/`torque_advance`, sitl.components.rotors;
notes 3.5, PX4 SIH's Thruster): J = V/(n D) from the same axial inflow at the frame's start,
thrust b W^2 C_T(J)/C_T(0), drag torque d W^2 C_Q(J)/C_Q(0) (held over the frame like the motor
command), and the shaft power is that torque times W, d W^3 C_Q(J)/C_Q(0) (propeller data
replace momentum theory there). Without coefficients thrust and torque keep the static model
(seed 002 eq. 3 neglects v^a on the propellers) and the code path is the static one.
"""
from __future__ import annotations

import math

import numpy as np

from simbridge.actuators.rotors import RotorSet, advance_factor, advance_ratio
from simbridge.components.base import MjcfPart, PhysicsComponent, physics
from simbridge.components.hinges import carrier_body
from simbridge.environment import atmosphere
from sitl.geometry import quat_to_rot


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


class _Mounted:
    """The rotors of one model on hinges: live axes from the hinges' angles, the 12 x 9m block."""

    def __init__(self, af, idx, hinges_phys):
        self.hp = hinges_phys
        rotors = [af.rotors[i] for i in idx]
        self.m = m = len(rotors)
        rm = rotors[0].model
        self.k1 = rm.thrust_coeff_b
        k2 = rm.drag_coeff_d / rm.thrust_coeff_b
        self.sjr = [r.spin * rm.rotor_inertia_kg_m2 for r in rotors]
        hid = {h.name: n for n, h in enumerate(af.hinges)}
        self.rows = []            # per rotor: (outer servo, inner servo or -1, vx, vy, vz)
        blk = np.zeros((12, 9 * m))
        for c, r in enumerate(rotors):
            h = af.hinges[hid[r.mount]]
            base = np.asarray(h.frame_frd, float)
            jo = hinges_phys.index[(hid[r.mount], 0)]
            ji = hinges_phys.index[(hid[r.mount], 1)] if h.dof == 2 else -1
            v = base.T @ np.asarray(r.axis_frd, float)
            if abs(v[0]) < 1e-12 and abs(v[1]) < 1e-12 and v[2] > 0.0:
                v = np.array([0.0, 0.0, 1.0])       # the rotor on the hinge frame's z axis
            self.rows.append((jo, ji, float(v[0]), float(v[1]), float(v[2])))
            p = np.asarray(r.position_frd_m, float)
            px = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
            blk[0:3, 3 * c:3 * c + 3] = base
            blk[3:6, 3 * c:3 * c + 3] = (px - r.spin * k2 * np.eye(3)) @ base
            blk[6:9, 3 * (m + c):3 * (m + c) + 3] = base
            blk[9:12, 3 * (2 * m + c):3 * (2 * m + c) + 3] = base
        self.advance = rm.has_advance
        self.ft, self.fq = [1.0] * m, [1.0] * m     # C_T(J)/C_T(0), C_Q(J)/C_Q(0) this frame
        if self.advance:        # the drag torque on its own columns: [u; uq; h; e]
            blk2 = np.zeros((12, 12 * m))
            blk2[:, 0:3 * m] = blk[:, 0:3 * m]
            blk2[:, 6 * m:] = blk[:, 3 * m:]
            for c, r in enumerate(rotors):
                base = np.asarray(af.hinges[hid[r.mount]].frame_frd, float)
                blk2[3:6, 3 * c:3 * c + 3] += r.spin * k2 * base
                blk2[3:6, 3 * (m + c):3 * (m + c) + 3] = -r.spin * k2 * base
            blk = blk2
        self._blk = blk
        # every rotor along its hinge frame's z (the usual design): g = (ca sb, sa, ca cb)
        self.canonical = all((x, y, z) == (0.0, 0.0, 1.0) for _, _, x, y, z in self.rows)
        self._canon_rows = [(jo, ji) for jo, ji, _, _, _ in self.rows]
        self._vec = np.zeros((12 if self.advance else 9) * m)
        self._out = np.zeros(12)
        self.href = None

    def _dirs(self, ang) -> list[float]:
        out = []
        cos, sin = math.cos, math.sin
        for jo, ji, vx, vy, vz in self.rows:
            b = ang[jo]
            if ji >= 0:
                a = ang[ji]
                ca, sa = cos(a), sin(a)
                wy, wz = ca * vy + sa * vz, ca * vz - sa * vy
            else:
                wy, wz = vy, vz
            cb, sb = cos(b), sin(b)
            out += (cb * vx + sb * wz, wy, cb * wz - sb * vx)
        return out

    def momentum(self, ang, w) -> list[float]:
        g, out = self._dirs(ang), []
        for c in range(self.m):
            k = self.sjr[c] * w[c]
            out += (k * g[3 * c], k * g[3 * c + 1], k * g[3 * c + 2])
        return out

    def substep(self, hdt: float, wm: list, wd: list) -> list[float]:
        """[F(3), T(3), H(3), dH/dt|body(3)] FRD of these rotors over this substep."""
        if self.advance:
            return self._substep_advance(hdt, wm, wd)
        hp = self.hp
        if self.href is None:
            self.href = self.momentum(hp.start, [w - hdt * r for w, r in zip(wm, wd)])
        href, k1, sjr = self.href, self.k1, self.sjr
        mid, end = hp.mid, hp.end
        cos, sin = math.cos, math.sin
        inv_dt = 0.5 / hdt
        u, h, e, hend = [], [], [], []
        j = 0
        if self.canonical:
            for c, (jo, ji) in enumerate(self._canon_rows):
                b = mid[jo]
                a = mid[ji] if ji >= 0 else 0.0
                ca = cos(a)
                w = wm[c]
                k = k1 * w * w
                u += (k * ca * sin(b), k * sin(a), k * ca * cos(b))
                b = end[jo]
                a = end[ji] if ji >= 0 else 0.0
                ca = cos(a)
                k = sjr[c] * (w + hdt * wd[c])
                ex, ey, ez = k * ca * sin(b), k * sin(a), k * ca * cos(b)
                rx, ry, rz = href[j], href[j + 1], href[j + 2]
                hend += (ex, ey, ez)
                h += (0.5 * (ex + rx), 0.5 * (ey + ry), 0.5 * (ez + rz))
                e += ((ex - rx) * inv_dt, (ey - ry) * inv_dt, (ez - rz) * inv_dt)
                j += 3
            rows = ()
        else:
            rows = self.rows
        for c, (jo, ji, vx, vy, vz) in enumerate(rows):
            # live axis in the hinge frame, g = R_Y(b) R_X(-a) v: at mid-substep (thrust) ...
            b = mid[jo]
            if ji >= 0:
                a = mid[ji]
                ca, sa = cos(a), sin(a)
                wy, wz = ca * vy + sa * vz, ca * vz - sa * vy
            else:
                wy, wz = vy, vz
            cb, sb = cos(b), sin(b)
            w = wm[c]
            k = k1 * w * w
            u += (k * (cb * vx + sb * wz), k * wy, k * (cb * wz - sb * vx))
            # ... and at the end of the substep (rotor momentum)
            b = end[jo]
            if ji >= 0:
                a = end[ji]
                ca, sa = cos(a), sin(a)
                wy, wz = ca * vy + sa * vz, ca * vz - sa * vy
            cb, sb = cos(b), sin(b)
            k = sjr[c] * (w + hdt * wd[c])
            ex, ey, ez = k * (cb * vx + sb * wz), k * wy, k * (cb * wz - sb * vx)
            rx, ry, rz = href[j], href[j + 1], href[j + 2]
            hend += (ex, ey, ez)
            h += (0.5 * (ex + rx), 0.5 * (ey + ry), 0.5 * (ez + rz))
            e += ((ex - rx) * inv_dt, (ey - ry) * inv_dt, (ez - rz) * inv_dt)
            j += 3
        self.href = hend
        vec = self._vec
        vec[:] = u + h + e
        np.dot(self._blk, vec, out=self._out)
        return self._out.tolist()


    def _substep_advance(self, hdt: float, wm: list, wd: list) -> list[float]:
        """`substep` with this frame's advance-ratio factors: thrust b W^2 ft along g, drag
        torque -s d W^2 fq g on its own columns of the block."""
        hp = self.hp
        if self.href is None:
            self.href = self.momentum(hp.start, [w - hdt * r for w, r in zip(wm, wd)])
        href, k1, sjr, ft, fq = self.href, self.k1, self.sjr, self.ft, self.fq
        inv_dt = 0.5 / hdt
        u, uq, h, e, hend = [], [], [], [], []
        if self.canonical:              # g = (ca sb, sa, ca cb), inline (the substep's hot path)
            cos, sin = math.cos, math.sin
            mid, end = hp.mid, hp.end
            gm, ge = [], []
            for jo, ji in self._canon_rows:
                for ang, out in ((mid, gm), (end, ge)):
                    b = ang[jo]
                    a = ang[ji] if ji >= 0 else 0.0
                    ca = cos(a)
                    out += (ca * sin(b), sin(a), ca * cos(b))
        else:
            gm, ge = self._dirs(hp.mid), self._dirs(hp.end)
        for c in range(self.m):
            j = 3 * c
            gx, gy, gz = gm[j], gm[j + 1], gm[j + 2]
            w = wm[c]
            k = k1 * w * w
            kt, kq = k * ft[c], k * fq[c]
            u += (kt * gx, kt * gy, kt * gz)
            uq += (kq * gx, kq * gy, kq * gz)
            k = sjr[c] * (w + hdt * wd[c])
            ex, ey, ez = k * ge[j], k * ge[j + 1], k * ge[j + 2]
            rx, ry, rz = href[j], href[j + 1], href[j + 2]
            hend += (ex, ey, ez)
            h += (0.5 * (ex + rx), 0.5 * (ey + ry), 0.5 * (ez + rz))
            e += ((ex - rx) * inv_dt, (ey - ry) * inv_dt, (ez - rz) * inv_dt)
        self.href = hend
        self._vec[:] = u + uq + h + e
        np.dot(self._blk, self._vec, out=self._out)
        return self._out.tolist()


@physics("rotors")
class RotorPhysics(PhysicsComponent):
    @staticmethod
    def mjcf(af, timestep_s: float) -> MjcfPart:
        part = MjcfPart()
        for i, r in enumerate(af.rotors):
            parent = carrier_body(af, r.mount)
            pos = r.position_frd_m if parent == "vehicle" else \
                [a - b for a, b in zip(r.position_frd_m, af.hinge(r.mount).pivot_frd_m)]
            part.add(parent, f'<site name="rotor{i}" type="cylinder" size="0.05 0.003" '
                             f'pos="{_f(pos)}" zaxis="{_f(r.axis_frd)}" rgba="0.2 0.6 1 0.4"/>')
        return part

    def __init__(self, af, model, data, timestep_s: float, parts: dict):
        self.n = af.n_rotors
        groups: dict = {}
        for i, r in enumerate(af.rotors):
            groups.setdefault((r.mount is not None, r.model), []).append(i)
        hp = parts.get("hinges")
        # (indices, 1-based instances, RotorSet, _Mounted or None)
        self.groups = [(idx, [i + 1 for i in idx], RotorSet([af.rotors[i] for i in idx]),
                        _Mounted(af, idx, hp) if mounted else None)
                       for (mounted, _), idx in groups.items()]
        self._one_group = len(self.groups) == 1
        self._fixed = [g for g, grp in enumerate(self.groups) if grp[3] is None]
        self._mounted = [g for g, grp in enumerate(self.groups) if grp[3] is not None]
        self._one_mounted = len(self._mounted) == 1
        self.has_plan = bool(self._fixed)
        self.has_substep = bool(self._mounted)
        self._plans: list = []
        self.hdt = 0.5 * timestep_s
        self.af, self.data, self.hp = af, data, hp
        # rotors with a disc: (index, b, d, disc area) for the inflow-dependent power
        self._disc = [(i, r.model.thrust_coeff_b, r.model.drag_coeff_d,
                       math.pi * r.model.radius_m ** 2)
                      for i, r in enumerate(af.rotors) if r.model.radius_m > 0.0]
        self._disc_map = {i: (b, dd, area) for i, b, dd, area in self._disc}
        self._rho = atmosphere.density(0.0)
        self._wind, self._home_alt = (0.0, 0.0, 0.0), 0.0
        # advance ratio: per rotor (C_T(J), C_Q(J) coefficients, radius) or None; factor lists
        self._adv = [(r.model.thrust_advance, r.model.torque_advance, r.model.radius_m)
                     if r.model.has_advance else None for r in af.rotors]
        self._adv_any = any(a is not None for a in self._adv)
        self._vax = [0.0] * self.n
        self._fixed_fac = {g: (np.ones(len(grp[0])), np.ones(len(grp[0])))
                           for g, grp in enumerate(self.groups) if grp[2].has_advance}
        # per rotor (x, y, z, axis at zero angles, hinge axis or None, servo index)
        self._geom = []
        for r in af.rotors:
            o, j = None, -1
            if r.mount is not None:
                hid = [h.name for h in af.hinges].index(r.mount)
                h = af.hinges[hid]
                if h.dof != 1:
                    o = "2dof"
                else:
                    o, j = h.axes[0].axis_frd, hp.index[(hid, 0)]
            self._geom.append((r.position_frd_m, r.axis_frd, o, j))
        self._poses_generic = any(o == "2dof" for _, _, o, _ in self._geom)

    def reset(self) -> None:
        for _, _, rs, mt in self.groups:
            rs.reset()
            if mt is not None:
                mt.href = None

    def place(self, data, given: dict) -> None:
        """`rotor_speeds` (rotor order); any placement forgets the rotor-momentum reference."""
        w = given.pop("rotor_speeds", None)
        for idx, _, rs, mt in self.groups:
            if w is not None:
                rs.reset([w[i] for i in idx])
            if mt is not None:
                mt.href = None

    def begin_frame(self, frame) -> None:
        if self._disc:
            self._wind, self._home_alt = frame.wind_ned, frame.home_alt_m
        off = frame.motor_off
        self.hdt = 0.5 * frame.dt
        pwm, n, dt = frame.pwm_us, frame.n, frame.dt
        if self._adv_any:
            self._advance_factors()
            fixed = self._fixed_fac
            self._plans = [
                (rs.speed_plan(rs.commands(pwm, off, inst), n, dt) if mt is not None else
                 rs.plan_advance(rs.commands(pwm, off, inst), n, dt, *fixed[g]) if g in fixed else
                 rs.plan(rs.commands(pwm, off, inst), n, dt))
                for g, (_, inst, rs, mt) in enumerate(self.groups)]
            return
        self._plans = [(rs.plan if mt is None else rs.speed_plan)(rs.commands(pwm, off, inst), n, dt)
                       for _, inst, rs, mt in self.groups]

    def _advance_factors(self) -> None:
        """C_T(J)/C_T(0) and C_Q(J)/C_Q(0) of every rotor with an advance-ratio model, from the
        state at the frame's start (held over the frame, like the motor command)."""
        vax = self._axial_speeds()
        w = self.speeds()
        adv = self._adv
        for g, (idx, _, rs, mt) in enumerate(self.groups):
            if not rs.has_advance:
                continue
            ft, fq = (mt.ft, mt.fq) if mt is not None else self._fixed_fac[g]
            for c, i in enumerate(idx):
                kt, kq, rad = adv[i]
                j = advance_ratio(vax[i], w[i], rad)
                ft[c] = advance_factor(kt, j)
                fq[c] = advance_factor(kq, j)

    def frame_plan(self):
        """This frame's fixed-rotor rows [F, T, H] per substep (`RotorSet.plan`), summed over
        the fixed groups; None if every rotor is on a hinge."""
        if not self._fixed:
            return None
        if len(self._fixed) == 1:
            return self._plans[self._fixed[0]]
        return np.sum([self._plans[g] for g in self._fixed], axis=0).tolist()

    def substep(self, k, qp, qv, qa, p, q, r, rot, air):
        """The rotors on hinges: thrust, torques and -omega x H - dH/dt on the live axes."""
        if self._one_mounted:
            g = self._mounted[0]
            wm, wd = self._plans[g][k]
            fx, fy, fz, tx, ty, tz, hx, hy, hz, ex, ey, ez = self.groups[g][3].substep(
                self.hdt, wm, wd)
            return (fx, fy, fz, tx - (q * hz - r * hy) - ex, ty - (r * hx - p * hz) - ey,
                    tz - (p * hy - q * hx) - ez)
        fx = fy = fz = tx = ty = tz = hx = hy = hz = ex = ey = ez = 0.0
        for g in self._mounted:
            wm, wd = self._plans[g][k]
            a = self.groups[g][3].substep(self.hdt, wm, wd)
            fx += a[0]; fy += a[1]; fz += a[2]; tx += a[3]; ty += a[4]; tz += a[5]  # noqa: E702
            hx += a[6]; hy += a[7]; hz += a[8]; ex += a[9]; ey += a[10]; ez += a[11]  # noqa: E702
        return (fx, fy, fz, tx - (q * hz - r * hy) - ex, ty - (r * hx - p * hz) - ey,
                tz - (p * hy - q * hx) - ez)

    def speeds(self) -> list[float]:
        if self._one_group:
            return list(self.groups[0][2].speed)
        out = [0.0] * self.n
        for idx, _, rs, _ in self.groups:
            for i, w in zip(idx, rs.speed):
                out[i] = w
        return out

    def measured(self, qp: list) -> dict:
        return {"rpm": self.speeds()}

    def power_w(self) -> float:
        if self._disc:
            return self._inflow_power_w()
        if self._one_group:
            return self.groups[0][2].shaft_power_w()
        p = 0.0
        for g in self.groups:
            p += g[2].shaft_power_w()
        return p

    def live_poses(self, servo_angles) -> tuple[list, list]:
        """(positions, unit thrust axes) FRD of every rotor at `servo_angles` (servo order): the
        airframe's rotor_poses in plain floats for 1-DOF hinges (Rodrigues), once per frame."""
        if self._poses_generic:
            pos, ax = self.af.rotor_poses(servo_angles)
            return pos.tolist(), ax.tolist()
        pos, axes = [], []
        for p, a, o, j in self._geom:
            pos.append(p)
            if o is None:
                axes.append(a)
                continue
            th = servo_angles[j]
            c, sn = math.cos(th), math.sin(th)
            k = o[0] * a[0] + o[1] * a[1] + o[2] * a[2]
            cx = o[1] * a[2] - o[2] * a[1]
            cy = o[2] * a[0] - o[0] * a[2]
            cz = o[0] * a[1] - o[1] * a[0]
            axes.append((a[0] * c + cx * sn + o[0] * k * (1.0 - c),
                         a[1] * c + cy * sn + o[1] * k * (1.0 - c),
                         a[2] * c + cz * sn + o[2] * k * (1.0 - c)))
        return pos, axes

    def _axial_speeds(self) -> list[float]:
        """Air speed into each rotor's disc along its thrust axis [m/s] (>= 0: climb/cruise
        inflow; the descent side is clamped to 0), from the body's air-relative velocity plus
        omega x p at the rotor, on the live axes."""
        d = self.data
        qp, qv = d.qpos.tolist(), d.qvel.tolist()
        rm = quat_to_rot(qp[3], qp[4], qp[5], qp[6])
        wn, we, wd = self._wind
        an, ae, ad = qv[0] - wn, qv[1] - we, qv[2] - wd
        air = (rm[0] * an + rm[3] * ae + rm[6] * ad, rm[1] * an + rm[4] * ae + rm[7] * ad,
               rm[2] * an + rm[5] * ae + rm[8] * ad)
        p, q, r = qv[3:6]
        rho = atmosphere.density(self._home_alt - qp[2])
        pos, axes = self.live_poses(self.hp.current(qp) if self.hp is not None else ())
        out = self._vax
        for i in range(self.n):
            x, y, z = pos[i]
            a = axes[i]
            v = ((air[0] + q * z - r * y) * a[0] + (air[1] + r * x - p * z) * a[1]
                 + (air[2] + p * y - q * x) * a[2])
            out[i] = v if v > 0.0 else 0.0
        self._rho = rho
        return out

    def _inflow_power_w(self) -> float:
        """Shaft power with the axial inflow through each disc (module docstring)."""
        vaxes = self._axial_speeds()
        rho = self._rho
        w = self.speeds()
        disc = self._disc_map
        adv = self._adv
        total = 0.0
        for i, wi in enumerate(w):
            if i not in disc:
                total += self.af.rotors[i].model.drag_coeff_d * wi * wi * wi
                continue
            b, dd, area = disc[i]
            vax = vaxes[i]
            if adv[i] is not None:          # torque d W^2 C_Q(J)/C_Q(0) times W
                total += dd * wi * wi * wi * advance_factor(
                    adv[i][1], advance_ratio(vax, wi, adv[i][2]))
                continue
            t = b * wi * wi
            static = dd * wi * wi * wi
            if t <= 0.0:
                continue
            vh = math.sqrt(t / (2.0 * rho * area))
            vi = -0.5 * vax + math.sqrt(0.25 * vax * vax + vh * vh)
            total += static * (vax + vi) / vh
        return total
