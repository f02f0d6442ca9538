"""`ekf` estimator: 18-state error-state (multiplicative quaternion) extended Kalman filter.

States (error state, 18): position NED [m], velocity NED [m/s], attitude error dtheta (a small
rotation expressed in NED: q_true = exp(dtheta) * q), gyro bias FRD [rad/s], accel bias FRD
[m/s^2], earth magnetic field NED [gauss].

Prediction
  * nominal state (p, v, q, biases) is propagated every frame in plain floats from the IMU
    (q <- q * exp((w - bg) dt), a = R (f - ba) + g);
  * the covariance is propagated on a down-sampled IMU (EKF_COV_HZ, ~100 Hz) from the accumulated
    delta velocity (NED) and the accumulated per-sample noise, like PX4 EKF2: F P F^T with numpy on
    preallocated 18x18 arrays, only F's 27 changing entries written (one fancy-index store), the
    noise added on a diagonal view; symmetrised and range-checked every _SYM_EVERY predictions.
Measurements (sequential scalar updates, each gated by EKF_GATE sigma, i.e. test ratio
y^2 / (gate^2 S) <= 1; rejections are counted per sensor):
  * GPS NE + D position and NED velocity. Fixes arrive late (time_s = time of validity); the
    innovation is taken against the nominal state stored at time_s (ring buffer) plus all p/v
    corrections applied since (running shift sum), and the update is applied to the current state
    with the current covariance;
  * barometer height z = origin_alt - baro_alt (new samples only);
  * magnetometer, 3 axes (ArduPilot EKF3 / PX4 EKF2 in-flight 3-D fusion): every sample is rotated
    into NED with the estimated attitude and averaged; the mean is fused at 10 Hz against the
    earth-field states (z = m + [m]x dtheta, noise EKF_MAG_NOISE^2 / n). The field's direction
    constrains the attitude (tilt too), so the gyro bias stays observable without GPS; the field
    states are initialised at alignment from the first sample with the correlation that sample
    has with the attitude error, so the magnetometer measures tilt *changes* relative to the
    levelled alignment and never pins the tilt to the unknown alignment error. The field's
    azimuth is tied to the declination EST_MAG_DEC by a pseudo-measurement (heading reference).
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
from scipy.linalg.blas import dger as _dger

from autopilot.estimation.base import Estimator, param_or_default
from autopilot.estimation.complementary import DEFAULTS as COMPLEMENTARY_DEFAULTS
from autopilot.types import Estimate, SensorFrame
from sitl.geo import GeoOrigin, geodetic_to_ned
from sitl.geometry import G
from sitl.geometry import finite3 as _finite3
N = 18                      # error-state size

# name -> default (the simulated os4 sensors, sitl/params/airframes/os4.yaml, are the reference: the
# filter's noise is the simulator's with a margin for the down-sampled covariance prediction)
DEFAULTS: dict[str, float] = {
    "EKF_GATE": 5.0,           # innovation gate [sigma]
    "EKF_GYRO_NOISE": 0.004,   # gyro white noise per IMU sample [rad/s] (sim 0.003)
    "EKF_ACC_NOISE": 0.05,     # accelerometer white noise per IMU sample [m/s^2] (sim 0.03)
    "EKF_GBIAS_NOISE": 5e-5,   # gyro bias random walk [rad/s/sqrt(s)] (sim 3.3e-5)
    "EKF_ABIAS_NOISE": 5e-4,   # accel bias random walk [m/s^2/sqrt(s)] (sim 3.3e-4)
    "EKF_GPS_P_NOISE": 0.3,    # GPS horizontal position noise floor [m] (vertical: 1.5x, or epv)
    "EKF_GPS_V_NOISE": 0.07,   # GPS velocity noise [m/s] (sim 0.05)
    "EKF_BARO_NOISE": 0.1,     # barometer height noise [m] (sim 0.05)
    "EKF_MAG_NOISE": 0.005,    # magnetometer noise per axis per sample [gauss] (sim 0.003)
    "EKF_MAGE_NOISE": 1e-5,    # earth magnetic field random walk [gauss/sqrt(s)]
    "EKF_POS_SIG_MAX": 5.0,  # horizontal position 1-sigma above which 'position' is unhealthy [m]
    "EKF_DR_TIMEOUT": 30.0,    # dead reckoning without GPS at most this long [s]
    "EKF_COV_HZ": 50.0,        # covariance prediction rate [Hz]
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
    "EKF_MAG_NOISE": (1e-4, 0.5, "gauss", "EKF magnetometer noise per axis per sample"),
    "EKF_MAGE_NOISE": (0.0, 0.01, "gauss/sqrt(s)", "EKF earth magnetic field random walk"),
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
_BARO_REJECT_RESET_S = 1.0  # continuous baro rejection this long -> height reset to the baro
_VZ_RESET_SIGMA = 0.5       # vertical velocity 1-sigma after a height reset [m/s]
_READY_S = 1.0              # 'ready' needs this long since alignment
_ATT_SIGMA_OK = 0.1         # roll/pitch 1-sigma limit for 'attitude' [rad]
_GBIAS_MAX = 0.1
_ABIAS_MAX = 1.0
_VAR_MIN = 1e-12
_VAR_MAX = 1e6
_HIST_LEN = 512
_HIST_EVERY = 4             # frames between history entries (8 s of history at 250 Hz)
_CONST_POS_NOISE = 0.5      # CONST_POS_MODE pseudo measurement noise [m]
_CONST_POS_HZ = 10.0
_SYM_EVERY = 5              # covariance predictions between symmetrise/noise/clamp/NaN
_FIELD_INIT_TILT_SIG = 0.01   # 3-axis magnetometer fusion once roll/pitch 1-sigma < this [rad]
_FIELD_SIGMA0 = 0.002       # earth-field uncertainty at initialisation beyond the attitude's [G]
_DEC_NOISE = 0.01           # declination pseudo-measurement noise [rad]
_MAG_MIN_N = 0.05           # field samples weaker than this are ignored [G]

MAG_FUSE_PERIOD_S = 0.2     # magnetometer: samples averaged in NED and fused at 5 Hz
BARO_FUSE_PERIOD_S = 0.1    # barometer: innovations averaged and fused at 10 Hz
_DEC_PERIOD_S = 1.0         # declination pseudo-measurement at 1 Hz

P0, V0, A0, BG0, BA0, M0 = 0, 3, 6, 9, 12, 15

# flat (row-major) indices of F's changing entries, in the order _predict_cov writes them
_F_IDX = np.array(
    [0 * N + 3, 1 * N + 4, 2 * N + 5,                                     # dp/dv = T
     3 * N + 7, 3 * N + 8, 4 * N + 6, 4 * N + 8, 5 * N + 6, 5 * N + 7]    # dv/dtheta = -[dV]x
    + [(3 + i) * N + 12 + j for i in range(3) for j in range(3)]          # dv/dba = -R T
    + [(6 + i) * N + 9 + j for i in range(3) for j in range(3)])          # dtheta/dbg = -R T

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


class EkfEstimator(Estimator):
    name = "ekf"
    # slots: the per-frame path reads ~25 attributes; in the two-process loop the caches are cold
    # at every frame, and slot access touches less memory than the instance dict
    __slots__ = ('P', '_F', '_FT', '_Ff', '_PT', '_Pd', '_R', '_S', '_acc', '_acc_T', '_acc_sum',
                 '_aligned', '_attv', '_ba', '_bad', '_bg', '_bn', '_bsum', '_cov_due', '_cov_job',
                 '_dec', '_dec_c', '_dec_s', '_dirty', '_dt2', '_dvx', '_dvy', '_dvz', '_gate2',
                 '_gps_glitch', '_h', '_have_baro', '_have_field', '_have_gps', '_have_z', '_hi',
                 '_hist', '_hn', '_hk', '_m', '_mn', '_msum', '_ncov', '_omega', '_p', '_ph', '_ph_max',
                 '_q', '_qsum', '_rows', '_pend', '_pend_mag', '_pend_baro', '_pend_const',
                 '_pend_gps', '_pend_t', '_t0', '_t_align', '_t_baro', '_t_baro_fused',
                 '_t_baro_reject0', '_t_const', '_t_dec', '_t_gps', '_t_gps_reject0', '_t_gps_rx',
                 '_t_last', '_t_mag_fused', '_tmp', '_v', 'abias_noise', 'acc_noise',
                 'baro_noise', 'cov_dt', 'dr_timeout', 'frames_skipped', 'gate', 'gbias_noise',
                 'gps_p_noise', 'gps_v_noise', 'gyro_noise', 'mag_noise', 'mage_noise', 'origin',
                 'pos_sigma_max', 'rejected', 'resets', 'test_ratio')

    def __init__(self, origin: GeoOrigin, params=None):
        self.origin = origin
        # preallocated numpy work arrays; P is only ever changed in place (views stay valid)
        self.P = np.zeros((N, N))
        self._Pd = self.P.reshape(-1)[::N + 1]          # diagonal view
        self._rows = [self.P[i] for i in range(N)]      # row views (P is symmetric)
        self._F = np.eye(N)
        self._Ff = self._F.reshape(-1)
        self._FT = self._F.T
        self._PT = self.P.T                             # Fortran-order view for BLAS
        self._tmp = np.zeros((N, N))
        self._h = np.zeros(N)
        self.load_params(params)
        self.reset()

    # -- configuration ------------------------------------------------------------------------
    param_prefixes = ("EST_", "EKF_")

    def configure(self, params) -> None:
        self.load_params(params)

    def load_params(self, params) -> None:
        lim = PARAM_INFO
        v = {n: _clamp(_param(params, n), lim[n][0], lim[n][1]) for n in DEFAULTS}
        self.gate = v["EKF_GATE"]
        self._gate2 = self.gate * self.gate
        self.gyro_noise = v["EKF_GYRO_NOISE"]
        self.acc_noise = v["EKF_ACC_NOISE"]
        self.gbias_noise = v["EKF_GBIAS_NOISE"]
        self.abias_noise = v["EKF_ABIAS_NOISE"]
        self.gps_p_noise = v["EKF_GPS_P_NOISE"]
        self.gps_v_noise = v["EKF_GPS_V_NOISE"]
        self.baro_noise = v["EKF_BARO_NOISE"]
        self.mag_noise = v["EKF_MAG_NOISE"]
        self.mage_noise = v["EKF_MAGE_NOISE"]
        self.pos_sigma_max = v["EKF_POS_SIG_MAX"]
        self._ph_max = self.pos_sigma_max * self.pos_sigma_max
        self.dr_timeout = v["EKF_DR_TIMEOUT"]
        self.cov_dt = 1.0 / v["EKF_COV_HZ"]
        self._cov_due = self.cov_dt - 1e-9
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
        self._p = [0.0, 0.0, 0.0]
        self._v = [0.0, 0.0, 0.0]
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        self._bg = [0.0, 0.0, 0.0]
        self._ba = [0.0, 0.0, 0.0]
        self._m = [0.0, 0.0, 0.0]
        self._have_field = False
        self._omega = (0.0, 0.0, 0.0)
        self._acc = (0.0, 0.0, 0.0)
        self.P.fill(0.0)
        self._ph = math.inf              # P[0,0] + P[1,1], refreshed whenever P changes
        self._attv = math.inf            # max(P[6,6], P[7,7])
        self._ncov = 0
        self._bad = False
        self._dirty = False              # P changed since the health figures were refreshed
        self._cov_job = None             # (T, dV, sum dt^2, R) of a due covariance prediction
        self._qsum = [0.0] * 6           # process noise not yet added (see _run_cov)
        # deferred work of the last frame (see _run_pending)
        self._pend = False
        self._pend_mag = self._pend_baro = self._pend_const = False
        self._pend_gps = None
        self._pend_t = 0.0
        # covariance prediction accumulators
        self._acc_T = 0.0
        self._dvx = self._dvy = self._dvz = 0.0
        self._dt2 = 0.0
        # magnetometer accumulator (samples rotated into NED)
        self._t_mag_fused = -math.inf
        self._msum = [0.0, 0.0, 0.0]
        self._mn = 0
        self._t_dec = -math.inf
        # barometer accumulator (innovations + running correction sum at the sample)
        self._t_baro_fused = -math.inf
        self._bsum = 0.0
        self._bn = 0
        self._t_baro_reject0: float | None = None
        # delayed-state history: (t, p - S_p, v - S_v), S = running sum of applied p/v corrections
        self._hist = [None] * _HIST_LEN
        self._hi = 0
        self._hn = 0
        self._hk = 0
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
        self.resets = {"gps_pos": 0, "baro": 0, "nan": 0}
        self.frames_skipped = 0

    # -- public diagnostics -------------------------------------------------------------------
    @property
    def gyro_bias(self):
        return tuple(self._bg)

    @property
    def accel_bias(self):
        return tuple(self._ba)

    @property
    def mag_field(self):
        return tuple(self._m)

    def sigmas(self):
        d = np.sqrt(np.maximum(self._Pd, 0.0)).tolist()
        return d[0:3], d[3:6], d[6:9]

    def _pos_ok(self, t: float) -> bool:
        return (self._aligned and self._have_gps and t - self._t_gps <= self.dr_timeout
                and self._ph < self.pos_sigma_max * self.pos_sigma_max)

    def health(self) -> dict[str, bool]:
        t = self._t_last if self._t_last is not None else -math.inf
        att = self._aligned and self._attv < _ATT_SIGMA_OK * _ATT_SIGMA_OK
        pos = self._pos_ok(t)
        gps = t - self._t_gps < _GPS_TIMEOUT_S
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
        xx, yy, zz = x * x, y * y, z * z
        xy, xz, yz, wx, wy, wz = x * y, x * z, y * z, w * x, w * y, w * z
        self._R = (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy),
                   2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx),
                   2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy))

    def _refresh(self) -> None:
        """Cached P-derived health figures (P changed)."""
        P = self.P
        self._ph = P.item(0) + P.item(N + 1)
        a, b = P.item(6 * (N + 1)), P.item(7 * (N + 1))
        self._attv = a if a > b else b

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
        have_mag = (m is not None and _finite3(m)
                    and (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) > _MAG_MIN_N * _MAG_MIN_N)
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
        self._refresh()

    def _init_field(self, zn: float, ze: float, zd: float) -> None:
        """Earth-field states from the NED-rotated field mean z (tilt converged). The horizontal
        part is turned to the declination (the azimuth of z is off by the yaw error, which the
        first fusions then correct); the tilt error is in z: m_true = z - [z]x dtheta_tilt, so the
        field error is given that correlation (cross-covariance -[z]x P_tilt,x) plus
        _FIELD_SIGMA0 on each axis."""
        mh = math.sqrt(zn * zn + ze * ze)
        mn, me, md = mh * self._dec_c, mh * self._dec_s, zd
        self._m = [mn, me, md]
        M = np.array(((0.0, -md), (md, 0.0), (-me, mn)))      # [m]x, north/east rotation columns
        P = self.P
        P[M0:M0 + 3, :] = 0.0
        P[:, M0:M0 + 3] = 0.0
        C = -M @ P[A0:A0 + 2, :]
        P[M0:M0 + 3, :] = C
        P[:, M0:M0 + 3] = C.T
        P[M0:M0 + 3, M0:M0 + 3] = (M @ P[A0:A0 + 2, A0:A0 + 2] @ M.T
                                   + (_FIELD_SIGMA0 ** 2) * np.eye(3))
        self._have_field = True

    # history of the nominal p, v (minus the running correction sum) for the delayed GPS
    def _push_hist(self, t: float) -> None:
        p, v, S = self._p, self._v, self._S
        self._hist[self._hi] = (t, p[0] - S[0], p[1] - S[1], p[2] - S[2],
                                v[0] - S[3], v[1] - S[4], v[2] - S[5])
        self._hi = (self._hi + 1) % _HIST_LEN
        if self._hn < _HIST_LEN:
            self._hn += 1

    def _hist_entry(self, tf: float):
        """The newest history entry at or before tf (the oldest kept if none), None if tf is
        not in the past."""
        n = self._hn
        if n == 0 or tf >= self._t_last:
            return None
        hist = self._hist
        i = self._hi
        ent = None
        for _ in range(n):
            i = (i - 1) % _HIST_LEN
            e = hist[i]
            ent = e
            if e[0] <= tf:
                break
        return ent

    def _at(self, ent, tf: float):
        """Nominal p, v at tf from a history entry plus the corrections applied since."""
        p, v, S = self._p, self._v, self._S
        if ent is None:
            return p[0], p[1], p[2], v[0], v[1], v[2]
        h = tf - ent[0]
        if h < 0.0:
            h = 0.0
        vx, vy, vz = ent[4] + S[3], ent[5] + S[4], ent[6] + S[5]
        return (ent[1] + S[0] + vx * h, ent[2] + S[1] + vy * h, ent[3] + S[2] + vz * h,
                vx, vy, vz)

    def _lookup(self, tf: float):
        return self._at(self._hist_entry(tf), tf)

    def _predict_cov(self) -> None:
        """A covariance prediction is due: snapshot the accumulated IMU deltas and the attitude;
        the prediction itself runs in idle_work() (the loop calls it while the physics steps) or
        at the start of the next update(), whichever comes first, so the results do not depend
        on whether idle_work() is called."""
        if self._cov_job is not None:
            self._run_cov()
        T = self._acc_T
        if T <= 0.0:
            return
        self._cov_job = (T, self._dvx, self._dvy, self._dvz, self._dt2, self._R)
        self._pend = True
        self._acc_T = 0.0
        self._dvx = self._dvy = self._dvz = 0.0
        self._dt2 = 0.0

    def idle_work(self) -> None:
        """Run the pending work of the last update() now: the covariance prediction that came
        due and the measurement fusions of that frame (call between frames, e.g. while the
        physics steps, as the autopilot loop does; optional: the next update() runs it first
        otherwise, so the results do not depend on whether or when it is called)."""
        if self._pend:
            self._run_pending()

    def _run_pending(self) -> None:
        """The deferred part of a frame, in the order it would have run inside update(): the
        covariance prediction, then magnetometer, barometer, GPS and CONST_POS fusions, all
        against the state at the end of that frame. The estimate returned for a frame is
        therefore the prediction before that frame's fusions (4 ms at 250 Hz)."""
        self._pend = False
        if self._cov_job is not None:
            self._run_cov()
        t = self._pend_t
        if self._pend_mag:
            self._pend_mag = False
            self._mag_fuse(t)
        if self._pend_baro:
            self._pend_baro = False
            self._baro_fuse(t)
        g = self._pend_gps
        if g is not None:
            self._pend_gps = None
            self._gps(g, t)
        if self._pend_const:
            self._pend_const = False
            if not self._have_gps:
                # CONST_POS_MODE: hold the horizontal position at the alignment point
                rc = _CONST_POS_NOISE * _CONST_POS_NOISE
                self._fuse_unit(P0, -self._p[0], rc, force=True)
                self._fuse_unit(P0 + 1, -self._p[1], rc, force=True)
                if not self._have_z:
                    self._fuse_unit(P0 + 2, -self._p[2], rc, force=True)
        if self._dirty:
            self._dirty = False
            self._refresh()

    def _run_cov(self) -> None:
        T, dvx, dvy, dvz, dt2, R = self._cov_job
        self._cov_job = None
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = R
        # F = I + (p <- T v) + (v <- -[dV]x dtheta - R T dba) + (dtheta <- -R T dbg)
        a00, a01, a02 = -r00 * T, -r01 * T, -r02 * T
        a10, a11, a12 = -r10 * T, -r11 * T, -r12 * T
        a20, a21, a22 = -r20 * T, -r21 * T, -r22 * T
        self._Ff[_F_IDX] = (T, T, T, dvz, -dvy, -dvz, dvx, dvy, -dvx,
                            a00, a01, a02, a10, a11, a12, a20, a21, a22,
                            a00, a01, a02, a10, a11, a12, a20, a21, a22)
        P, tmp = self.P, self._tmp
        np.dot(self._F, P, out=tmp)
        np.dot(tmp, self._FT, out=P)
        qv = self.acc_noise * self.acc_noise * dt2
        qa = self.gyro_noise * self.gyro_noise * dt2
        qbg = self.gbias_noise * self.gbias_noise * T
        qba = self.abias_noise * self.abias_noise * T
        qm = self.mage_noise * self.mage_noise * T if self._have_field else 0.0
        qp = 1e-9 * T
        # process noise summed here and added to the diagonal with the symmetrisation, every
        # _SYM_EVERY predictions (0.1 s at 50 Hz: one numpy call instead of one per prediction)
        q = self._qsum
        q[0] += qp
        q[1] += qv
        q[2] += qa
        q[3] += qbg
        q[4] += qba
        q[5] += qm
        self._ncov += 1
        if self._ncov >= _SYM_EVERY:
            self._ncov = 0
            self._fix_cov()
        self._dirty = True

    def _fix_cov(self) -> None:
        """Symmetrise, add the process noise summed since the last call, range/NaN check."""
        P, tmp = self.P, self._tmp
        np.add(P, P.T, out=tmp)
        np.multiply(tmp, 0.5, out=P)
        d = self._Pd
        qp, qv, qa, qbg, qba, qm = self._qsum
        self._qsum = [0.0] * 6
        np.add(d, (qp, qp, qp, qv, qv, qv, qa, qa, qa, qbg, qbg, qbg, qba, qba, qba,
                   qm, qm, qm), out=d)
        lo, hi = d.min(), d.max()
        if not (lo - lo == 0.0 and hi - hi == 0.0):
            self._bad = True
        elif lo < _VAR_MIN or hi > _VAR_MAX:
            np.clip(d, _VAR_MIN, _VAR_MAX, out=d)

    def _inject(self, k, y: float):
        """Add the error-state correction dx = k * y (k: 18 floats) to the nominal state; returns
        the attitude part of dx."""
        p, v, S = self._p, self._v, self._S
        a, b, c = k[0] * y, k[1] * y, k[2] * y
        p[0] += a
        p[1] += b
        p[2] += c
        S[0] += a
        S[1] += b
        S[2] += c
        a, b, c = k[3] * y, k[4] * y, k[5] * y
        v[0] += a
        v[1] += b
        v[2] += c
        S[3] += a
        S[4] += b
        S[5] += c
        ax, ay, az = k[6] * y, k[7] * y, k[8] * y
        if ax != 0.0 or ay != 0.0 or az != 0.0:
            # q <- exp(dtheta) * q (dtheta in NED)
            an = math.sqrt(ax * ax + ay * ay + az * az)
            ha = 0.5 * an
            sc = math.sin(ha) / an if an > 1e-12 else 0.5
            dw, ex, ey, ez = math.cos(ha), ax * sc, ay * sc, az * sc
            qw, qx, qy, qz = self._q
            self._set_q(dw * qw - ex * qx - ey * qy - ez * qz,
                        dw * qx + ex * qw + ey * qz - ez * qy,
                        dw * qy - ex * qz + ey * qw + ez * qx,
                        dw * qz + ex * qy - ey * qx + ez * qw)
        bg, ba = self._bg, self._ba
        for b, j, lim in ((bg, 9, _GBIAS_MAX), (ba, 12, _ABIAS_MAX)):
            x0, x1, x2 = b[0] + k[j] * y, b[1] + k[j + 1] * y, b[2] + k[j + 2] * y
            b[0] = x0 if -lim <= x0 <= lim else (lim if x0 > 0.0 else -lim)
            b[1] = x1 if -lim <= x1 <= lim else (lim if x1 > 0.0 else -lim)
            b[2] = x2 if -lim <= x2 <= lim else (lim if x2 > 0.0 else -lim)
        if self._have_field:
            m = self._m
            m[0] += k[15] * y
            m[1] += k[16] * y
            m[2] += k[17] * y
        return ax, ay, az

    def _fuse_unit(self, i: int, y: float, r: float, force: bool = False):
        """Scalar update of state i with innovation y and noise variance r. Returns the test ratio
        (negative if rejected)."""
        row = self._rows[i]                      # = P[:, i] (symmetric)
        S = row.item(i) + r
        ratio = y * y / (self._gate2 * S)
        if ratio > 1.0 and not force:
            return -ratio
        k = row.copy()                           # P h (h = e_i); K = k / S
        _dger(-1.0 / S, k, k, a=self._PT, overwrite_a=1)     # P <- P - k k^T / S, in place
        self._inject(k.tolist(), y / S)
        self._dirty = True
        return ratio

    def _h_ratio(self, h, idx, val, y: float, r: float):
        """(test ratio, S, P h) of a measurement row h (nonzero entries idx -> val)."""
        for i, x in zip(idx, val):
            h[i] = x
        pht = self.P.dot(h)
        S = r
        for i, x in zip(idx, val):
            h[i] = 0.0
            S += x * pht.item(i)
        return y * y / (self._gate2 * S), S, pht

    def _fuse_h(self, idx, val, y: float, r: float, force: bool = False):
        """Scalar update with a sparse measurement row h; returns (test ratio, injected dtheta);
        the ratio is negative if rejected."""
        ratio, S, pht = self._h_ratio(self._h, idx, val, y, r)
        if ratio > 1.0 and not force:
            return -ratio, None
        _dger(-1.0 / S, pht, pht, a=self._PT, overwrite_a=1)     # P <- P - P h h^T P / S
        dth = self._inject(pht.tolist(), y / S)
        self._dirty = True
        return ratio, dth

    def _reset_horiz(self, n, e, vn, ve, tf: float, var_p: float, var_v: float) -> None:
        px, py, _, vx, vy, _ = self._lookup(tf)
        dx = [0.0] * N
        dx[0], dx[1], dx[3], dx[4] = n - px, e - py, vn - vx, ve - vy
        self._inject(dx, 1.0)
        P = self.P
        for i in (0, 1, 3, 4):
            P[i, :] = 0.0
            P[:, i] = 0.0
        P[0, 0] = P[1, 1] = var_p
        P[3, 3] = P[4, 4] = var_v
        self._refresh()

    def _set_z(self, z: float, var: float) -> None:
        dx = [0.0] * N
        dx[2] = z
        self._inject(dx, 1.0)
        P = self.P
        P[2, :] = 0.0
        P[:, 2] = 0.0
        P[2, 2] = var
        self._have_z = True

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
                pz = self._lookup(tf)[2]
                self._set_z(d - pz, rv)
            self._have_gps = True
            self._t_gps = t
            return
        gap = t - self._t_gps > _GPS_GAP_S
        ent = self._hist_entry(tf)         # the fix's time in the history (once)
        at = self._at
        # velocity
        tr_v = 0.0
        for i, z in ((0, vn), (1, ve), (2, vd)):
            hv = at(ent, tf)
            r = self._fuse_unit(V0 + i, z - hv[3 + i], rvel)
            if r < 0.0:
                self.rejected["gps_vel"] += 1
            tr_v = max(tr_v, abs(r))
        self.test_ratio["vel"] = tr_v
        # horizontal position
        px, py, pz, _, _, _ = at(ent, tf)
        en, ee = n - px, e - py
        P = self.P
        Sh = max(P.item(0), P.item(N + 1)) + rh
        ratio_h = (en * en + ee * ee) / (self._gate2 * Sh)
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
            px, py, pz, _, _, _ = at(ent, tf)
            self._fuse_unit(P0 + 1, e - py, rh, force=True)
            self._t_gps = t
        # vertical position (GPS altitude; alone if there is no barometer)
        px, py, pz, _, _, _ = at(ent, tf)
        rv_eff = rv if t - self._t_baro > _BARO_TIMEOUT_S else rv * 4.0
        r = self._fuse_unit(P0 + 2, d - pz, rv_eff)
        self.test_ratio["pos_v"] = abs(r)

    def _baro(self, alt: float, t: float) -> None:
        z = self.origin.alt_amsl_m - alt
        self._t_baro = t
        if not self._have_z:
            self._set_z(z - self._p[2], self.baro_noise * self.baro_noise)
            self._refresh()
            return
        self._bsum += z - self._p[2] + self._S[2]
        self._bn += 1

    def _mag_fuse(self, t: float) -> None:
        """Fuse the mean of the NED-rotated samples since the last fusion (3 sequential axes, the
        first rejected axis stops the fusion), then the declination pseudo-measurement."""
        n = self._mn
        s = self._msum
        zn, ze, zd = s[0] / n, s[1] / n, s[2] / n
        self._msum = [0.0, 0.0, 0.0]
        self._mn = 0
        if not self._have_field:
            if self._attv < _FIELD_INIT_TILT_SIG * _FIELD_INIT_TILT_SIG and t - self._t_align > 5.0:
                self._init_field(zn, ze, zd)
                self._refresh()
            else:
                self._mag_heading(zn, ze, zd, n)
            return
        r = self.mag_noise * self.mag_noise / n
        m = self._m
        worst = 0.0
        # z = m + [m]x dtheta: after each axis' correction the sample mean is re-rotated with the
        # corrected attitude (z <- exp(dtheta) z) and the next axis uses the corrected field
        for axis in range(3):
            mn, me, md = m
            if axis == 0:
                idx, val, y = (A0 + 1, A0 + 2, M0), (-md, me, 1.0), zn - mn
            elif axis == 1:
                idx, val, y = (A0, A0 + 2, M0 + 1), (md, -mn, 1.0), ze - me
            else:
                idx, val, y = (A0, A0 + 1, M0 + 2), (-me, mn, 1.0), zd - md
            ratio, dth = self._fuse_h(idx, val, y, r)
            if ratio < 0.0:
                self.rejected["mag"] += 1
                worst = -ratio
                break
            worst = max(worst, ratio)
            ax, ay, az = dth
            zn, ze, zd = (zn + ay * zd - az * ze, ze + az * zn - ax * zd,
                          zd + ax * ze - ay * zn)
        self.test_ratio["mag"] = worst
        # declination: the field's azimuth is EST_MAG_DEC (1 Hz)
        if t - self._t_dec < _DEC_PERIOD_S:
            return
        self._t_dec = t
        mn, me = m[0], m[1]
        mh2 = mn * mn + me * me
        if mh2 > 1e-6:
            c, s_ = self._dec_c, self._dec_s
            err = math.atan2(me * c - mn * s_, mn * c + me * s_)     # azimuth - dec
            self._fuse_h((M0, M0 + 1), (-me / mh2, mn / mh2), -err, _DEC_NOISE * _DEC_NOISE,
                         force=True)

    def _mag_heading(self, mn: float, me: float, md: float, n: int) -> None:
        """Until the tilt has converged: yaw-only fusion (PX4 321-yaw style) of the heading of the
        NED-rotated field mean minus the declination (cannot disturb roll/pitch). Jacobian of the
        Euler yaw w.r.t. the NED rotation error: d psi = dth_d + tan(theta) (cos(psi) dth_n +
        sin(psi) dth_e); the tilt uncertainty times the field's tilt sensitivity (m_d / m_h)
        counts as extra measurement noise."""
        mh2 = mn * mn + me * me
        if mh2 < 0.01 * (mh2 + md * md):
            return
        c, s = self._dec_c, self._dec_s
        err = math.atan2(me * c - mn * s, mn * c + me * s)       # est - true yaw
        r20 = self._R[6]
        cth2 = 1.0 - r20 * r20
        if cth2 < 0.01:
            return
        tth = -r20 / math.sqrt(cth2)
        cps, sps = self._R[0], self._R[3]
        nps = math.sqrt(cps * cps + sps * sps)
        if nps > 1e-9:
            cps, sps = cps / nps, sps / nps
        k = md / mh2
        P = self.P
        rr = (self.mag_noise * self.mag_noise / (mh2 * n)
              + k * k * (mn * mn * P.item(A0 * (N + 1)) + me * me * P.item((A0 + 1) * (N + 1))))
        ratio, _ = self._fuse_h((A0, A0 + 1, A0 + 2), (tth * cps, tth * sps, 1.0), -err, rr)
        if ratio < 0.0:
            self.rejected["mag"] += 1
        self.test_ratio["mag"] = abs(ratio)

    def _baro_fuse(self, t: float) -> None:
        """Fuse the mean of the barometer innovations since the last fusion (noise / n). Each
        innovation was taken against the nominal height at its sample time; corrections applied
        since then (running sum S) are taken off, as for the delayed GPS. Rejected for more than
        _BARO_REJECT_RESET_S (e.g. a touchdown transient integrated into the height beyond the
        gate): the height is reset to the barometer and the vertical velocity uncertainty
        reopened, so GPS velocity is accepted again (counted in resets['baro'])."""
        n = self._bn
        y = self._bsum / n - self._S[2]
        self._bsum = 0.0
        self._bn = 0
        rb = self.baro_noise * self.baro_noise / n
        r = self._fuse_unit(P0 + 2, y, rb)
        self.test_ratio["pos_v"] = abs(r)
        if r >= 0.0:
            self._t_baro_reject0 = None
            return
        self.rejected["baro"] += 1
        if self._t_baro_reject0 is None:
            self._t_baro_reject0 = t
        elif t - self._t_baro_reject0 > _BARO_REJECT_RESET_S:
            self._t_baro_reject0 = None
            self.resets["baro"] += 1
            self._set_z(y, self.baro_noise * self.baro_noise)
            P = self.P
            P[V0 + 2, :] = 0.0
            P[:, V0 + 2] = 0.0
            P[V0 + 2, V0 + 2] = _VZ_RESET_SIGMA * _VZ_RESET_SIGMA
            self._refresh()

    def _estimate(self, t: float) -> Estimate:
        return Estimate(t, tuple(self._p), tuple(self._v), self._q, self._omega, self._acc,
                        self._aligned, self._pos_ok(t))

    def _invalid(self, t: float) -> Estimate:
        return Estimate(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), self._q, (0.0, 0.0, 0.0),
                        (0.0, 0.0, 0.0), False, False)

    # -- the per-frame step -------------------------------------------------------------------
    def update(self, frame: SensorFrame) -> Estimate:
        t = frame.time_s
        if t - t != 0.0:
            self.frames_skipped += 1
            return self._estimate(self._t_last if self._t_last is not None else 0.0)
        if self._pend:
            self._run_pending()
        if not self._aligned:
            self._try_align(frame)
            self._t_last = t
            if not self._aligned:
                return self._invalid(t)
            self._push_hist(t)
        dt = t - self._t_last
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
            # attitude: q <- q * exp(w dt)
            ox, oy, oz = wx * dt, wy * dt, wz * dt
            on = math.sqrt(ox * ox + oy * oy + oz * oz)
            if on > 1e-15:
                # specific force at mid-step, in the end-of-step body axes (second order):
                # R_mid f = R_end exp(-w dt / 2) f ~ R_end (f - (w dt / 2) x f)
                hx, hy, hz = 0.5 * ox, 0.5 * oy, 0.5 * oz
                fx, fy, fz = (fx - (hy * fz - hz * fy), fy - (hz * fx - hx * fz),
                              fz - (hx * fy - hy * fx))
                ha = 0.5 * on
                sc = math.sin(ha) / on
                dw, dx, dy, dz = math.cos(ha), ox * sc, oy * sc, oz * sc
                qw, qx, qy, qz = self._q
                w = qw * dw - qx * dx - qy * dy - qz * dz
                x = qw * dx + qx * dw + qy * dz - qz * dy
                y = qw * dy - qx * dz + qy * dw + qz * dx
                z = qw * dz + qx * dy - qy * dx + qz * dw
                # |q| stays 1 to rounding (unit * unit); one Newton step of 1/sqrt keeps it there
                n = 1.5 - 0.5 * (w * w + x * x + y * y + z * z)
                if w < 0.0:
                    n = -n
                w, x, y, z = w * n, x * n, y * n, z * n
                self._q = (w, x, y, z)
                xx, yy, zz = x * x, y * y, z * z
                xy, xz, yz, wx_, wy_, wz_ = x * y, x * z, y * z, w * x, w * y, w * z
                r00, r01, r02 = 1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz_), 2.0 * (xz + wy_)
                r10, r11, r12 = 2.0 * (xy + wz_), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx_)
                r20, r21, r22 = 2.0 * (xz - wy_), 2.0 * (yz + wx_), 1.0 - 2.0 * (xx + yy)
                self._R = (r00, r01, r02, r10, r11, r12, r20, r21, r22)
            else:
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
            an = r00 * fx + r01 * fy + r02 * fz
            ae = r10 * fx + r11 * fy + r12 * fz
            ad = r20 * fx + r21 * fy + r22 * fz
            az = ad + G
            self._acc = (an, ae, az)
            p, v = self._p, self._v
            h = 0.5 * dt * dt
            p[0] += v[0] * dt + an * h
            p[1] += v[1] * dt + ae * h
            p[2] += v[2] * dt + az * h
            v[0] += an * dt
            v[1] += ae * dt
            v[2] += az * dt
            # covariance accumulators (noise: per-sample variance x dt^2, summed)
            self._dvx += an * dt
            self._dvy += ae * dt
            self._dvz += ad * dt
            self._dt2 += dt * dt
            T = self._acc_T + dt
            self._acc_T = T
            if T >= self._cov_due:
                self._predict_cov()
        else:
            self.frames_skipped += 1
            if dt != 0.0:
                self._t_last = t
        # --- aiding
        m = frame.mag_frd_gauss
        if m is not None:
            mx, my, mz = m
            mm = mx * mx + my * my + mz * mz
            if mm - mm == 0.0 and mm > _MAG_MIN_N * _MAG_MIN_N:
                r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
                s_ = self._msum
                s_[0] += r00 * mx + r01 * my + r02 * mz
                s_[1] += r10 * mx + r11 * my + r12 * mz
                s_[2] += r20 * mx + r21 * my + r22 * mz
                self._mn += 1
        # the fusions themselves are deferred to idle_work() / the next update() (see there)
        if self._mn and t - self._t_mag_fused >= MAG_FUSE_PERIOD_S:
            self._t_mag_fused = t
            self._pend_mag = self._pend = True
        ba_ = frame.baro_alt_m
        if ba_ is not None and ba_ - ba_ == 0.0:
            self._baro(ba_, t)
        if self._bn and t - self._t_baro_fused >= BARO_FUSE_PERIOD_S:
            self._t_baro_fused = t
            self._pend_baro = self._pend = True
        g = frame.gps
        if g is not None:
            self._pend_gps = g
            self._pend = True
        if not self._have_gps and t - self._t_const >= 1.0 / _CONST_POS_HZ:
            self._t_const = t
            self._pend_const = self._pend = True
        self._pend_t = t
        # --- sanity
        p, v, q = self._p, self._v, self._q
        chk = p[0] + p[1] + p[2] + v[0] + v[1] + v[2] + q[0] + q[1] + q[2] + q[3]
        if chk - chk != 0.0 or self._bad:
            n_nan = self.resets["nan"] + 1
            self.reset()
            self.resets["nan"] = n_nan
            return Estimate(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0),
                            (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False, False)
        if self._dirty:
            self._dirty = False
            self._refresh()
        # history every _HIST_EVERY frames (inline _push_hist; a lookup extrapolates from the
        # entry at or before the fix time with its velocity: < 1 mm over 16 ms) and the estimate
        # (inline _pos_ok)
        k = self._hk + 1
        if k >= _HIST_EVERY:
            k = 0
            S = self._S
            i = self._hi
            self._hist[i] = (t, p[0] - S[0], p[1] - S[1], p[2] - S[2],
                             v[0] - S[3], v[1] - S[4], v[2] - S[5])
            self._hi = i + 1 if i + 1 < _HIST_LEN else 0
            if self._hn < _HIST_LEN:
                self._hn += 1
        self._hk = k
        return Estimate(t, (p[0], p[1], p[2]), (v[0], v[1], v[2]), q, self._omega, self._acc,
                        True, self._have_gps and t - self._t_gps <= self.dr_timeout
                        and self._ph < self._ph_max)
