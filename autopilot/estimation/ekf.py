"""`ekf` estimator: 15-state error-state (multiplicative quaternion) extended Kalman filter.

States (error state, 15): position NED [m], velocity NED [m/s], attitude error dtheta (a small
rotation expressed in NED: q_true = exp(dtheta) * q), gyro bias FRD [rad/s], accel bias FRD [m/s^2].

Prediction
  * nominal state (p, v, q, biases) is propagated every frame in plain floats from the IMU
    (q <- q * exp((w - bg) dt), a = R (f - ba) + g);
  * the covariance is propagated on a down-sampled IMU (EKF_COV_HZ, ~100 Hz) from the accumulated
    delta velocity (NED) and the accumulated per-sample noise, like PX4 EKF2, with numpy on
    preallocated 15x15 arrays.
Measurements (sequential scalar updates, each gated by EKF_GATE sigma, i.e. test ratio
y^2 / (gate^2 S) <= 1; rejections are counted per sensor):
  * GPS NE + D position and NED velocity. Fixes arrive late (time_s = time of validity); the
    innovation is taken against the nominal state stored at time_s (ring buffer) plus all p/v
    corrections applied since (running shift sum), and the update is applied to the current state
    with the current covariance;
  * barometer height z = origin_alt - baro_alt (new samples only);
  * magnetometer heading: the measured field is rotated into NED with the estimated attitude and
    the heading of its horizontal part is compared with the declination EST_MAG_DEC; fused as an
    Euler (3-2-1) yaw observation (the magnetometer cannot disturb roll/pitch); the tilt
    uncertainty times the field's tilt sensitivity (m_d/m_h) is added to the measurement noise.
Alignment: roll/pitch from the mean accelerometer over the first _ALIGN_S, yaw from the first
magnetometer sample (yaw 0 with a large sigma without one); horizontal position/velocity from the
first GPS fix (before it: constant-position pseudo-measurements, CONST_POS_MODE). Vertical from the
barometer (GPS altitude until the first barometer sample).
GPS outage: dead reckoning on the IMU with the learned biases; 'position' stays healthy while the
horizontal 1-sigma < EKF_POS_SIG_MAX and for at most EKF_DR_TIMEOUT s. When GPS returns after a
gap, a position innovation outside the gate resets the horizontal position (and velocity) to GPS.
Covariance health: symmetrised, diagonal clamped to [_VAR_MIN, _VAR_MAX]; a NaN anywhere resets
the filter.
"""
from __future__ import annotations

import math

import numpy as np

from autopilot.estimation.base import Estimator, param_or_default
from autopilot.estimation.complementary import DEFAULTS as COMPLEMENTARY_DEFAULTS
from autopilot.estimation.quat import rotation_tuple
from autopilot.types import Estimate, SensorFrame
from sitl.geo import GeoOrigin, geodetic_to_ned

G = 9.80665

# name -> default
DEFAULTS: dict[str, float] = {
    "EKF_GATE": 5.0,           # innovation gate [sigma]
    "EKF_GYRO_NOISE": 0.006,   # gyro white noise per IMU sample [rad/s]
    "EKF_ACC_NOISE": 0.08,     # accelerometer white noise per IMU sample [m/s^2]
    "EKF_GBIAS_NOISE": 2e-4,   # gyro bias random walk [rad/s/sqrt(s)]
    "EKF_ABIAS_NOISE": 2e-3,   # accel bias random walk [m/s^2/sqrt(s)]
    "EKF_GPS_P_NOISE": 0.3,    # GPS horizontal position noise floor [m] (vertical: 1.5x, or epv)
    "EKF_GPS_V_NOISE": 0.1,    # GPS velocity noise [m/s]
    "EKF_BARO_NOISE": 0.1,     # barometer height noise [m]
    "EKF_MAG_NOISE": 0.03,     # magnetometer noise per axis [gauss]
    "EKF_POS_SIG_MAX": 5.0,  # horizontal position 1-sigma above which 'position' is unhealthy [m]
    "EKF_DR_TIMEOUT": 30.0,    # dead reckoning without GPS at most this long [s]
    "EKF_COV_HZ": 100.0,       # covariance prediction rate [Hz]
}

# name -> (min, max, unit, description), for the parameter schema
PARAM_INFO: dict[str, tuple[float, float, str, str]] = {
    "EKF_GATE": (1.0, 20.0, "sigma", "EKF innovation gate (all sensors)"),
    "EKF_GYRO_NOISE": (1e-4, 1.0, "rad/s", "EKF gyro noise per IMU sample"),
    "EKF_ACC_NOISE": (1e-3, 10.0, "m/s/s", "EKF accelerometer noise per IMU sample"),
    "EKF_GBIAS_NOISE": (0.0, 0.1, "rad/s/sqrt(s)", "EKF gyro bias random walk"),
    "EKF_ABIAS_NOISE": (0.0, 1.0, "m/s/s/sqrt(s)", "EKF accel bias random walk"),
    "EKF_GPS_P_NOISE": (0.01, 20.0, "m", "EKF GPS horizontal position noise (floor of eph)"),
    "EKF_GPS_V_NOISE": (0.01, 5.0, "m/s", "EKF GPS velocity noise"),
    "EKF_BARO_NOISE": (0.01, 10.0, "m", "EKF barometer height noise"),
    "EKF_MAG_NOISE": (1e-4, 0.5, "gauss", "EKF magnetometer noise per axis"),
    "EKF_POS_SIG_MAX": (0.5, 100.0, "m", "EKF horizontal position sigma limit for a valid position"),
    "EKF_DR_TIMEOUT": (0.0, 300.0, "s", "EKF dead reckoning time limit without GPS"),
    "EKF_COV_HZ": (10.0, 1000.0, "Hz", "EKF covariance prediction rate"),
}

# fixed design constants
_DT_MAX = 0.1               # larger frame gaps skip the prediction
_ALIGN_S = 0.2              # accelerometer averaging for the initial roll/pitch [s]
_MAG_WAIT_S = 1.0           # align with yaw 0 if no magnetometer by then
_GPS_TIMEOUT_S = 1.0        # 'gps' health: a fused fix within this time
_BARO_TIMEOUT_S = 1.0       # no baro this long -> GPS altitude drives the vertical
_GPS_GAP_S = 1.0            # a fix after this long without GPS may reset the position
_GPS_REJECT_RESET_S = 5.0   # continuous GPS position rejection this long -> reset to GPS
_READY_S = 1.0              # 'ready' needs this long since alignment
_ATT_SIGMA_OK = 0.1         # roll/pitch 1-sigma limit for 'attitude' [rad]
_GBIAS_MAX = 0.1
_ABIAS_MAX = 1.0
_VAR_MIN = 1e-12
_VAR_MAX = 1e6
_HIST_LEN = 512
_CONST_POS_NOISE = 0.5      # CONST_POS_MODE pseudo measurement noise [m]
_CONST_POS_HZ = 10.0

P0, V0, A0, BG0, BA0 = 0, 3, 6, 9, 12

FLAG_ATTITUDE = 1
FLAG_VELOCITY_HORIZ = 2
FLAG_VELOCITY_VERT = 4
FLAG_POS_HORIZ_REL = 8
FLAG_POS_HORIZ_ABS = 16
FLAG_POS_VERT_ABS = 32
FLAG_POS_VERT_AGL = 64
FLAG_CONST_POS_MODE = 128
FLAG_PRED_POS_HORIZ_REL = 256
FLAG_PRED_POS_HORIZ_ABS = 512
FLAG_UNINITIALIZED = 1024
FLAG_GPS_GLITCH = 32768


def _param(params, name: str) -> float:
    """EKF_* from DEFAULTS; EST_MAG_DEC is shared with the complementary filter."""
    return param_or_default(params, name, COMPLEMENTARY_DEFAULTS if name == "EST_MAG_DEC"
                            else DEFAULTS)


def _clamp(x, lo, hi):
    return lo if x < lo else hi if x > hi else x


def _finite3(v) -> bool:
    s = v[0] + v[1] + v[2]
    return s - s == 0.0


MAG_FUSE_PERIOD_S = 0.1      # magnetometer heading fusion at 10 Hz
MAG_NOISE_SCALE = 0.1        # variance of one 10 Hz fusion vs the 100 Hz samples it stands for


class EkfEstimator(Estimator):
    name = "ekf"

    def __init__(self, origin: GeoOrigin, params=None):
        self.origin = origin
        # preallocated numpy work arrays
        self.P = np.zeros((15, 15))
        self._F = np.eye(15)
        self._tmp = np.zeros((15, 15))
        self._tmp2 = np.zeros((15, 15))
        self._diag = np.arange(15)
        self._K = np.zeros(15)
        self._dx = np.zeros(15)
        self.load_params(params)
        self.reset()

    # -- configuration ------------------------------------------------------------------------
    def load_params(self, params) -> None:
        lim = PARAM_INFO
        v = {n: _clamp(_param(params, n), lim[n][0], lim[n][1]) for n in DEFAULTS}
        self.gate = v["EKF_GATE"]
        self.gyro_noise = v["EKF_GYRO_NOISE"]
        self.acc_noise = v["EKF_ACC_NOISE"]
        self.gbias_noise = v["EKF_GBIAS_NOISE"]
        self.abias_noise = v["EKF_ABIAS_NOISE"]
        self.gps_p_noise = v["EKF_GPS_P_NOISE"]
        self.gps_v_noise = v["EKF_GPS_V_NOISE"]
        self.baro_noise = v["EKF_BARO_NOISE"]
        self.mag_noise = v["EKF_MAG_NOISE"]
        self.pos_sigma_max = v["EKF_POS_SIG_MAX"]
        self.dr_timeout = v["EKF_DR_TIMEOUT"]
        self.cov_dt = 1.0 / v["EKF_COV_HZ"]
        dec = math.radians(_param(params, "EST_MAG_DEC"))
        self._dec = dec
        self._dec_c = math.cos(dec)
        self._dec_s = math.sin(dec)

    def reset(self) -> None:
        self._aligned = False
        self._t0: float | None = None
        self._t_align = math.inf
        self._acc_sum = [0.0, 0.0, 0.0, 0]
        self._t_last: float | None = None
        self._t_mag_fused = -math.inf
        self._p = [0.0, 0.0, 0.0]
        self._v = [0.0, 0.0, 0.0]
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        self._bg = [0.0, 0.0, 0.0]
        self._ba = [0.0, 0.0, 0.0]
        self._omega = (0.0, 0.0, 0.0)
        self._acc = (0.0, 0.0, 0.0)
        self.P.fill(0.0)
        # covariance prediction accumulators
        self._acc_T = 0.0
        self._dvx = self._dvy = self._dvz = 0.0
        self._qv = 0.0
        self._qa = 0.0
        # delayed-state history: (t, p - S_p, v - S_v), S = running sum of applied p/v corrections
        self._hist = [None] * _HIST_LEN
        self._hi = 0
        self._hn = 0
        self._S = [0.0] * 6
        # aiding bookkeeping
        self._have_gps = False
        self._t_gps = -math.inf          # last fused GPS fix (frame time)
        self._t_gps_rx = -math.inf       # last received fix (frame time)
        self._t_gps_reject0: float | None = None
        self._have_baro = False
        self._have_z = False
        self._t_baro = -math.inf
        self._t_const = -math.inf
        self._gps_glitch = False
        self.rejected = {"gps_pos": 0, "gps_vel": 0, "baro": 0, "mag": 0}
        self.test_ratio = {"vel": 0.0, "pos_h": 0.0, "pos_v": 0.0, "mag": 0.0}
        self.resets = {"gps_pos": 0, "nan": 0}
        self.frames_skipped = 0

    # -- public diagnostics -------------------------------------------------------------------
    @property
    def gyro_bias(self):
        return tuple(self._bg)

    @property
    def accel_bias(self):
        return tuple(self._ba)

    def sigmas(self):
        d = np.sqrt(np.maximum(np.diagonal(self.P), 0.0))
        return ([float(x) for x in d[0:3]], [float(x) for x in d[3:6]], [float(x) for x in d[6:9]])

    def _pos_ok(self, t: float) -> bool:
        if not (self._aligned and self._have_gps):
            return False
        if t - self._t_gps > self.dr_timeout:
            return False
        ph = self.P[0, 0] + self.P[1, 1]
        return ph < self.pos_sigma_max * self.pos_sigma_max

    def health(self) -> dict[str, bool]:
        t = self._t_last if self._t_last is not None else -math.inf
        P = self.P
        att = self._aligned and max(P[6, 6], P[7, 7]) < _ATT_SIGMA_OK * _ATT_SIGMA_OK
        pos = self._pos_ok(t)
        gps = t - self._t_gps < _GPS_TIMEOUT_S
        att, pos = bool(att), bool(pos)
        return {"attitude": att, "position": pos, "gps": gps,
                "ready": att and pos and gps and t - self._t_align >= _READY_S}

    def report(self) -> dict:
        t = self._t_last if self._t_last is not None else -math.inf
        h = self.health()
        flags = 0
        if not self._aligned:
            flags |= FLAG_UNINITIALIZED
        else:
            if h["attitude"]:
                flags |= FLAG_ATTITUDE
            if self._have_z:
                flags |= FLAG_VELOCITY_VERT | FLAG_POS_VERT_ABS
            if h["position"]:
                flags |= (FLAG_VELOCITY_HORIZ | FLAG_POS_HORIZ_REL | FLAG_POS_HORIZ_ABS
                          | FLAG_PRED_POS_HORIZ_REL | FLAG_PRED_POS_HORIZ_ABS)
            if not self._have_gps:
                flags |= FLAG_CONST_POS_MODE
            if self._gps_glitch:
                flags |= FLAG_GPS_GLITCH
        sp, sv, sa = self.sigmas()
        tr = self.test_ratio
        return {"flags": flags,
                "velocity_variance": tr["vel"],
                "pos_horiz_variance": tr["pos_h"],
                "pos_vert_variance": tr["pos_v"],
                "compass_variance": tr["mag"],
                "terrain_alt_variance": 0.0,
                "sigma": {"pos": tuple(sp), "vel": tuple(sv), "att": tuple(sa)},
                "rejected": dict(self.rejected),
                "time_since_gps_s": t - self._t_gps}

    # -- internals ----------------------------------------------------------------------------
    def _set_q(self, w, x, y, z) -> None:
        n = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
        if w < 0.0:
            n = -n
        w, x, y, z = w * n, x * n, y * n, z * n
        self._q = (w, x, y, z)
        self._R = rotation_tuple(w, x, y, z)

    def _try_align(self, frame: SensorFrame) -> None:
        t = frame.time_s
        if self._t0 is None:
            self._t0 = t
        f = frame.accel_frd_m_s2
        s = self._acc_sum
        if _finite3(f):
            s[0] += f[0]
            s[1] += f[1]
            s[2] += f[2]
            s[3] += 1
        m = frame.mag_frd_gauss
        have_mag = m is not None and _finite3(m) and (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) > 1e-8
        if s[3] == 0 or t - self._t0 < _ALIGN_S:
            return
        if not (have_mag or t - self._t0 >= _MAG_WAIT_S):
            return
        fx, fy, fz = s[0] / s[3], s[1] / s[3], s[2] / s[3]
        if fx * fx + fy * fy + fz * fz < 25.0:        # not a gravity reading: keep averaging
            self._acc_sum = [0.0, 0.0, 0.0, 0]
            self._t0 = t
            return
        roll = math.atan2(-fy, -fz)
        pitch = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
        yaw = 0.0
        yaw_var = 1.0
        if have_mag:
            mx, my, mz = m
            cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
            hx = mx * cp + my * sr * sp + mz * cr * sp
            hy = my * cr - mz * sr
            if hx * hx + hy * hy > 1e-8:
                yaw = math.atan2(-hy, hx) + self._dec
                yaw_var = 0.1 ** 2
        cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
        cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
        cy, sy = math.cos(0.5 * yaw), math.sin(0.5 * yaw)
        self._set_q(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                    cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy)
        P = self.P
        P.fill(0.0)
        for i in range(3):
            P[P0 + i, P0 + i] = 1.0
            P[V0 + i, V0 + i] = 0.25
            P[BG0 + i, BG0 + i] = 0.005 ** 2
            P[BA0 + i, BA0 + i] = 0.05 ** 2
        P[A0, A0] = P[A0 + 1, A0 + 1] = 0.05 ** 2
        P[A0 + 2, A0 + 2] = yaw_var
        self._aligned = True
        self._t_align = t

    # history of the nominal p, v (minus the running correction sum) for the delayed GPS
    def _push_hist(self, t: float) -> None:
        p, v, S = self._p, self._v, self._S
        self._hist[self._hi] = (t, p[0] - S[0], p[1] - S[1], p[2] - S[2],
                                v[0] - S[3], v[1] - S[4], v[2] - S[5])
        self._hi = (self._hi + 1) % _HIST_LEN
        if self._hn < _HIST_LEN:
            self._hn += 1

    def _lookup(self, tf: float):
        p, v, S = self._p, self._v, self._S
        n = self._hn
        if n == 0 or tf >= self._t_last:
            return p[0], p[1], p[2], v[0], v[1], v[2]
        hist = self._hist
        i = self._hi
        ent = None
        for _ in range(n):
            i = (i - 1) % _HIST_LEN
            e = hist[i]
            if e[0] <= tf:
                ent = e
                break
            ent = e
        h = tf - ent[0]
        if h < 0.0:
            h = 0.0
        vx, vy, vz = ent[4] + S[3], ent[5] + S[4], ent[6] + S[5]
        return (ent[1] + S[0] + vx * h, ent[2] + S[1] + vy * h, ent[3] + S[2] + vz * h,
                vx, vy, vz)

    def _predict_cov(self) -> None:
        T = self._acc_T
        if T <= 0.0:
            return
        F = self._F
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
        dvx, dvy, dvz = self._dvx, self._dvy, self._dvz
        # F = I + ...; only the off-diagonal blocks change
        F[0, 3] = F[1, 4] = F[2, 5] = T
        # dv' = dv - [dV]x dtheta - R T dba
        F[3, 7] = dvz
        F[3, 8] = -dvy
        F[4, 6] = -dvz
        F[4, 8] = dvx
        F[5, 6] = dvy
        F[5, 7] = -dvx
        F[3:6, 12:15] = F[6:9, 9:12] = ((-r00 * T, -r01 * T, -r02 * T),
                                        (-r10 * T, -r11 * T, -r12 * T),
                                        (-r20 * T, -r21 * T, -r22 * T))
        P, tmp = self.P, self._tmp
        np.dot(F, P, out=tmp)
        np.dot(tmp, F.T, out=P)
        qv, qa = self._qv, self._qa
        qbg = self.gbias_noise * self.gbias_noise * T
        qba = self.abias_noise * self.abias_noise * T
        d = self._diag
        P[d, d] += (1e-9 * T, 1e-9 * T, 1e-9 * T, qv, qv, qv, qa, qa, qa,
                    qbg, qbg, qbg, qba, qba, qba)
        self._acc_T = 0.0
        self._dvx = self._dvy = self._dvz = 0.0
        self._qv = self._qa = 0.0
        self._fix_cov()

    def _fix_cov(self) -> None:
        P, tmp = self.P, self._tmp2
        np.add(P, P.T, out=tmp)
        np.multiply(tmp, 0.5, out=P)
        d = self._diag
        dg = P[d, d]
        if dg.min() < _VAR_MIN or dg.max() > _VAR_MAX:
            np.clip(dg, _VAR_MIN, _VAR_MAX, out=dg)
            P[d, d] = dg

    def _inject(self, dx) -> None:
        """Add the error-state correction dx (numpy 15) to the nominal state."""
        p, v, S = self._p, self._v, self._S
        for i in range(3):
            a = float(dx[i])
            b = float(dx[3 + i])
            p[i] += a
            v[i] += b
            S[i] += a
            S[3 + i] += b
        ax, ay, az = float(dx[6]), float(dx[7]), float(dx[8])
        if ax != 0.0 or ay != 0.0 or az != 0.0:
            # q <- exp(dtheta) * q (dtheta in NED)
            a2 = ax * ax + ay * ay + az * az
            an = math.sqrt(a2)
            ha = 0.5 * an
            sc = math.sin(ha) / an if an > 1e-12 else 0.5
            dw, ex, ey, ez = math.cos(ha), ax * sc, ay * sc, az * sc
            qw, qx, qy, qz = self._q
            self._set_q(dw * qw - ex * qx - ey * qy - ez * qz,
                        dw * qx + ex * qw + ey * qz - ez * qy,
                        dw * qy - ex * qz + ey * qw + ez * qx,
                        dw * qz + ex * qy - ey * qx + ez * qw)
        bg, ba = self._bg, self._ba
        for i in range(3):
            bg[i] = _clamp(bg[i] + float(dx[9 + i]), -_GBIAS_MAX, _GBIAS_MAX)
            ba[i] = _clamp(ba[i] + float(dx[12 + i]), -_ABIAS_MAX, _ABIAS_MAX)

    def _fuse_unit(self, i: int, y: float, r: float, force: bool = False):
        """Scalar update of state i with innovation y and noise variance r. Returns the test ratio
        (negative if rejected)."""
        P = self.P
        S = P[i, i] + r
        ratio = y * y / (self.gate * self.gate * S)
        if ratio > 1.0 and not force:
            return -ratio
        K = self._K
        np.divide(P[:, i], S, out=K)
        np.multiply(K, y, out=self._dx)
        # P <- P - K P[i, :]
        np.outer(K, P[i, :], out=self._tmp)
        np.subtract(P, self._tmp, out=P)
        self._inject(self._dx)
        return ratio

    def _fuse_att_row(self, h0, h1, h2, y: float, r: float):
        P = self.P
        PHt = P[:, A0] * h0 + P[:, A0 + 1] * h1 + P[:, A0 + 2] * h2
        S = h0 * PHt[A0] + h1 * PHt[A0 + 1] + h2 * PHt[A0 + 2] + r
        ratio = y * y / (self.gate * self.gate * S)
        if ratio > 1.0:
            return -ratio
        K = self._K
        np.divide(PHt, S, out=K)
        np.multiply(K, y, out=self._dx)
        np.outer(K, PHt, out=self._tmp)
        np.subtract(P, self._tmp, out=P)
        self._inject(self._dx)
        return ratio

    def _reset_horiz(self, n, e, vn, ve, tf: float, var_p: float, var_v: float) -> None:
        px, py, _, vx, vy, _ = self._lookup(tf)
        dx = self._dx
        dx.fill(0.0)
        dx[0], dx[1], dx[3], dx[4] = n - px, e - py, vn - vx, ve - vy
        self._inject(dx)
        P = self.P
        for i in (0, 1, 3, 4):
            P[i, :] = 0.0
            P[:, i] = 0.0
        P[0, 0] = P[1, 1] = var_p
        P[3, 3] = P[4, 4] = var_v

    def _gps(self, g, t: float) -> None:
        self._t_gps_rx = t
        if g.fix_type < 3:
            return
        vn, ve, vd = g.vel_ned_m_s
        tf = g.time_s
        if not (_finite3((g.lat_deg, g.lon_deg, g.alt_amsl_m)) and _finite3((vn, ve, vd))
                and tf - tf == 0.0):
            return
        if tf > t:
            tf = t
        n, e, d = geodetic_to_ned(self.origin, g.lat_deg, g.lon_deg, g.alt_amsl_m)
        sh = max(self.gps_p_noise, g.eph_m if g.eph_m - g.eph_m == 0.0 else 0.0)
        sv = max(1.5 * self.gps_p_noise, g.epv_m if g.epv_m - g.epv_m == 0.0 else 0.0)
        rh, rv, rvel = sh * sh, sv * sv, self.gps_v_noise * self.gps_v_noise
        if not self._have_gps:
            self._reset_horiz(n, e, vn, ve, tf, rh, rvel)
            if not self._have_z:
                px, py, pz, _, _, _ = self._lookup(tf)
                self._dx.fill(0.0)
                self._dx[2] = d - pz
                self._inject(self._dx)
                self.P[2, 2] = rv
                self._have_z = True
            self._have_gps = True
            self._t_gps = t
            return
        gap = t - self._t_gps > _GPS_GAP_S
        # velocity
        tr_v = 0.0
        for i, z in ((0, vn), (1, ve), (2, vd)):
            hv = self._lookup(tf)
            r = self._fuse_unit(V0 + i, z - hv[3 + i], rvel)
            if r < 0.0:
                self.rejected["gps_vel"] += 1
            tr_v = max(tr_v, abs(r))
        self.test_ratio["vel"] = tr_v
        # horizontal position
        px, py, pz, _, _, _ = self._lookup(tf)
        en, ee = n - px, e - py
        Sh = max(self.P[0, 0], self.P[1, 1]) + rh
        ratio_h = (en * en + ee * ee) / (self.gate * self.gate * Sh)
        self.test_ratio["pos_h"] = ratio_h
        if ratio_h > 1.0:
            self.rejected["gps_pos"] += 1
            self._gps_glitch = True
            if self._t_gps_reject0 is None:
                self._t_gps_reject0 = t
            if gap or t - self._t_gps_reject0 > _GPS_REJECT_RESET_S:
                self._reset_horiz(n, e, vn, ve, tf, rh, rvel)
                self.resets["gps_pos"] += 1
                self._t_gps_reject0 = None
                self._gps_glitch = False
                self._t_gps = t
        else:
            self._gps_glitch = False
            self._t_gps_reject0 = None
            self._fuse_unit(P0, en, rh, force=True)
            px, py, pz, _, _, _ = self._lookup(tf)
            self._fuse_unit(P0 + 1, e - py, rh, force=True)
            self._t_gps = t
        # vertical position (GPS altitude; alone if there is no barometer)
        px, py, pz, _, _, _ = self._lookup(tf)
        rv_eff = rv if t - self._t_baro > _BARO_TIMEOUT_S else rv * 4.0
        r = self._fuse_unit(P0 + 2, d - pz, rv_eff)
        self.test_ratio["pos_v"] = abs(r)

    def _baro(self, alt: float, t: float) -> None:
        z = self.origin.alt_amsl_m - alt
        self._t_baro = t
        if not self._have_z:
            self._dx.fill(0.0)
            self._dx[2] = z - self._p[2]
            self._inject(self._dx)
            self.P[2, 2] = self.baro_noise * self.baro_noise
            self._have_z = True
            return
        r = self._fuse_unit(P0 + 2, z - self._p[2], self.baro_noise * self.baro_noise)
        if r < 0.0:
            self.rejected["baro"] += 1
        self.test_ratio["pos_v"] = abs(r)

    def _mag(self, m) -> None:
        mx, my, mz = m
        mn2 = mx * mx + my * my + mz * mz
        if not (mn2 - mn2 == 0.0 and mn2 > 1e-8):
            return
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
        mn = r00 * mx + r01 * my + r02 * mz
        me = r10 * mx + r11 * my + r12 * mz
        md = r20 * mx + r21 * my + r22 * mz
        mh2 = mn * mn + me * me
        if mh2 < 0.01 * mn2:
            return
        c, s = self._dec_c, self._dec_s
        # heading of the estimated-NED horizontal field minus declination = est - true yaw
        err = math.atan2(me * c - mn * s, mn * c + me * s)
        # yaw-only fusion (PX4 321-yaw style): err = psi_est - psi_mag (psi_mag tilt-compensated
        # with the estimated roll/pitch). Jacobian of the Euler yaw w.r.t. the NED rotation error:
        # d psi = dth_d + tan(theta) (cos(psi) dth_n + sin(psi) dth_e). The exact linearisation
        # (which also lets the field correct tilt) made tilt/accel bias drift along the
        # unobservable directions in hover, so tilt is left to GPS velocity + accelerometer.
        sth = -r20
        cth2 = 1.0 - sth * sth
        if cth2 < 0.01:
            return
        tth = sth / math.sqrt(cth2)
        cps, sps = r00, r10
        nps = math.sqrt(cps * cps + sps * sps)
        if nps > 1e-9:
            cps, sps = cps / nps, sps / nps
        # the residual also moves with the tilt error (through the vertical field, factor m_d/mh):
        # count the current tilt uncertainty as extra (decorrelated) measurement noise
        k = md / mh2
        P = self.P
        # one fusion stands for the MAG_FUSE_PERIOD_S of samples it replaces (~10 at 100 Hz)
        rr = (self.mag_noise * self.mag_noise / mh2 * MAG_NOISE_SCALE
              + k * k * (mn * mn * P[A0, A0] + me * me * P[A0 + 1, A0 + 1]))
        ratio = self._fuse_att_row(tth * cps, tth * sps, 1.0, -err, rr)
        if ratio < 0.0:
            self.rejected["mag"] += 1
        self.test_ratio["mag"] = abs(ratio)

    def _estimate(self, t: float) -> Estimate:
        h_pos = self._pos_ok(t)
        return Estimate(time_s=t, pos_ned_m=tuple(self._p), vel_ned_m_s=tuple(self._v),
                        q_ned_frd=self._q, omega_frd_rad_s=self._omega,
                        accel_ned_m_s2=self._acc, valid_attitude=self._aligned,
                        valid_position=h_pos)

    # -- the per-frame step -------------------------------------------------------------------
    def update(self, frame: SensorFrame) -> Estimate:
        t = frame.time_s
        if t - t != 0.0:
            self.frames_skipped += 1
            return self._estimate(self._t_last if self._t_last is not None else 0.0)
        if not self._aligned:
            self._try_align(frame)
            if not self._aligned:
                self._t_last = t
                return Estimate(time_s=t, pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, 0.0, 0.0),
                                q_ned_frd=self._q, omega_frd_rad_s=(0.0, 0.0, 0.0),
                                valid_attitude=False, valid_position=False)
            self._t_last = t
            self._push_hist(t)
        tl = self._t_last
        dt = t - tl
        gx, gy, gz = frame.gyro_frd_rad_s
        fx, fy, fz = frame.accel_frd_m_s2
        s = gx + gy + gz + fx + fy + fz
        if 0.0 < dt <= _DT_MAX and s - s == 0.0:
            self._t_last = t
            bg, ba = self._bg, self._ba
            wx, wy, wz = gx - bg[0], gy - bg[1], gz - bg[2]
            self._omega = (wx, wy, wz)
            fx -= ba[0]
            fy -= ba[1]
            fz -= ba[2]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
            # specific force in NED with the attitude at the start of the step
            an = r00 * fx + r01 * fy + r02 * fz
            ae = r10 * fx + r11 * fy + r12 * fz
            ad = r20 * fx + r21 * fy + r22 * fz
            # attitude: q <- q * exp(w dt)
            ox, oy, oz = wx * dt, wy * dt, wz * dt
            on = math.sqrt(ox * ox + oy * oy + oz * oz)
            if on > 1e-15:
                ha = 0.5 * on
                sc = math.sin(ha) / on
                dw, dx, dy, dz = math.cos(ha), ox * sc, oy * sc, oz * sc
                qw, qx, qy, qz = self._q
                self._set_q(qw * dw - qx * dx - qy * dy - qz * dz,
                            qw * dx + qx * dw + qy * dz - qz * dy,
                            qw * dy - qx * dz + qy * dw + qz * dx,
                            qw * dz + qx * dy - qy * dx + qz * dw)
                # average the start/end rotation for the specific force (second order)
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
                an = 0.5 * (an + r00 * fx + r01 * fy + r02 * fz)
                ae = 0.5 * (ae + r10 * fx + r11 * fy + r12 * fz)
                ad = 0.5 * (ad + r20 * fx + r21 * fy + r22 * fz)
            ax, ay, az = an, ae, ad + G
            self._acc = (ax, ay, az)
            p, v = self._p, self._v
            h = 0.5 * dt * dt
            p[0] += v[0] * dt + ax * h
            p[1] += v[1] * dt + ay * h
            p[2] += v[2] * dt + az * h
            v[0] += ax * dt
            v[1] += ay * dt
            v[2] += az * dt
            # covariance accumulators
            self._acc_T += dt
            self._dvx += an * dt
            self._dvy += ae * dt
            self._dvz += ad * dt
            sa = self.acc_noise * dt
            sg = self.gyro_noise * dt
            self._qv += sa * sa
            self._qa += sg * sg
            if self._acc_T >= self.cov_dt - 1e-9:
                self._predict_cov()
        else:
            self.frames_skipped += 1
            if dt != 0.0:
                self._t_last = t
        # --- aiding
        m = frame.mag_frd_gauss
        if m is not None and t - self._t_mag_fused >= MAG_FUSE_PERIOD_S:
            self._t_mag_fused = t          # heading needs no 100 Hz: fuse at 10 Hz (cost)
            self._mag(m)
        ba_ = frame.baro_alt_m
        if ba_ is not None and ba_ - ba_ == 0.0:
            self._baro(ba_, t)
        g = frame.gps
        if g is not None:
            self._gps(g, t)
        if not self._have_gps and t - self._t_const >= 1.0 / _CONST_POS_HZ:
            # CONST_POS_MODE: hold the horizontal position at the alignment point
            self._t_const = t
            rc = _CONST_POS_NOISE * _CONST_POS_NOISE
            self._fuse_unit(P0, -self._p[0], rc, force=True)
            self._fuse_unit(P0 + 1, -self._p[1], rc, force=True)
            if not self._have_z:
                self._fuse_unit(P0 + 2, -self._p[2], rc, force=True)
        # --- sanity
        p, v, q = self._p, self._v, self._q
        chk = p[0] + p[1] + p[2] + v[0] + v[1] + v[2] + q[0] + q[1] + q[2] + q[3]
        if chk - chk != 0.0 or not np.isfinite(self.P[0, 0] + self.P[7, 7] + self.P[14, 14]):
            n_nan = self.resets["nan"] + 1
            self.reset()
            self.resets["nan"] = n_nan
            return Estimate(time_s=t, pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, 0.0, 0.0),
                            q_ned_frd=(1.0, 0.0, 0.0, 0.0), omega_frd_rad_s=(0.0, 0.0, 0.0),
                            valid_attitude=False, valid_position=False)
        self._push_hist(t)
        return self._estimate(t)
