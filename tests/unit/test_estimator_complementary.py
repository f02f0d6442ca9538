"""ComplementaryEstimator on synthetic SensorFrames (no simulator): truth trajectory + noisy sensors."""
from __future__ import annotations

import math
import random
import time
from dataclasses import dataclass

import pytest

from autopilot.estimation.complementary import DEFAULTS, ComplementaryEstimator
from autopilot.types import Estimate, GpsSample, SensorFrame
from sitl.geo import GeoOrigin, ned_to_geodetic
from sitl.geometry import (euler_to_quat, quat_angle_between, quat_conj, quat_mul, quat_normalize,
                           quat_to_euler, rotate_frd_to_ned, rotate_ned_to_frd)

from sitl.geometry import G  # noqa: E402
ORIGIN = GeoOrigin(-35.363261, 149.165230, 584.0)
DEG = math.pi / 180.0


@dataclass
class Sensors:
    rate_hz: float = 250.0
    gyro_bias: tuple = (0.0, 0.0, 0.0)
    gyro_noise: float = 0.003
    accel_bias: tuple = (0.0, 0.0, 0.0)
    accel_noise: float = 0.03
    mag_field_ned: tuple = (0.227, 0.048, -0.521)   # gauss: the simulator's Canberra field (dec 11.94)
    mag_rate_hz: float = 50.0
    mag_noise: float = 0.003
    baro_rate_hz: float = 50.0
    baro_noise: float = 0.05
    baro_offset: float = 0.0                    # added to the baro altitude (step tests)
    gps_rate_hz: float = 5.0
    gps_latency: float = 0.1
    gps_noise_h: float = 0.3
    gps_noise_v: float = 0.5
    gps_vel_noise: float = 0.05
    gps: bool = True
    seed: int = 1


def static(q):
    def traj(t):
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), q, (0.0, 0.0, 0.0)
    return traj


def constant_velocity(p0, v, q):
    def traj(t):
        return ((p0[0] + v[0] * t, p0[1] + v[1] * t, p0[2] + v[2] * t), v, (0.0, 0.0, 0.0), q,
                (0.0, 0.0, 0.0))
    return traj


def _omega_from_q(qf, t, h=1e-4):
    """Body rate from a quaternion trajectory: w = 2 q^-1 dq/dt (central difference)."""
    qa, qb = qf(t - h), qf(t + h)
    dq = tuple((b - a) / (2 * h) for a, b in zip(qa, qb))
    w = quat_mul(quat_conj(qf(t)), dq)
    return (2 * w[1], 2 * w[2], 2 * w[3])


def circle(radius=10.0, speed=5.0, alt=-10.0):
    """Horizontal circle flown like a multirotor: thrust along body -z balances gravity and a."""
    om = speed / radius

    def kin(t):
        a = om * t
        p = (radius * math.cos(a), radius * math.sin(a), alt)
        v = (-speed * math.sin(a), speed * math.cos(a), 0.0)
        acc = (-speed * om * math.cos(a), -speed * om * math.sin(a), 0.0)
        return p, v, acc

    def qf(t):
        _, _, acc = kin(t)
        # body z (down) along -(f) direction: f_ned = a - g, thrust up => body z along (g - a)
        zx, zy, zz = -acc[0], -acc[1], G - acc[2]
        n = math.sqrt(zx * zx + zy * zy + zz * zz)
        zx, zy, zz = zx / n, zy / n, zz / n
        # yaw 0: body x in the N-D plane orthogonal to body z
        xx, xy, xz = 1.0 - zx * zx, -zx * zy, -zx * zz
        n = math.sqrt(xx * xx + xy * xy + xz * xz)
        xx, xy, xz = xx / n, xy / n, xz / n
        yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
        # rotation matrix columns = body axes in NED -> quaternion
        m00, m01, m02, m10, m11, m12, m20, m21, m22 = xx, yx, zx, xy, yy, zy, xz, yz, zz
        w = math.sqrt(max(0.0, 1.0 + m00 + m11 + m22)) / 2.0
        return quat_normalize((w, (m21 - m12) / (4 * w), (m02 - m20) / (4 * w), (m10 - m01) / (4 * w)))

    def traj(t):
        p, v, acc = kin(t)
        return p, v, acc, qf(t), _omega_from_q(qf, t)
    return traj


def make_frames(traj, duration, cfg: Sensors, t0=0.0):
    """Yield SensorFrames at cfg.rate_hz; sensors are deterministic for a given seed."""
    rng = random.Random(cfg.seed)
    gauss = rng.gauss
    dt = 1.0 / cfg.rate_hz
    n = int(round(duration * cfg.rate_hz))
    mag_every = max(1, int(round(cfg.rate_hz / cfg.mag_rate_hz)))
    baro_every = max(1, int(round(cfg.rate_hz / cfg.baro_rate_hz)))
    gps_every = max(1, int(round(cfg.rate_hz / cfg.gps_rate_hz)))
    lat_frames = int(round(cfg.gps_latency * cfg.rate_hz))
    pending: list[tuple[int, GpsSample]] = []
    for k in range(n):
        t = t0 + k * dt
        p, v, a, q, w = traj(t)
        f_true = rotate_ned_to_frd(q, (a[0], a[1], a[2] - G))
        gyro = tuple(w[i] + cfg.gyro_bias[i] + gauss(0.0, cfg.gyro_noise) for i in range(3))
        acc = tuple(f_true[i] + cfg.accel_bias[i] + gauss(0.0, cfg.accel_noise) for i in range(3))
        mag = None
        if k % mag_every == 0:
            mb = rotate_ned_to_frd(q, cfg.mag_field_ned)
            mag = tuple(mb[i] + gauss(0.0, cfg.mag_noise) for i in range(3))
        baro = None
        if k % baro_every == 0:
            baro = ORIGIN.alt_amsl_m - p[2] + cfg.baro_offset + gauss(0.0, cfg.baro_noise)
        if cfg.gps and k % gps_every == 0:
            lat, lon, alt = ned_to_geodetic(ORIGIN, p[0] + gauss(0.0, cfg.gps_noise_h),
                                            p[1] + gauss(0.0, cfg.gps_noise_h),
                                            p[2] + gauss(0.0, cfg.gps_noise_v))
            vel = tuple(v[i] + gauss(0.0, cfg.gps_vel_noise) for i in range(3))
            pending.append((k + lat_frames, GpsSample(time_s=t, lat_deg=lat, lon_deg=lon,
                                                      alt_amsl_m=alt, vel_ned_m_s=vel, fix_type=3,
                                                      satellites=12, eph_m=0.8, epv_m=1.2)))
        gps = None
        if pending and pending[0][0] <= k:
            gps = pending.pop(0)[1]
        yield SensorFrame(time_s=t, frame_count=k, gyro_true_frd_rad_s=w,
                          accel_true_frd_m_s2=f_true, pos_ned_m=p, vel_ned_m_s=v, q_ned_frd=q,
                          gyro_frd_rad_s=gyro, accel_frd_m_s2=acc, baro_alt_m=baro,
                          mag_frd_gauss=mag, gps=gps, on_ground=False)


def run(est, frames):
    out = []
    for fr in frames:
        out.append((fr, est.update(fr)))
    return out


def att_err_deg(est: Estimate, fr: SensorFrame) -> float:
    return quat_angle_between(est.q_ned_frd, fr.q_ned_frd) / DEG


def tilt_err_deg(est: Estimate, fr: SensorFrame) -> float:
    """Angle between estimated and true body z axes (roll/pitch error, heading-independent)."""
    a = rotate_frd_to_ned(est.q_ned_frd, (0.0, 0.0, 1.0))
    b = rotate_frd_to_ned(fr.q_ned_frd, (0.0, 0.0, 1.0))
    c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    return math.acos(max(-1.0, min(1.0, c))) / DEG


def yaw_err_deg(est: Estimate, fr: SensorFrame) -> float:
    d = quat_to_euler(est.q_ned_frd)[2] - quat_to_euler(fr.q_ned_frd)[2]
    return abs((d + math.pi) % (2 * math.pi) - math.pi) / DEG


def all_finite(e: Estimate) -> bool:
    vals = (e.time_s, *e.pos_ned_m, *e.vel_ned_m_s, *e.q_ned_frd, *e.omega_frd_rad_s, *e.accel_ned_m_s2)
    return all(math.isfinite(v) for v in vals)


def new_est(**params):
    return ComplementaryEstimator(ORIGIN, params or None)


# -------------------------------------------------------------------------------------------------

def test_defaults_and_params():
    assert set(DEFAULTS) == {"EST_ATT_KP", "EST_MAG_KP", "EST_GYRO_KI", "EST_ACC_GATE",
                             "EST_POS_TC", "EST_VEL_TC", "EST_BARO_TC", "EST_MAG_DEC"}
    assert all(len(n) <= 16 for n in DEFAULTS)
    e = ComplementaryEstimator(ORIGIN, {"EST_ATT_KP": 1.5})
    assert e.kp_acc == 1.5 and e.kp_mag == DEFAULTS["EST_MAG_KP"]
    assert e.name == "complementary"
    # a params object that raises for unknown names still works (falls back to the defaults)
    class Store:
        def __contains__(self, n):
            return False
    assert ComplementaryEstimator(ORIGIN, Store()).tau_pos == DEFAULTS["EST_POS_TC"]


def test_static_level_learns_gyro_bias():
    bias = (0.01, -0.01, 0.01)
    cfg = Sensors(gyro_bias=bias, gps=False)
    est = new_est()
    q = euler_to_quat(0.0, 0.0, 0.0)
    res = run(est, make_frames(static(q), 40.0, cfg))
    late = [att_err_deg(e, f) for f, e in res if f.time_s >= 30.0]
    assert max(late) < 1.0
    b = est.gyro_bias
    for i in range(3):
        assert abs(b[i] - bias[i]) < 0.3 * abs(bias[i]), (i, b)
    fr, e = res[-1]
    assert e.valid_attitude and not e.valid_position
    assert all(abs(e.omega_frd_rad_s[i] - fr.gyro_frd_rad_s[i] + b[i]) < 1e-12 for i in range(3))
    assert max(abs(c) for c in e.accel_ned_m_s2) < 0.3


def test_static_tilted_roll_initialises_and_stays():
    q = euler_to_quat(20 * DEG, 0.0, 40 * DEG)
    cfg = Sensors(gyro_bias=(0.005, 0.004, -0.003), gps=False)
    est = new_est()
    res = run(est, make_frames(static(q), 30.0, cfg))
    assert att_err_deg(res[0][1], res[0][0]) < 3.0          # from the first (noisy) accel+mag
    assert max(att_err_deg(e, f) for f, e in res if f.time_s >= 5.0) < 1.0


def test_tilt_converges_from_level_guess():
    q = euler_to_quat(20 * DEG, 0.0, 0.0)
    cfg = Sensors(gyro_bias=(0.01, -0.01, 0.0), gps=False)
    est = new_est()
    frames = list(make_frames(static(q), 30.0, cfg))
    est.update(frames[0])
    est.set_attitude((1.0, 0.0, 0.0, 0.0))                   # wrong by 20 deg of roll
    res = run(est, frames[1:])
    assert tilt_err_deg(res[0][1], res[0][0]) > 19.0
    assert att_err_deg(res[-1][1], res[-1][0]) < 1.0


def test_yaw_from_mag_init_and_convergence_without_disturbing_tilt():
    q = euler_to_quat(0.0, 0.0, 90 * DEG)
    cfg = Sensors(gyro_bias=(0.0, 0.0, 0.01), gps=False)
    # (a) initialised from the first mag sample
    est = new_est()
    res = run(est, make_frames(static(q), 5.0, cfg))
    assert yaw_err_deg(res[0][1], res[0][0]) < 2.0
    # (b) forced to yaw 0, the magnetometer pulls it to 90 deg; roll/pitch untouched on the way
    est = new_est()
    frames = list(make_frames(static(q), 40.0, cfg))
    est.update(frames[0])
    est.set_attitude((1.0, 0.0, 0.0, 0.0))
    res = run(est, frames[1:])
    assert yaw_err_deg(res[0][1], res[0][0]) > 89.0
    assert max(tilt_err_deg(e, f) for f, e in res) < 0.5
    assert max(yaw_err_deg(e, f) for f, e in res if f.time_s >= 30.0) < 1.0


def test_default_declination_matches_simulator_field():
    bn, be, _ = Sensors().mag_field_ned
    assert abs(math.degrees(math.atan2(be, bn)) - DEFAULTS["EST_MAG_DEC"]) < 0.05


@pytest.mark.parametrize("dec", [0.0, -20.0, 12.0])
def test_mag_declination(dec):
    h = 0.25
    cfg = Sensors(gps=False, mag_field_ned=(h * math.cos(dec * DEG), h * math.sin(dec * DEG), 0.4))
    q = euler_to_quat(0.0, 5 * DEG, -60 * DEG)
    est = new_est(EST_MAG_DEC=dec)
    res = run(est, make_frames(static(q), 10.0, cfg))
    assert max(yaw_err_deg(e, f) for f, e in res[10:]) < 1.0
    # a wrong declination shows up one-to-one as a heading error
    est = new_est(EST_MAG_DEC=dec + 10.0)
    res = run(est, make_frames(static(q), 10.0, cfg))
    assert abs(yaw_err_deg(res[-1][1], res[-1][0]) - 10.0) < 1.0


@pytest.mark.parametrize("rate_hz", [250.0, 1000.0])
def test_constant_velocity_gps_latency(rate_hz):
    v = (3.0, -2.0, 0.5)
    q = euler_to_quat(0.0, 0.0, 30 * DEG)
    cfg = Sensors(rate_hz=rate_hz, gyro_bias=(0.003, -0.002, 0.002), accel_bias=(0.02, -0.02, 0.02),
                  gps_rate_hz=5.0, gps_latency=0.1, gps_noise_h=0.3, seed=7)
    est = new_est()
    res = run(est, make_frames(constant_velocity((5.0, -3.0, -20.0), v, q), 60.0, cfg))
    assert not res[0][1].valid_position
    first_fix = next(f.time_s for f, e in res if e.valid_position)
    assert 0.05 < first_fix < 0.2                            # first fix arrives after the latency
    late = [(f, e) for f, e in res if f.time_s >= 10.0]
    n = len(late)
    pos_rms = math.sqrt(sum((e.pos_ned_m[0] - f.pos_ned_m[0]) ** 2 + (e.pos_ned_m[1] - f.pos_ned_m[1]) ** 2
                            for f, e in late) / n)
    vel_rms = math.sqrt(sum(sum((e.vel_ned_m_s[i] - f.vel_ned_m_s[i]) ** 2 for i in range(3))
                            for f, e in late) / n)
    z_rms = math.sqrt(sum((e.pos_ned_m[2] - f.pos_ned_m[2]) ** 2 for f, e in late) / n)
    assert pos_rms < 0.5, pos_rms
    assert vel_rms < 0.2, vel_rms
    assert z_rms < 0.3, z_rms
    assert max(att_err_deg(e, f) for f, e in late) < 1.0
    h = est.health()
    assert h == {"attitude": True, "position": True, "gps": True}


def test_latency_compensation_removes_lag_bias():
    """Along-track mean error stays near zero although fixes are 0.1 s (0.8 m at 8 m/s) old."""
    v = (8.0, 0.0, 0.0)
    cfg = Sensors(gps_noise_h=0.0, gps_vel_noise=0.0, gps_noise_v=0.0, seed=3)
    est = new_est()
    res = run(est, make_frames(constant_velocity((0.0, 0.0, -5.0), v, (1.0, 0.0, 0.0, 0.0)), 20.0, cfg))
    late = [e.pos_ned_m[0] - f.pos_ned_m[0] for f, e in res if f.time_s >= 5.0]
    assert abs(sum(late) / len(late)) < 0.1


def test_circle_manoeuvre_uses_gps_acceleration():
    cfg = Sensors(gyro_bias=(0.004, -0.003, 0.002), accel_bias=(0.02, 0.02, -0.02), seed=11)
    est = new_est()
    res = run(est, make_frames(circle(radius=10.0, speed=5.0), 60.0, cfg))
    late = [(f, e) for f, e in res if f.time_s >= 10.0]
    assert max(tilt_err_deg(e, f) for f, e in late) < 3.0
    pos_rms = math.sqrt(sum((e.pos_ned_m[0] - f.pos_ned_m[0]) ** 2 + (e.pos_ned_m[1] - f.pos_ned_m[1]) ** 2
                            for f, e in late) / len(late))
    assert pos_rms < 0.6, pos_rms
    # the true tilt is ~14 deg and f is always along body z (no tilt information in gravity
    # alone): the time-aligned GPS acceleration keeps the attitude right and the gyro bias learned
    assert max(tilt_err_deg(e, f) for f, e in res if f.time_s >= 30.0) < 1.0
    assert all(abs(est.gyro_bias[i] - cfg.gyro_bias[i]) < 0.002 for i in range(3)), est.gyro_bias


def test_baro_step_followed():
    q = (1.0, 0.0, 0.0, 0.0)
    est = new_est()
    cfg = Sensors(gps=False, seed=5)
    frames = list(make_frames(static(q), 10.0, cfg))
    res = run(est, frames)
    assert abs(res[-1][1].pos_ned_m[2]) < 0.3                # z = origin_alt - baro_alt ~ 0
    # the barometer now reads 5 m higher (z_ned -5): z follows within the time constant
    cfg_step = Sensors(gps=False, seed=6, baro_offset=5.0)
    res = run(est, make_frames(static(q), 20.0, cfg_step, t0=10.0))
    z = [e.pos_ned_m[2] for f, e in res]
    assert z[0] > -0.5
    assert all(abs(zz + 5.0) < 0.3 for zz, (f, e) in zip(z, res) if f.time_s >= 25.0)
    assert all(all_finite(e) for f, e in res)


def test_robustness_dt_zero_missing_mag_nan_inputs():
    q = euler_to_quat(3 * DEG, -2 * DEG, 10 * DEG)
    cfg = Sensors(gyro_bias=(0.01, 0.0, 0.0), seed=9)
    frames = list(make_frames(constant_velocity((0.0, 0.0, -3.0), (1.0, 0.0, 0.0), q), 20.0, cfg))
    mangled = []
    for i, fr in enumerate(frames):
        if 1000 <= i < 1500:                             # 2 s without any magnetometer
            fr = _replace(fr, mag_frd_gauss=None)
        if i == 700:                                     # duplicate frame (dt = 0)
            mangled.append(fr)
        if i == 800:
            fr = _replace(fr, gyro_frd_rad_s=(math.nan, 0.0, 0.0))
        if i == 801:
            fr = _replace(fr, accel_frd_m_s2=(0.0, math.inf, -G))
        if i == 802:
            fr = _replace(fr, baro_alt_m=math.nan, mag_frd_gauss=(math.nan, 0.1, 0.2))
        if i == 803:
            fr = _replace(fr, mag_frd_gauss=(0.0, 0.0, 0.0))
        if i == 900 and fr.gps is None:
            fr = _replace(fr, gps=GpsSample(time_s=fr.time_s, lat_deg=math.nan, lon_deg=0.0,
                                            alt_amsl_m=0.0, vel_ned_m_s=(0.0, 0.0, 0.0),
                                            fix_type=3, satellites=5, eph_m=1.0, epv_m=1.0))
        if i == 901 and fr.gps is None:
            fr = _replace(fr, gps=GpsSample(time_s=fr.time_s, lat_deg=10.0, lon_deg=10.0,
                                            alt_amsl_m=0.0, vel_ned_m_s=(0.0, 0.0, 0.0),
                                            fix_type=0, satellites=0, eph_m=99.0, epv_m=99.0))
        mangled.append(fr)
    # a time gap larger than 0.1 s (frames dropped) and a NaN time stamp
    mangled = mangled[:3000] + [_replace(mangled[3000], time_s=math.nan)] + mangled[3100:]
    est = new_est()
    res = run(est, mangled)
    assert all(all_finite(e) for f, e in res)
    assert all(abs(math.sqrt(sum(c * c for c in e.q_ned_frd)) - 1.0) < 1e-9 for f, e in res)
    assert est.frames_skipped >= 5
    late = [(f, e) for f, e in res if f.time_s >= 15.0]
    assert max(att_err_deg(e, f) for f, e in late) < 1.5
    assert max(abs(e.pos_ned_m[0] - f.pos_ned_m[0]) for f, e in late) < 1.0


def test_first_frames_and_reset():
    est = new_est()
    q = (1.0, 0.0, 0.0, 0.0)
    cfg = Sensors(mag_rate_hz=10.0)                      # first frame has mag, then not
    frames = list(make_frames(static(q), 1.0, cfg))
    e0 = est.update(frames[0])
    assert e0.valid_attitude and not e0.valid_position
    assert est.health()["attitude"] and not est.health()["gps"]
    est.reset()
    assert est.health() == {"attitude": False, "position": False, "gps": False}
    # without any magnetometer it initialises after 1 s with yaw 0
    est = new_est()
    no_mag = [_replace(f, mag_frd_gauss=None) for f in make_frames(static(q), 2.0, Sensors(gps=False))]
    res = run(est, no_mag)
    assert not res[10][1].valid_attitude
    assert res[-1][1].valid_attitude and all(all_finite(e) for f, e in res)


def test_deterministic():
    cfg = Sensors(gyro_bias=(0.01, -0.005, 0.002), accel_bias=(0.02, 0.0, -0.02), seed=4)
    frames = list(make_frames(circle(), 8.0, cfg))
    a = [e for f, e in run(new_est(), frames)]
    b = [e for f, e in run(new_est(), frames)]
    assert a == b
    est = new_est()
    run(est, frames[:500])
    est.reset()
    c = [e for f, e in run(est, frames)]
    assert c == a


def test_update_cost():
    cfg = Sensors(rate_hz=1000.0, gyro_bias=(0.01, 0.0, 0.0), mag_rate_hz=100.0)
    frames = list(make_frames(circle(), 5.0, cfg))
    est = new_est()
    upd = est.update
    t0 = time.perf_counter()
    for fr in frames:
        upd(fr)
    us = (time.perf_counter() - t0) / len(frames) * 1e6
    print(f"\nComplementaryEstimator.update: {us:.1f} us/frame")
    assert us < 200.0                                    # loose: CI machines vary


def _replace(fr, **kw):
    from dataclasses import replace
    return replace(fr, **kw)
