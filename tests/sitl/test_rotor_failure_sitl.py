"""Issue #9: a hexa / octo rotor failure in a GUIDED hover (`sitl --fault motor.off=K@T`, the
physics cuts motor K, 1-based in the YAML's rotor order) is detected by the autopilot from the
rotor-speed feedback alone (nothing tells it: the scripted fault goes to simbridge only), the
vehicle stays under control, keeps station and lands under control. Default estimator (EKF).

Detection is read over MAVLink (the commander's STATUSTEXT "Motor K failed..." and SYS_STATUS's
motor-outputs health bit); the flight itself is judged on the truth in the autopilot's flight
log (state dir), from the failure to the LAND command and from there to the disarm."""
from __future__ import annotations

import math

import numpy as np
import pytest

from autopilot.logs.flight_log import read_flight_log
from tests.sitl.conftest import Gcs, M, Sitl

pytestmark = pytest.mark.sitl

ALT_M = 5.0
T_FAIL_S = 40.0            # sim time of the failure (boot + GUIDED + take-off take < 30 s)
HOLD_AFTER_S = 15.0        # hover after the failure before the LAND command
LAND_MODE = 9              # ArduCopter LAND
MOTOR_OUTPUTS = M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS


def _tilt_deg(q: np.ndarray) -> np.ndarray:
    """Angle between body down and world down: cos = 1 - 2 (x^2 + y^2)."""
    c = 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def _motor_health(g: Gcs) -> bool | None:
    s = g.last.get("SYS_STATUS")
    if s is None or not s.onboard_control_sensors_present & MOTOR_OUTPUTS:
        return None
    return bool(s.onboard_control_sensors_health & MOTOR_OUTPUTS)


def fly_failure(tmp_path, airframe: str, motor: int) -> dict:
    """Take off to ALT_M in GUIDED, motor `motor` off at T_FAIL_S, hover HOLD_AFTER_S, LAND.
    Returns the figures of the flight (truth from the flight log)."""
    s = Sitl(tmp_path, airframe=airframe, speedup=0, faults=[f"motor.off={motor}@{T_FAIL_S:g}"])
    g = Gcs(s.gcs_port)
    try:
        g.connect(process=s)
        g.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        g.set_rate(M.MAVLINK_MSG_ID_SYS_STATUS, 10)
        g.takeoff(ALT_M)
        t_hover = g.t_sim
        assert t_hover < T_FAIL_S - 5.0, f"take-off ended at {t_hover:.1f} s, too late"
        assert not any(t.startswith("Motor ") for t in g.texts), g.texts
        g.wait(lambda: g.t_sim >= T_FAIL_S - 0.5, what="hover before the failure",
               sim_s=T_FAIL_S)
        assert _motor_health(g) is True, "motor outputs unhealthy before the failure"
        note = f"Motor {motor} failed"
        g.wait(lambda: any(t.startswith(note) for t in g.texts), what=note, sim_s=5.0)
        t_note = g.t_sim
        g.forget("SYS_STATUS")
        g.wait(lambda: _motor_health(g) is False, what="motor-outputs health bit cleared",
               sim_s=2.0)
        g.wait(lambda: g.t_sim >= T_FAIL_S + HOLD_AFTER_S, what="hover after the failure",
               sim_s=HOLD_AFTER_S + 2.0)
        assert g.armed()
        assert _motor_health(g) is False, "motor outputs healthy again with a rotor off"
        t_land = g.land(sim_s=90.0)
        g.wait(lambda: "Disarming: land complete" in g.texts, what="the disarm's STATUSTEXT",
               sim_s=3.0)                        # may come after the disarmed HEARTBEAT
        texts = list(g.texts)
    finally:
        g.close()
        assert s.stop() == 0
    logs = sorted((s.state_dir / "logs").glob("*.flight"))
    assert logs, "no flight log"
    log = read_flight_log(logs[-1])[1]
    t = log["time_s"]
    z_ground = float(log["true_pos"][0, 2])                   # resting on the gear at boot
    i_fail = int(np.searchsorted(t, T_FAIL_S))
    landing = np.nonzero((log["mode"] == LAND_MODE) & (t > T_FAIL_S))[0]
    assert len(landing), "no LAND in the flight log"
    i_land = int(landing[0])
    armed = np.nonzero(log["armed"])[0]
    i_disarm = int(armed[-1])
    hover_pt = log["sp_pos"][i_fail - 1]                       # the GUIDED hover point
    held = slice(i_fail, i_land)
    err = np.linalg.norm(log["true_pos"][held] - hover_pt, axis=1)
    err_h = np.linalg.norm(log["true_pos"][held, :2] - hover_pt[:2], axis=1)
    err_z = np.abs(log["true_pos"][held, 2] - hover_pt[2])
    before = slice(int(np.searchsorted(t, T_FAIL_S - 5.0)), i_fail)
    err_before = np.linalg.norm(log["true_pos"][before] - hover_pt, axis=1)
    down = slice(i_land, i_disarm + 1)
    z_d, vz_d = log["true_pos"][down, 2], log["true_vel"][down, 2]
    near = z_d > z_ground - 0.3                                # the last 0.3 m of the descent
    fig = {
        "t_hover": t_hover, "t_note": t_note - T_FAIL_S, "t_land": t_land, "texts": texts,
        "err_before": float(err_before.max()), "err": float(err.max()),
        "err_h": float(err_h.max()), "err_z": float(err_z.max()),
        "tilt_hold": float(_tilt_deg(log["true_q"][held]).max()),
        "tilt_land": float(_tilt_deg(log["true_q"][down]).max()),
        "touchdown_vz": float(vz_d[near].max()) if near.any() else math.nan,
        "touchdown_err_h": float(np.linalg.norm(log["true_pos"][i_disarm, :2] - hover_pt[:2])),
        "z_disarm": float(log["true_pos"][i_disarm, 2] - z_ground),
    }
    print(f"{airframe} motor {motor}: " + ", ".join(
        f"{k} {v:.3f}" for k, v in fig.items() if isinstance(v, float)))
    return fig


# Bars per airframe (measured figures in the report and below; the 0.5 m is the figure):
#   tilt: the rotor is out of the allocation only after the detector's TILT_FAIL_TIME (0.1 s);
#     meanwhile the Y6 pitches/rolls at up to ~5 rad/s (its spoke lost half its thrust), the
#     peak tilt is ~31 deg and recovered within a second: 45 deg says "under control" and catches
#     a flip (the allocator before b8d8756 gave 133 deg). The octo loses 1/8 of its thrust on
#     one arm of eight: ~9 deg, bar 20 deg.
#   altitude: the collective gives way to roll/pitch for the first tenths of a second after
#     the detection, ~0.2 m on the Y6 (0.06 m on the octo): bars 0.5 m and 0.25 m.
#   station keeping (truth, 3-D, from the failure to LAND): octo 0.5 m (the issue); the Y6 is
#     held to the same 0.5 m.
#   measured over every rotor (motor.off=K@40, K = 1..6 / 1..8): Y6 tilt 30.7-32.7 deg, altitude
#     0.20-0.22 m, station 0.27-0.36 m; octo tilt 8.8-9.5 deg, altitude 0.06 m, station
#     0.10-0.16 m; detection 0.112 s and touchdown 0.51 m/s for all.
#   landing: LAND's final descent is 0.5 m/s; touchdown vertical speed <= 0.7 m/s, tilt on the
#     way down <= 10 deg, disarmed within 0.5 m of the hover point.
BARS = {"hexa": {"tilt": 45.0, "z": 0.5, "station": 0.5},
        "octox": {"tilt": 20.0, "z": 0.25, "station": 0.5}}


@pytest.mark.parametrize("airframe,motor", [
    # Y6 (hexa.yaml): motor 1 = front-right top (CW), motor 4 = rear bottom (CCW): both spin
    # directions, on two spokes; the coaxial partner carries its spoke's share alone (990 rad/s
    # of 1100), so any rotor is survivable and the Y6 is symmetric per spoke.
    ("hexa", 1), ("hexa", 4),
    # octo-X: motor 1 (front, +22.5 deg, CW) and motor 4 (rear, +157.5 deg, CCW)
    ("octox", 1), ("octox", 4)])
def test_rotor_failure_detected_keeps_station_and_lands(tmp_path, airframe, motor):
    f = fly_failure(tmp_path, airframe, motor)
    bar = BARS[airframe]
    assert f["t_note"] <= 0.5                         # TILT_FAIL_TIME 0.1 s + frames
    assert f["err_before"] <= 0.2                     # a settled hover when the rotor went
    assert f["tilt_hold"] <= bar["tilt"]
    assert f["err_z"] <= bar["z"]
    assert f["err"] <= bar["station"]
    assert f["touchdown_vz"] <= 0.7
    assert f["tilt_land"] <= 10.0
    assert f["touchdown_err_h"] <= 0.5
    assert abs(f["z_disarm"]) < 0.05                  # on the ground when it disarmed
