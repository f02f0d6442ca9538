"""`complementary` estimator: attitude, velocity and position from the simulated sensors only.

Attitude: Mahony nonlinear complementary filter on the quaternion. The gyro (minus a learned bias)
is integrated exactly (q <- q * exp(w dt / 2)); roll/pitch are pulled towards the direction of the
measured specific force, compared with the expected one R^T (a_kin - g) where a_kin is the
kinematic acceleration differentiated from GPS velocity (zero without GPS). The accelerometer
correction is faded out linearly as |f| departs from |a_kin - g| (manoeuvres). Heading is pulled
towards the magnetometer using only the horizontal (NED) component of the measured field, applied
about the NED down axis so it cannot disturb roll/pitch. Gyro bias is the integral of both
corrections (Mahony k_I), learned only while rotation rates and errors are small.

Position/velocity: strapdown a_ned = R f + g - (0, 0, b_az) integrated every frame, corrected by
  * GPS (lat/lon/alt AMSL -> NED about the origin): NE position and NED velocity, compared with the
    state the filter had when the fix was taken (history buffer; fixes are gps_latency old), as a
    second-order complementary filter (position time constant EST_POS_TC, velocity EST_VEL_TC);
  * barometer altitude (z = origin_alt - baro_alt): third-order complementary filter on down
    position, down velocity and the down accelerometer bias (time constant EST_BARO_TC). Without a
    barometer (no sample for 1 s) the GPS altitude takes its place.
Corrections computed against the delayed state are applied to the current state as shifts; the
history stores states minus the running sum of shifts, so later look-ups see them too (O(1)).

The per-frame path is plain-float Python (no numpy): ~5 us per update() at 250 Hz and 1 kHz.
Parameters are read at construction (and by `load_params`); names and defaults in DEFAULTS.
"""
from __future__ import annotations

import math
from collections import deque

from autopilot.estimation.base import Estimator, param_or_default
from autopilot.types import Estimate, SensorFrame
from sitl.geo import GeoOrigin, geodetic_to_ned
from sitl.geometry import G, euler_to_quat
from sitl.geometry import finite3 as _finite3
from sitl.geometry import quat_to_rot as rotation_tuple

# name -> default. Units: EST_ATT_KP, EST_MAG_KP [1/s]; EST_GYRO_KI [1/s^2]; EST_ACC_GATE [g];
# EST_POS_TC, EST_VEL_TC, EST_BARO_TC [s]; EST_MAG_DEC [deg].
DEFAULTS: dict[str, float] = {
    "EST_ATT_KP": 0.5,      # accelerometer (gravity) roll/pitch correction gain
    "EST_MAG_KP": 0.3,      # magnetometer heading correction gain
    "EST_GYRO_KI": 0.05,    # gyro bias learning gain (integral of the corrections)
    "EST_ACC_GATE": 0.3,    # | |f| - |a_kin - g| | at which the accel correction reaches zero [g]
    "EST_POS_TC": 1.0,      # GPS horizontal position blending time constant
    "EST_VEL_TC": 0.5,      # GPS velocity blending time constant
    "EST_BARO_TC": 2.0,     # barometer altitude blending time constant (also z accel bias)
    "EST_MAG_DEC": 11.94,   # magnetic declination, east positive (true = magnetic heading + dec);
                            # default: the simulator's WMM field at its default home (Canberra)
}

# fixed design constants (not parameters)
_DT_MAX = 0.1               # larger frame gaps skip the prediction (a pause, not a step)
_BIAS_MAX = 0.1             # gyro bias clamp [rad/s]
_ABIAS_MAX = 1.0            # down accelerometer bias clamp [m/s^2]
_BIAS_SPIN_MAX = 0.35       # learn gyro bias only below this rotation rate [rad/s]
_BIAS_ERR_MAX = 0.35        # ... and only from corrections smaller than this [rad]
_MAG_WAIT_S = 1.0           # initialise with yaw 0 if no magnetometer sample within this time
_MAG_GATE = 0.5             # reject mag samples whose norm differs from the initial by > 50 %
_GPS_TIMEOUT_S = 1.0        # 'gps' health: a usable fix within this time
_POS_TIMEOUT_S = 5.0        # position stays valid (dead reckoning) this long after the last fix
_BARO_TIMEOUT_S = 1.0       # no baro sample this long -> GPS altitude drives the vertical
_GPS_RESET_M = 25.0         # horizontal innovation that snaps the state to GPS instead of blending
_DACC_TC = 0.5              # low-pass time constant of the GPS-observed acceleration error [s]
_DACC_STALE_S = 0.5         # without a fix this long, roll/pitch fall back to plain gravity
_HIST_LEN = 1024            # predicted-state history (frames); ~1 s at 1 kHz


def _param(params, name: str) -> float:
    return param_or_default(params, name, DEFAULTS)


class ComplementaryEstimator(Estimator):
    name = "complementary"

    def __init__(self, origin: GeoOrigin, params=None):
        self.origin = origin
        self.load_params(params)
        self.reset()

    # -- configuration ------------------------------------------------------------------------
    param_prefixes = ("EST_", "EKF_")

    def configure(self, params) -> None:
        self.load_params(params)

    def load_params(self, params) -> None:
        """(Re)read the gains; safe to call between frames (e.g. from a param-change listener)."""
        self.kp_acc = max(0.0, _param(params, "EST_ATT_KP"))
        self.kp_mag = max(0.0, _param(params, "EST_MAG_KP"))
        self.ki_gyro = max(0.0, _param(params, "EST_GYRO_KI"))
        self.acc_gate = max(1e-3, _param(params, "EST_ACC_GATE")) * G
        self.tau_pos = max(0.05, _param(params, "EST_POS_TC"))
        self.tau_vel = max(0.02, _param(params, "EST_VEL_TC"))
        self.tau_baro = max(0.05, _param(params, "EST_BARO_TC"))
        dec = math.radians(_param(params, "EST_MAG_DEC"))
        self._dec_c = math.cos(dec)
        self._dec_s = math.sin(dec)

    def reset(self) -> None:
        self._init = False
        self._t0: float | None = None
        self._acc_sum = [0.0, 0.0, 0.0, 0]
        self._t_last: float | None = None
        # attitude
        self._q = (1.0, 0.0, 0.0, 0.0)
        self._R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        self._b = (0.0, 0.0, 0.0)
        self._mag_norm0 = 0.0
        self._t_mag: float | None = None
        # translation
        self._p = (0.0, 0.0, 0.0)
        self._v = (0.0, 0.0, 0.0)
        self._baz = 0.0
        self._S = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)     # running sum of applied p/v shifts
        self._hist: deque = deque(maxlen=_HIST_LEN)
        self._dacc = (0.0, 0.0, 0.0)                 # GPS-observed strapdown accel error (NED)
        self._dacc_until = -math.inf
        self._gps_prev: tuple | None = None          # (t_fix, vn, ve, vd, strapdown v at t_fix)
        self._t_gps_rx = -math.inf                   # frame time the last good fix arrived
        self._have_gps = False
        self._t_baro = -math.inf
        self._have_baro = False
        self._have_z = False                         # vertical initialised (baro or GPS)
        self._omega = (0.0, 0.0, 0.0)
        self._acc = (0.0, 0.0, 0.0)
        self.gps_innovation = (0.0, 0.0, 0.0, 0.0, 0.0)   # (dn, de, dvn, dve, dvd) at last fix
        self.frames_skipped = 0

    # -- diagnostics --------------------------------------------------------------------------
    @property
    def gyro_bias(self) -> tuple[float, float, float]:
        return self._b

    @property
    def accel_bias_down(self) -> float:
        return self._baz

    def set_attitude(self, q) -> None:
        """Force the attitude estimate (tests, or an external alignment); marks it initialised."""
        w, x, y, z = (float(c) for c in q)
        n = math.sqrt(w * w + x * x + y * y + z * z)
        self._set_q(w / n, x / n, y / n, z / n)
        self._init = True

    def health(self) -> dict[str, bool]:
        t = self._t_last if self._t_last is not None else -math.inf
        return {"attitude": self._init,
                "position": self._have_gps and t - self._t_gps_rx < _POS_TIMEOUT_S,
                "gps": t - self._t_gps_rx < _GPS_TIMEOUT_S}

    # -- internals ----------------------------------------------------------------------------
    def _set_q(self, w, x, y, z) -> None:
        self._q = (w, x, y, z)
        self._R = rotation_tuple(w, x, y, z)

    def _try_init(self, frame: SensorFrame) -> None:
        t = frame.time_s
        if self._t0 is None:
            self._t0 = t
        f = frame.accel_frd_m_s2
        if _finite3(f):
            s = self._acc_sum
            s[0] += f[0]
            s[1] += f[1]
            s[2] += f[2]
            s[3] += 1
        m = frame.mag_frd_gauss
        have_mag = m is not None and _finite3(m) and (m[0] * m[0] + m[1] * m[1] + m[2] * m[2]) > 1e-12
        s = self._acc_sum
        if s[3] == 0 or not (have_mag or t - self._t0 >= _MAG_WAIT_S):
            return
        fx, fy, fz = s[0] / s[3], s[1] / s[3], s[2] / s[3]
        if fx * fx + fy * fy + fz * fz < 1.0:        # no usable gravity reading (free fall?)
            return
        roll = math.atan2(-fy, -fz)
        pitch = math.atan2(fx, math.sqrt(fy * fy + fz * fz))
        yaw = 0.0
        if have_mag:
            mx, my, mz = m
            cr, sr, cp, sp = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch)
            hx = mx * cp + my * sr * sp + mz * cr * sp
            hy = my * cr - mz * sr
            if hx * hx + hy * hy > 1e-12:
                yaw = math.atan2(-hy, hx) + math.atan2(self._dec_s, self._dec_c)
            self._mag_norm0 = math.sqrt(mx * mx + my * my + mz * mz)
            self._t_mag = t
        self._set_q(*euler_to_quat(roll, pitch, yaw))
        self._init = True

    def _lookup(self, tf: float, t: float):
        """Filter state (p, v) at time tf, including all shifts applied since then."""
        px, py, pz = self._p
        vx, vy, vz = self._v
        if tf >= t or not self._hist:
            return px, py, pz, vx, vy, vz
        ent = None
        for e in reversed(self._hist):
            if e[0] <= tf:
                ent = e
                break
        if ent is None:
            ent = self._hist[0]
            h = 0.0
        else:
            h = tf - ent[0]
        S = self._S
        vx, vy, vz = ent[4] + S[3], ent[5] + S[4], ent[6] + S[5]
        return (ent[1] + S[0] + vx * h, ent[2] + S[1] + vy * h, ent[3] + S[2] + vz * h, vx, vy, vz)

    def _shift(self, dpx, dpy, dpz, dvx, dvy, dvz) -> None:
        px, py, pz = self._p
        vx, vy, vz = self._v
        self._p = (px + dpx, py + dpy, pz + dpz)
        self._v = (vx + dvx, vy + dvy, vz + dvz)
        S = self._S
        self._S = (S[0] + dpx, S[1] + dpy, S[2] + dpz, S[3] + dvx, S[4] + dvy, S[5] + dvz)

    def _vertical(self, ez: float, T: float) -> None:
        """Third-order complementary correction of down position/velocity/accel bias."""
        if not self._have_z:
            self._shift(0.0, 0.0, ez, 0.0, 0.0, 0.0)
            self._have_z = True
            return
        w = 1.0 / self.tau_baro
        k1 = min(1.0, 3.0 * w * T)
        self._shift(0.0, 0.0, k1 * ez, 0.0, 0.0, 3.0 * w * w * T * ez)
        b = self._baz - w * w * w * T * ez
        self._baz = _ABIAS_MAX if b > _ABIAS_MAX else -_ABIAS_MAX if b < -_ABIAS_MAX else b

    def _gps(self, g, t: float) -> None:
        if g.fix_type < 3:
            return
        vn, ve, vd = g.vel_ned_m_s
        if not (_finite3((g.lat_deg, g.lon_deg, g.alt_amsl_m)) and _finite3((vn, ve, vd))
                and g.time_s - g.time_s == 0.0):
            return
        n, e, d = geodetic_to_ned(self.origin, g.lat_deg, g.lon_deg, g.alt_amsl_m)
        tf = g.time_s
        px, py, pz, hvx, hvy, hvz = self._lookup(tf, t)
        en, ee, ed = n - px, e - py, d - pz
        evn, eve, evd = vn - hvx, ve - hvy, vd - hvz
        self.gps_innovation = (en, ee, evn, eve, evd)
        # strapdown-only velocity at tf (history entries exclude the shifts applied by aiding)
        S = self._S
        svx, svy, svz = hvx - S[3], hvy - S[4], hvz - S[5]
        prev = self._gps_prev
        T = 0.2
        if prev is not None:
            T = tf - prev[0]
            if 0.0 < T < 1.0:
                # mean acceleration over [prev fix, this fix]: GPS minus strapdown, time-aligned
                ux = ((vn - prev[1]) - (svx - prev[4])) / T
                uy = ((ve - prev[2]) - (svy - prev[5])) / T
                uz = ((vd - prev[3]) - (svz - prev[6])) / T
                a = T / (T + _DACC_TC)
                dx, dy, dz = self._dacc if t <= self._dacc_until else (0.0, 0.0, 0.0)
                self._dacc = (dx + a * (ux - dx), dy + a * (uy - dy), dz + a * (uz - dz))
                self._dacc_until = t + _DACC_STALE_S
            T = 0.02 if T < 0.02 else 1.0 if T > 1.0 else T
        self._gps_prev = (tf, vn, ve, vd, svx, svy, svz)
        if not self._have_gps or en * en + ee * ee > _GPS_RESET_M * _GPS_RESET_M:
            self._shift(en, ee, 0.0, evn, eve, evd)        # align: snap to the fix
            self._have_gps = True
        else:
            tp = self.tau_pos
            k1 = min(1.0, 2.0 * T / tp)
            k2 = T / (tp * tp)
            kv = min(1.0, T / self.tau_vel)
            self._shift(k1 * en, k1 * ee, 0.0, kv * evn + k2 * en, kv * eve + k2 * ee, kv * evd)
        self._t_gps_rx = t
        if t - self._t_baro > _BARO_TIMEOUT_S:              # no barometer: GPS altitude instead
            self._vertical(ed, T)

    # -- the per-frame step -------------------------------------------------------------------
    def update(self, frame: SensorFrame) -> Estimate:
        t = frame.time_s
        if t - t != 0.0:                       # non-finite time stamp: ignore the frame
            self.frames_skipped += 1
            return Estimate(time_s=self._t_last if self._t_last is not None else 0.0,
                            pos_ned_m=self._p, vel_ned_m_s=self._v, q_ned_frd=self._q,
                            omega_frd_rad_s=self._omega, accel_ned_m_s2=self._acc,
                            valid_attitude=self._init,
                            valid_position=self._have_gps and self._init)
        if not self._init:
            self._try_init(frame)
            if not self._init:
                self._t_last = t
                g = frame.gyro_frd_rad_s
                return Estimate(time_s=t, pos_ned_m=self._p, vel_ned_m_s=self._v,
                                q_ned_frd=self._q, omega_frd_rad_s=g if _finite3(g) else (0.0, 0.0, 0.0),
                                accel_ned_m_s2=(0.0, 0.0, 0.0),
                                valid_attitude=False, valid_position=False)
            self._t_last = t           # first prediction on the next frame

        tl = self._t_last
        dt = t - tl if tl is not None else -1.0
        gx, gy, gz = frame.gyro_frd_rad_s
        fx, fy, fz = frame.accel_frd_m_s2
        s = gx + gy + gz + fx + fy + fz
        if 0.0 < dt <= _DT_MAX and s - s == 0.0:
            self._t_last = t
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
            bx, by, bz = self._b
            wx, wy, wz = gx - bx, gy - by, gz - bz
            spin_ok = wx * wx + wy * wy + wz * wz < _BIAS_SPIN_MAX * _BIAS_SPIN_MAX
            cx = cy = cz = 0.0                 # proportional correction (rad/s)
            ix = iy = iz = 0.0                 # bias increment
            # --- gravity / accelerometer (roll, pitch)
            fn2 = fx * fx + fy * fy + fz * fz
            if self.kp_acc > 0.0 and fn2 > 1.0:
                # expected specific force in body: R^T (a_kin - g). With GPS, a_kin = R f + g + d
                # (d: time-aligned GPS-minus-strapdown acceleration error), so the reference is
                # f + R^T d and only the GPS-observed error tilts the attitude, even while
                # accelerating. Without GPS a_kin = 0 (gravity), faded out as |f| departs from g.
                if t <= self._dacc_until:
                    dx, dy, dz = self._dacc
                    hx = fx + r00 * dx + r10 * dy + r20 * dz
                    hy = fy + r01 * dx + r11 * dy + r21 * dz
                    hz = fz + r02 * dx + r12 * dy + r22 * dz
                else:
                    hx, hy, hz = -G * r20, -G * r21, -G * r22
                rn = math.sqrt(hx * hx + hy * hy + hz * hz)
                fn = math.sqrt(fn2)
                wgt = 1.0 - abs(fn - rn) / self.acc_gate
                if wgt > 0.0 and rn > 1.0:
                    hx, hy, hz = hx / rn, hy / rn, hz / rn
                    vx, vy, vz = fx / fn, fy / fn, fz / fn
                    ex, ey, ez = vy * hz - vz * hy, vz * hx - vx * hz, vx * hy - vy * hx
                    k = self.kp_acc * wgt
                    cx, cy, cz = k * ex, k * ey, k * ez
                    if spin_ok and ex * ex + ey * ey + ez * ez < _BIAS_ERR_MAX * _BIAS_ERR_MAX:
                        k = self.ki_gyro * wgt * dt
                        ix, iy, iz = k * ex, k * ey, k * ez
            # --- magnetometer (heading only: horizontal NED component, about NED down)
            m = frame.mag_frd_gauss
            if m is not None and self.kp_mag > 0.0:
                mx, my, mz = m
                mn2 = mx * mx + my * my + mz * mz
                n0 = self._mag_norm0
                if mn2 - mn2 == 0.0 and mn2 > 1e-12 and (
                        n0 <= 0.0 or abs(math.sqrt(mn2) - n0) < _MAG_GATE * n0):
                    if n0 <= 0.0:
                        self._mag_norm0 = math.sqrt(mn2)
                    mex = r00 * mx + r01 * my + r02 * mz
                    mey = r10 * mx + r11 * my + r12 * mz
                    if mex * mex + mey * mey > 0.01 * mn2:
                        c, sd = self._dec_c, self._dec_s
                        err = math.atan2(mey * c - mex * sd, mex * c + mey * sd)   # est - true yaw
                        tm = self._t_mag
                        dtm = t - tm if tm is not None else dt
                        dtm = dt if dtm < dt else _DT_MAX if dtm > _DT_MAX else dtm
                        self._t_mag = t
                        # body-frame vector of a rotation about NED down: R^T (0, 0, -err)
                        k = -self.kp_mag * err * dtm / dt
                        cx += k * r20
                        cy += k * r21
                        cz += k * r22
                        if spin_ok and abs(err) < _BIAS_ERR_MAX:
                            k = -self.ki_gyro * err * dtm
                            ix += k * r20
                            iy += k * r21
                            iz += k * r22
            if ix != 0.0 or iy != 0.0 or iz != 0.0:
                bx -= ix
                by -= iy
                bz -= iz
                bm = _BIAS_MAX
                bx = bm if bx > bm else -bm if bx < -bm else bx
                by = bm if by > bm else -bm if by < -bm else by
                bz = bm if bz > bm else -bm if bz < -bm else bz
                self._b = (bx, by, bz)
                wx, wy, wz = gx - bx, gy - by, gz - bz
            self._omega = (wx, wy, wz)
            # --- integrate q <- q * exp((w + c) dt / 2)
            ox, oy, oz = wx + cx, wy + cy, wz + cz
            on = math.sqrt(ox * ox + oy * oy + oz * oz)
            qw, qx, qy, qz = self._q
            if on > 1e-12:
                ha = 0.5 * on * dt
                sc = math.sin(ha) / on
                dw, dx, dy, dz = math.cos(ha), ox * sc, oy * sc, oz * sc
                qw, qx, qy, qz = (qw * dw - qx * dx - qy * dy - qz * dz,
                                  qw * dx + qx * dw + qy * dz - qz * dy,
                                  qw * dy - qx * dz + qy * dw + qz * dx,
                                  qw * dz + qx * dy - qy * dx + qz * dw)
                n = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
                qw, qx, qy, qz = qw * n, qx * n, qy * n, qz * n
                self._set_q(qw, qx, qy, qz)
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = self._R
            # --- strapdown translation
            ax = r00 * fx + r01 * fy + r02 * fz
            ay = r10 * fx + r11 * fy + r12 * fz
            az = r20 * fx + r21 * fy + r22 * fz + G - self._baz
            self._acc = (ax, ay, az)
            px, py, pz = self._p
            vx, vy, vz = self._v
            h = 0.5 * dt * dt
            self._p = (px + vx * dt + ax * h, py + vy * dt + ay * h, pz + vz * dt + az * h)
            self._v = (vx + ax * dt, vy + ay * dt, vz + az * dt)
        else:
            # dt == 0 (duplicate frame): keep the clock. A gap, a clock reset or a bad IMU sample:
            # restart the clock here and skip the prediction over that interval.
            self.frames_skipped += 1
            if dt != 0.0:
                self._t_last = t
            if s - s == 0.0:
                bx, by, bz = self._b
                self._omega = (gx - bx, gy - by, gz - bz)

        # --- aiding
        ba = frame.baro_alt_m
        if ba is not None and ba - ba == 0.0:
            T = t - self._t_baro
            T = 0.005 if T < 0.005 else 0.5 if T > 0.5 else T
            self._t_baro = t
            self._have_baro = True
            self._vertical(self.origin.alt_amsl_m - ba - self._p[2], T)
        g = frame.gps
        if g is not None:
            self._gps(g, t)

        px, py, pz = self._p
        vx, vy, vz = self._v
        if (px + py + pz + vx + vy + vz) * 0.0 != 0.0:    # never hand out NaN: start over
            self.reset()
            return Estimate(
                time_s=t, pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=(0.0, 0.0, 0.0),
                q_ned_frd=(1.0, 0.0, 0.0, 0.0), omega_frd_rad_s=(0.0, 0.0, 0.0),
                valid_attitude=False, valid_position=False)
        S = self._S
        self._hist.append((t, px - S[0], py - S[1], pz - S[2], vx - S[3], vy - S[4], vz - S[5]))
        return Estimate(time_s=t, pos_ned_m=self._p, vel_ned_m_s=self._v, q_ned_frd=self._q,
                        omega_frd_rad_s=self._omega, accel_ned_m_s2=self._acc,
                        valid_attitude=True,
                        valid_position=self._have_gps and t - self._t_gps_rx < _POS_TIMEOUT_S)
