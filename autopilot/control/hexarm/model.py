"""The hexarm's model for control (seed 001 eq. 2-13, 26-28), analytic, in body FRD / world NED.

Frames. The seed writes the base in a z-up body frame (FLU, lift along e = (0,0,1), gravity
(0,0,-g)). Here the base frame is FRD (= diag(1,-1,-1) of FLU, a proper rotation), so the lift
axis is e = (0,0,-1), gravity a_g = (0,0,+g) in NED, and the joints, which turn about the seed's
y_FLU, turn by -r about y_FRD: the joint angles keep the seed's sign (r = 0 hanging straight
down, r1 > 0 swings the arm aft). Eq. 26-28's positions in FRD are diag(1,-1,-1) of the printed
ones: with u1 = (-sin r1, 0, cos r1), u12 = (-sin(r1+r2), 0, cos(r1+r2)),
    p1 = s + l1/2 u1,   p2 = s + l1 u1 + l2/2 u12,   pt = s + l1 u1 + l2 u12
where s is the shoulder's offset from the base CoM (the seed has s = 0).

Coordinates. xi0 = (omega0, v0, rdot): base angular velocity and base-CoM velocity, both in base
axes, joint rates (eq. 2). The mass matrix M0(r) of eq. 3 is assembled from each link's body
velocity Jacobians (the same matrix as the seed's adjoint form, without the adjoint machinery):
    omega_i = omega0 + W_i rdot,   v_i = v0 + omega0 x p_i(r) + P_i(r) rdot,   P_i = dp_i/dr
The CoM change of coordinates (eq. 5-8, with eq. 8's missing 1/m restored): x = x0 + R p_c(r),
v = v0 + (M_vr rdot + C omega)/m; C = -m p_c^, M_vr = m dp_c/dr; the reduced mass matrix M(r)
of eq. 13 is the Schur complement of the m I3 block (minus signs, lost in the print).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

G_NED = np.array([0.0, 0.0, 9.80665])        # a_g in NED (seed: (0, 0, -g) in z-up)
E_LIFT_FRD = np.array([0.0, 0.0, -1.0])      # lift axis e in FRD (seed: (0, 0, 1) in FLU)
_EY = np.array([0.0, 1.0, 0.0])


def hat(w) -> np.ndarray:
    """w^ (eq. 16, with the printed first row's typo corrected: (0, -w3, w2))."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def cross3(a, b) -> np.ndarray:
    """a x b for 3-vectors (np.cross costs ~20 us on small arrays; this ~1 us)."""
    a0, a1, a2 = a.tolist() if isinstance(a, np.ndarray) else a
    b0, b1, b2 = b.tolist() if isinstance(b, np.ndarray) else b
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def vee(S) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


@dataclass(frozen=True)
class ArmModelParams:
    """Base + two-link arm (seed 001 Sec. IV). Lengths m, masses kg, principal inertias kg m^2
    about each body's CoM (links: x, y across the link, z along it)."""
    m0: float = 0.8
    J0: tuple[float, float, float] = (3.456e-3, 3.456e-3, 6.728e-3)
    shoulder_frd: tuple[float, float, float] = (0.0, 0.0, 0.0)
    m1: float = 0.2
    m2: float = 0.2
    l1: float = 0.3
    l2: float = 0.3
    J1: tuple[float, float, float] = (1.5417e-3, 1.5417e-3, 8.3333e-5)
    J2: tuple[float, float, float] = (1.5417e-3, 1.5417e-3, 8.3333e-5)

    @property
    def m(self) -> float:
        return self.m0 + self.m1 + self.m2

    def with_arm_mass_scale(self, k: float) -> "ArmModelParams":
        """The same arm with link masses and inertias scaled by k (ARM_MASS_SCALE)."""
        from dataclasses import replace
        return replace(self, m1=self.m1 * k, m2=self.m2 * k,
                       J1=tuple(j * k for j in self.J1), J2=tuple(j * k for j in self.J2))

    @classmethod
    def from_airframe(cls, af) -> "ArmModelParams":
        """The parameters of an airframe's `arm` section (params_from_airframe.py)."""
        from autopilot.control.hexarm.params_from_airframe import arm_model_params
        return arm_model_params(af)

    def virtual_lengths(self) -> tuple[float, float]:
        """CoM-relative link lengths L1, L2 (notes 1.8): pt - p_c = s m0/m + L1 u1 + L2 u12."""
        m = self.m
        return (self.l1 * (1.0 - (0.5 * self.m1 + self.m2) / m),
                self.l2 * (1.0 - 0.5 * self.m2 / m))


def _units(r):
    s1, c1 = np.sin(r[0]), np.cos(r[0])
    s12, c12 = np.sin(r[0] + r[1]), np.cos(r[0] + r[1])
    u1 = np.array([-s1, 0.0, c1])
    u12 = np.array([-s12, 0.0, c12])
    du1 = np.array([-c1, 0.0, -s1])       # d u1 / d r1
    du12 = np.array([-c12, 0.0, -s12])    # d u12 / d r1 = d u12 / d r2
    return u1, u12, du1, du12, (s1, c1, s12, c12)


def tip_frd(params: ArmModelParams, r) -> np.ndarray:
    """Tip position in the base frame FRD, from the base CoM (eq. 28)."""
    u1, u12, *_ = _units(r)
    return np.asarray(params.shoulder_frd, float) + params.l1 * u1 + params.l2 * u12


def tip_jacobian_frd(params: ArmModelParams, r) -> np.ndarray:
    """d tip_frd / d r (3 x 2)."""
    _, _, du1, du12, _ = _units(r)
    return np.column_stack([params.l1 * du1 + params.l2 * du12, params.l2 * du12])


def link_com_frd(params: ArmModelParams, r) -> tuple[np.ndarray, np.ndarray]:
    """CoM of link 1 and link 2 in the base frame (eq. 26, 27)."""
    u1, u12, *_ = _units(r)
    s = np.asarray(params.shoulder_frd, float)
    return s + 0.5 * params.l1 * u1, s + params.l1 * u1 + 0.5 * params.l2 * u12


def com_offset_frd(params: ArmModelParams, r) -> np.ndarray:
    """p_c(r): the system CoM from the base CoM, base axes FRD (eq. 8 with its 1/m)."""
    p1, p2 = link_com_frd(params, r)
    return (params.m1 * p1 + params.m2 * p2) / params.m


def com_offset_jacobian_frd(params: ArmModelParams, r) -> np.ndarray:
    """d p_c / d r (3 x 2)."""
    _, _, du1, du12, _ = _units(r)
    P1 = np.column_stack([0.5 * params.l1 * du1, np.zeros(3)])
    P2 = np.column_stack([params.l1 * du1 + 0.5 * params.l2 * du12, 0.5 * params.l2 * du12])
    return (params.m1 * P1 + params.m2 * P2) / params.m


def tip_from_com_frd(params: ArmModelParams, r) -> np.ndarray:
    """pt - p_c: the tip from the system CoM, base axes (the IK's virtual manipulator)."""
    return tip_frd(params, r) - com_offset_frd(params, r)


def link_rotation(q: float) -> np.ndarray:
    """Rotation base FRD <- link for a link at absolute joint angle q (a turn by -q about y_FRD)."""
    c, s = np.cos(q), np.sin(q)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


@dataclass
class ArmModel:
    """Evaluates the mass matrices and their r-derivatives (eq. 3, 13) for one parameter set.

    `evaluate(r)` fills: M0 (8x8, order (omega0, v0, r)), pc, dpc (3x2), C (3x3), Mvr (3x2),
    M (5x5, order (omega, r)), dM (2, 5, 5) = dM/dr_k."""
    params: ArmModelParams
    M0: np.ndarray = field(init=False)
    M: np.ndarray = field(init=False)
    dM: np.ndarray = field(init=False)

    def __post_init__(self):
        p = self.params
        self.m = p.m
        self.s = np.asarray(p.shoulder_frd, float)
        self.Jb = np.diag(p.J0)
        self.Jl = (np.diag(p.J1), np.diag(p.J2))
        self.ml = (p.m1, p.m2)
        # joint-rate -> link angular velocity (base axes): both joints turn by -r about y_FRD
        self.W = (np.column_stack([-_EY, np.zeros(3)]), np.column_stack([-_EY, -_EY]))
        self.M0 = np.zeros((8, 8))
        self.M = np.zeros((5, 5))
        self.dM = np.zeros((2, 5, 5))
        self.dM0 = np.zeros((2, 8, 8))
        self.r = None
        self._s_list = [float(a) for a in p.shoulder_frd]
        self._I3 = np.eye(3)
        # constant joint-rotation terms: R_i J_i R_i' W_i = -Jy_i e_y, W_i' R_i J_i R_i' W_i
        jy1, jy2 = p.J1[1], p.J2[1]
        self._wr_const = np.zeros((3, 2))
        self._wr_const[1] = (-(jy1 + jy2), -jy2)
        self._rr_const = np.array([[jy1 + jy2, jy2], [jy2, jy2]])
        self.evaluate(np.zeros(2))

    def evaluate(self, r) -> "ArmModel":
        r = np.asarray(r, float)
        p = self.params
        self.r = r.copy()
        u1, u12, du1, du12, _ = _units(r)
        l1, l2 = p.l1, p.l2
        pos = (self.s + 0.5 * l1 * u1, self.s + l1 * u1 + 0.5 * l2 * u12)
        # P_i = dp_i/dr and its derivatives dP_i/dr_k (d du/dr = -u)
        P = (np.column_stack([0.5 * l1 * du1, np.zeros(3)]),
             np.column_stack([l1 * du1 + 0.5 * l2 * du12, 0.5 * l2 * du12]))
        z3 = np.zeros(3)
        dP = ((np.column_stack([-0.5 * l1 * u1, z3]), np.zeros((3, 2))),
              (np.column_stack([-l1 * u1 - 0.5 * l2 * u12, -0.5 * l2 * u12]),
               np.column_stack([-0.5 * l2 * u12, -0.5 * l2 * u12])))
        rot = (link_rotation(r[0]), link_rotation(r[0] + r[1]))
        M0 = np.zeros((8, 8))
        M0[0:3, 0:3] = self.Jb
        M0[3:6, 3:6] = p.m0 * np.eye(3)
        dM0 = np.zeros((2, 8, 8))
        for i in range(2):
            mi = self.ml[i]
            Av = np.zeros((3, 8))
            Av[:, 0:3] = -hat(pos[i])
            Av[:, 3:6] = np.eye(3)
            Av[:, 6:8] = P[i]
            Aw = np.zeros((3, 8))
            Aw[:, 0:3] = np.eye(3)
            Aw[:, 6:8] = self.W[i]
            Ii = rot[i] @ self.Jl[i] @ rot[i].T
            M0 += mi * Av.T @ Av + Aw.T @ Ii @ Aw
            for k in range(2):
                dAv = np.zeros((3, 8))
                dAv[:, 0:3] = -hat(P[i][:, k])
                dAv[:, 6:8] = dP[i][k]
                Om = hat(self.W[i][:, k])           # dR_i/dr_k R_i' = (W_i e_k)^
                dIi = Om @ Ii - Ii @ Om
                sym = mi * dAv.T @ Av
                dM0[k] += sym + sym.T + Aw.T @ dIi @ Aw
        self.M0 = M0
        self.dM0 = dM0
        m = self.m
        idx = [0, 1, 2, 6, 7]
        A = M0[np.ix_(idx, idx)]
        B = M0[3:6, idx]                            # [C, Mvr]
        self.C = M0[3:6, 0:3]
        self.Mvr = M0[3:6, 6:8]
        self.pc = (p.m1 * pos[0] + p.m2 * pos[1]) / m
        self.dpc = self.Mvr / m
        self.M = A - B.T @ B / m
        for k in range(2):
            dA = dM0[k][np.ix_(idx, idx)]
            dB = dM0[k][3:6, idx]
            t = dB.T @ B
            self.dM[k] = dA - (t + t.T) / m
        return self


    def evaluate_reduced(self, r) -> "ArmModel":
        """Only what the law needs (M, dM, C, Mvr, pc, dpc), in the König form of eq. 13: the
        Schur complement is the kinetic energy about the CoM, so with a_i = p_i - p_c,
        A_i = dp_i/dr - dp_c/dr (i = 0: the base, p_0 = 0)
            M_ww = J0 + sum_links R_i J_i R_i' + sum_i m_i (|a_i|^2 I - a_i a_i')
            M_wr = sum_links R_i J_i R_i' W_i + sum_i m_i a_i x A_i
            M_rr = sum_links W_i'R_i J_i R_i'W_i + sum_i m_i A_i'A_i
        and their r-derivatives by the product rule (the links turn about y, so the rotational
        W-terms are constant). Scalar code: numpy costs ~1 us per call on 3-vectors."""
        p = self.params
        r0, r1 = float(r[0]), float(r[1])
        self.r = np.array([r0, r1])
        s1, c1 = math.sin(r0), math.cos(r0)
        s12, c12 = math.sin(r0 + r1), math.cos(r0 + r1)
        l1, l2 = p.l1, p.l2
        sx, sy, sz = self._s_list
        m0, m1, m2 = p.m0, p.m1, p.m2
        m = self.m
        # body CoMs (x, z; y is constant), Jacobian columns (x, z), second derivatives
        h1c, h1s = 0.5 * l1 * c1, 0.5 * l1 * s1
        h2c, h2s = 0.5 * l2 * c12, 0.5 * l2 * s12
        p1x, p1z = sx - h1s, sz + h1c
        p2x, p2z = sx - 2.0 * h1s - h2s, sz + 2.0 * h1c + h2c
        # P[i][k] = (x, z) of dp_i/dr_k ; D[i][k][l] = d^2 p_i / dr_k dr_l
        P1 = ((-h1c, -h1s), (0.0, 0.0))
        P2 = ((-2.0 * h1c - h2c, -2.0 * h1s - h2s), (-h2c, -h2s))
        D1 = (((h1s, -h1c), (0.0, 0.0)), ((0.0, 0.0), (0.0, 0.0)))
        D2 = (((2.0 * h1s + h2s, -2.0 * h1c - h2c), (h2s, -h2c)),
              ((h2s, -h2c), (h2s, -h2c)))
        pcx = (m1 * p1x + m2 * p2x) / m
        pcy = (m1 + m2) * sy / m
        pcz = (m1 * p1z + m2 * p2z) / m
        dpc = [((m1 * P1[k][0] + m2 * P2[k][0]) / m, (m1 * P1[k][1] + m2 * P2[k][1]) / m)
               for k in range(2)]
        ddpc = [[((m1 * D1[k][l][0] + m2 * D2[k][l][0]) / m, (m1 * D1[k][l][1] + m2 * D2[k][l][1]) / m)
                 for l in range(2)] for k in range(2)]
        bodies = []
        for mi, px, py, pz, Pi, Di in ((m0, 0.0, 0.0, 0.0, ((0.0, 0.0), (0.0, 0.0)),
                                        (((0.0, 0.0), (0.0, 0.0)), ((0.0, 0.0), (0.0, 0.0)))),
                                       (m1, p1x, sy, p1z, P1, D1), (m2, p2x, sy, p2z, P2, D2)):
            a = (px - pcx, py - pcy, pz - pcz)
            A = [(Pi[k][0] - dpc[k][0], Pi[k][1] - dpc[k][1]) for k in range(2)]   # (x, z), y = 0
            B = [[(Di[k][l][0] - ddpc[k][l][0], Di[k][l][1] - ddpc[k][l][1]) for l in range(2)]
                 for k in range(2)]
            bodies.append((mi, a, A, B))
        # rotated link inertias (x-z block; yy constant) and d/d(absolute angle)
        ir = []
        for (jx, jy, jz), c, s in ((p.J1, c1, s1), (p.J2, c12, s12)):
            dj = jx - jz
            ir.append((jx * c * c + jz * s * s, c * s * dj, jx * s * s + jz * c * c,
                       -2.0 * c * s * dj, (c * c - s * s) * dj, 2.0 * c * s * dj))
        # M_ww
        Sxx = Syy = Szz = Sxy = Sxz = Syz = 0.0
        for mi, a, A, B in bodies:
            Sxx += mi * a[0] * a[0]; Syy += mi * a[1] * a[1]; Szz += mi * a[2] * a[2]
            Sxy += mi * a[0] * a[1]; Sxz += mi * a[0] * a[2]; Syz += mi * a[1] * a[2]
        J0x, J0y, J0z = p.J0
        jyl = p.J1[1] + p.J2[1]
        Mww = [[J0x + ir[0][0] + ir[1][0] + Syy + Szz, -Sxy, ir[0][1] + ir[1][1] - Sxz],
               [-Sxy, J0y + jyl + Sxx + Szz, -Syz],
               [ir[0][1] + ir[1][1] - Sxz, -Syz, J0z + ir[0][2] + ir[1][2] + Sxx + Syy]]
        # M_wr: a x A_k with A_k = (Ax, 0, Az): (ay Az, az Ax - ax Az, -ay Ax)
        Mwr = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]
        Mrr = [[0.0, 0.0], [0.0, 0.0]]
        dMww = [None, None]
        dMwr = [[[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]]
        dMrr = [[[0.0, 0.0], [0.0, 0.0]], [[0.0, 0.0], [0.0, 0.0]]]
        T = [[0.0] * 6, [0.0] * 6]      # sum m A_k a' : xx, xy, xz, zx, zy, zz (A has no y)
        for mi, a, A, B in bodies:
            ax, ay, az = a
            for k in range(2):
                Akx, Akz = A[k]
                Mwr[0][k] += mi * ay * Akz
                Mwr[1][k] += mi * (az * Akx - ax * Akz)
                Mwr[2][k] += mi * (-ay * Akx)
                for l in range(2):
                    Mrr[k][l] += mi * (Akx * A[l][0] + Akz * A[l][1])
                Tk = T[k]
                Tk[0] += mi * Akx * ax; Tk[1] += mi * Akx * ay; Tk[2] += mi * Akx * az
                Tk[3] += mi * Akz * ax; Tk[4] += mi * Akz * ay; Tk[5] += mi * Akz * az
                for l in range(2):
                    Alx, Alz = A[l]
                    bx, bz = B[k][l]
                    # A_k x A_l (both in x-z: only y) + a x B_kl
                    dMwr[k][0][l] += mi * (ay * bz)
                    dMwr[k][1][l] += mi * (Akz * Alx - Akx * Alz + az * bx - ax * bz)
                    dMwr[k][2][l] += mi * (-ay * bx)
                    for q in range(2):
                        bqx, bqz = B[k][q]
                        dMrr[k][q][l] += mi * (bqx * Alx + bqz * Alz + A[q][0] * bx + A[q][1] * bz)
        for k in range(2):
            txx, txy, txz, tzx, tzy, tzz = T[k]
            tr2 = 2.0 * (txx + tzz)
            d0 = ir[0][3:6] if k == 0 else (0.0, 0.0, 0.0)
            d1 = ir[1][3:6]
            dMww[k] = [[d0[0] + d1[0] + tr2 - 2.0 * txx, -txy, d0[1] + d1[1] - txz - tzx],
                       [-txy, tr2, -tzy],
                       [d0[1] + d1[1] - txz - tzx, -tzy, d0[2] + d1[2] + tr2 - 2.0 * tzz]]
        M = self.M
        M[0:3, 0:3] = Mww
        M[0:3, 3:5] = Mwr
        M[0:3, 3:5] += self._wr_const
        M[3:5, 0:3] = M[0:3, 3:5].T
        M[3:5, 3:5] = Mrr
        M[3:5, 3:5] += self._rr_const
        dM = self.dM
        for k in range(2):
            dM[k, 0:3, 0:3] = dMww[k]
            dM[k, 0:3, 3:5] = dMwr[k]
            dM[k, 3:5, 0:3] = dM[k, 0:3, 3:5].T
            dM[k, 3:5, 3:5] = dMrr[k]
        self.pc = np.array([pcx, pcy, pcz])
        self.dpc = np.array([[dpc[0][0], dpc[1][0]], [0.0, 0.0], [dpc[0][1], dpc[1][1]]])
        self.C = -m * hat(self.pc)
        self.Mvr = m * self.dpc
        return self


def mass_matrix_base(params: ArmModelParams, r) -> np.ndarray:
    """M0(r) of eq. 3, order (omega0, v0, rdot), base axes FRD."""
    return ArmModel(params).evaluate(r).M0.copy()


def reduced_mass_matrix(params: ArmModelParams, r) -> np.ndarray:
    """M(r) of eq. 13, order (omega, rdot)."""
    return ArmModel(params).evaluate(r).M.copy()


def momenta(model: ArmModel, omega, rdot) -> np.ndarray:
    """[mu; nu] = M(r) [omega; rdot] (eq. 11), model evaluated at r."""
    return model.M @ np.concatenate([omega, rdot])


def reduced_dynamics(model: ArmModel, R, omega, rdot, u: float, tau, tau_r,
                     a_g=G_NED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Prop. 1 (eq. 9-12, the lift terms with the minus signs the MuJoCo check fixes):
    returns (xddot NED, omega_dot FRD, rddot). The model must be evaluated at the current r.
        m xddot = m a_g + R e u                                     (10)
        mu_dot = mu x omega + tau - C' e u / m                      (12a)
        nu_dot = 1/2 xi' dM/dr xi + tau_r - M_vr' e u / m           (12b)
        xi_dot = M^-1 ([mu_dot; nu_dot] - Mdot xi)                  (d/dt of (11))"""
    m = model.m
    xi = np.concatenate([omega, rdot])
    mom = model.M @ xi
    mu = mom[0:3]
    eu = E_LIFT_FRD * u
    mu_dot = cross3(mu, omega) + np.asarray(tau, float) - model.C.T @ eu / m
    nu_dot = (0.5 * np.array([xi @ model.dM[k] @ xi for k in range(2)])
              + np.asarray(tau_r, float) - model.Mvr.T @ eu / m)
    Mdot = model.dM[0] * rdot[0] + model.dM[1] * rdot[1]
    xi_dot = np.linalg.solve(model.M, np.concatenate([mu_dot, nu_dot]) - Mdot @ xi)
    xdd = np.asarray(a_g, float) + R @ eu / m
    return xdd, xi_dot[0:3], xi_dot[3:5]


def base_state_from_com(params: ArmModelParams, R, x, v, omega, r, rdot):
    """Inverse of eq. 5-8: base-CoM position x0 = x - R p_c and its NED velocity."""
    pc = com_offset_frd(params, r)
    dpc = com_offset_jacobian_frd(params, r)
    x0 = np.asarray(x, float) - R @ pc
    v0 = np.asarray(v, float) - R @ (cross3(omega, pc) + dpc @ rdot)
    return x0, v0


def com_state_from_base(params: ArmModelParams, R, x0, v0_ned, omega, r, rdot):
    """Eq. 5-8: the system CoM x = x0 + R p_c(r) and its NED velocity
    xdot = v0 + R (omega x p_c + dp_c/dr rdot)."""
    pc = com_offset_frd(params, r)
    dpc = com_offset_jacobian_frd(params, r)
    x = np.asarray(x0, float) + R @ pc
    v = np.asarray(v0_ned, float) + R @ (cross3(omega, pc) + dpc @ rdot)
    return x, v
