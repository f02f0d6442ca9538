"""The realistic `hexarm` (EKF, 35 ms rotor lag, sensor noise, 2 N m joint motors) in the whole
autopilot pipeline (OfflineLoop): GUIDED take-off to 2 m, hover, a modest reach (joints to
(0.6, -0.9) rad and back, ARM_MOVE_T 1 s), LAND to disarm (at the airframe's LAND_SPEED 30 cm/s). The arm target goes in beside the
commander's setpoint (the commander's arm side is arm-mavlink's). pytest -s prints the figures."""
import dataclasses

import numpy as np
import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.types import ArmTarget, ArmTargetKind
from sitl.airframe import load_airframe


def _fly():
    L = OfflineLoop(load_airframe("hexarm"))
    c, ctl = L.commander, L.ap.controller
    arm = {"t": None}
    rows = []
    inner = ctl.update

    def update(est, sp, status):
        if arm["t"] is not None:
            sp = dataclasses.replace(sp, arm=arm["t"])
        w = inner(est, sp, status)
        rows.append((est.time_s, *est.pos_ned_m, *ctl.last_com_target_ned_m, *L.sim.com_ned_m(),
                     *L.out.pwm_us[:6], *ctl.last_joint_torque_nm, *est.joint_angle_rad[:2],
                     *ctl.last_joint_target_rad, c.armed))
        return w

    ctl.update = update
    L.run_for(2.0)
    z_ground = L.sim.com_ned_m()[2]
    marks = {"takeoff": L.frame.time_s}
    L.guided_takeoff(2.0, 6.0)
    marks["hover"] = L.frame.time_s
    L.run_for(3.0)
    marks["reach"] = L.frame.time_s
    arm["t"] = ArmTarget(ArmTargetKind.JOINTS, joint_rad=(0.6, -0.9), seq=1)
    L.run_for(3.0)
    arm["t"] = ArmTarget(ArmTargetKind.JOINTS, joint_rad=(0.0, 0.0), seq=2)
    L.run_for(3.0)
    marks["land"] = L.frame.time_s
    assert c.set_mode(c.modes.roles.land).result == 0
    L.run_for(12.0)
    return np.array(rows, float), marks, z_ground, L


@pytest.fixture(scope="module")
def flight():
    return _fly()


def _phase(R, t0, t1):
    return R[(R[:, 0] >= t0) & (R[:, 0] < t1)]


def _figures(label, P):
    P = P[np.any(P[:, 4:7] != 0.0, axis=1)]          # rows with the controller's reference set
    est, ref, tru, pwm, tq = P[:, 1:4], P[:, 4:7], P[:, 7:10], P[:, 10:16], P[:, 16:18]
    e_ctl = np.linalg.norm(est - ref, axis=1)
    e_tru = np.linalg.norm(tru - ref, axis=1)
    rot_sat = np.mean(np.any((pwm >= 1999.0) | (pwm <= 1151.0), axis=1))
    jt_sat = np.mean(np.any(np.abs(tq) >= 1.999, axis=1))
    print(f"hexarm {label}: CoM truth-ref max {e_tru.max() * 1e3:.0f} rms "
          f"{np.sqrt(np.mean(e_tru ** 2)) * 1e3:.0f} mm, est-ref max {e_ctl.max() * 1e3:.0f} rms "
          f"{np.sqrt(np.mean(e_ctl ** 2)) * 1e3:.0f} mm; rotor at a limit (MOT_SPIN_MIN/MAX) {rot_sat * 100:.1f} % "
          f"of steps, joint torque at 2 N m {jt_sat * 100:.1f} %")
    return e_tru, rot_sat, jt_sat


def test_hexarm_on_the_ekf_takes_off_hovers_and_reaches(flight):
    R, marks, z_ground, L = flight
    _figures("take-off", _phase(R, marks["takeoff"], marks["hover"]))
    e_h, sat_h, _ = _figures("hover", _phase(R, marks["hover"], marks["reach"]))
    reach = _phase(R, marks["reach"], marks["land"])
    e_r, sat_r, jsat_r = _figures("reach", reach)
    t_in = reach[:, 0] - marks["reach"]
    at = reach[(t_in > 2.0) & (t_in < 3.0)]
    j_err = np.max(np.abs(at[:, 18:20] - (0.6, -0.9)))
    print(f"hexarm reach: joint error 1-2 s after the move ends {j_err:.3f} rad")
    assert np.max(e_h) < 0.3 and np.max(e_r) < 0.3          # EKF (GPS) level, no flip
    assert sat_h == 0.0 and jsat_r < 0.05
    assert j_err < 0.05


def test_hexarm_on_the_ekf_lands_and_disarms(flight):
    R, marks, z_ground, L = flight
    """LAND at the airframe's LAND_SPEED 30 cm/s (at ArduPilot's default 50 cm/s it tips over
    about 1 s after touchdown on its tall gear: truth state and EKF alike)."""
    land = _phase(R, marks["land"], 1e9)
    disarmed = np.nonzero(land[:, 22] == 0.0)[0]
    band = (land[:, 9] > z_ground - 1.5) & (land[:, 9] < z_ground - 0.3)
    rate = np.polyfit(land[band, 0], land[band, 9], 1)[0]
    land_speed = L.ap.params["LAND_SPEED"] / 100.0
    print(f"hexarm land: descent {rate:.3f} m/s (LAND_SPEED {land_speed} m/s)")
    assert rate == pytest.approx(land_speed, rel=0.1)
    print(f"hexarm land: disarmed {land[disarmed[0], 0] - marks['land']:.1f} s after LAND"
          if len(disarmed) else "hexarm land: not disarmed")
    assert len(disarmed) and L.sim.com_ned_m()[2] == pytest.approx(z_ground, abs=0.05)
