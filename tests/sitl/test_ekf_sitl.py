"""The default estimator (EKF) in the two-process SITL over MAVLink: readiness after boot, a 20 s
GPS outage in hover (scripted `sitl --fault`), a permanent outage (EKF failsafe lands).
Truth comes from the flight log the run leaves in its state dir (logs/NNN.flight)."""
import math
import os

import numpy as np
import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from autopilot.logs import read_flight_log  # noqa: E402

pytestmark = pytest.mark.sitl
M = mavutil.mavlink

T_OUT = 30.0          # GPS lost at this sim time (hovering at 10 m by then)
OUTAGE = 20.0


def _flight_log(s):
    logs = sorted((s.state_dir / "logs").glob("*.flight"))
    assert logs, "no flight log"
    return read_flight_log(logs[-1])[1]


def _param(g, name):
    g.m.mav.param_request_read_send(g.m.target_system, 1, name.encode(), -1)
    g.wait(lambda: g.last["PARAM_VALUE"].param_id == name, what=f"{name}", sim_s=5)
    return g.last["PARAM_VALUE"].param_value


def test_ready_to_arm_within_5_s_of_boot_on_the_default_ekf(sitl_factory):
    s, g = sitl_factory(speedup=1)         # paced: the sim time seen by the GCS is accurate
    assert _param(g, "AHRS_EKF_TYPE") == 3
    g.wait(g.prearm_ok, what="pre-arm ok", sim_s=10)
    t_ready = g.t_sim
    assert t_ready <= 5.0, t_ready
    g.wait(lambda: "EKF_STATUS_REPORT" in g.last, what="EKF_STATUS_REPORT", sim_s=5)
    flags = g.last["EKF_STATUS_REPORT"].flags
    assert flags & M.EKF_ATTITUDE and flags & M.EKF_POS_HORIZ_ABS and flags & M.EKF_POS_VERT_ABS
    assert not flags & M.EKF_UNINITIALIZED
    assert g.command(176, 1, 4).result == 0
    g.wait(lambda: g.mode() == 4, what="GUIDED")
    assert g.command(400, 1).result == 0                  # arm accepted
    print(f"ready to arm at {t_ready:.2f} s of simulated time")


def _hover_with_outage(sitl_factory, faults):
    s, g = sitl_factory(extra=[f"--fault={f}" for f in faults])
    g.takeoff(10.0)
    assert g.t_sim < T_OUT - 5.0, g.t_sim
    return s, g


def test_gps_outage_20_s_in_hover_stays_up_and_recovers(sitl_factory):
    s, g = _hover_with_outage(sitl_factory, [f"gps.mode=lost@{T_OUT:g}",
                                             f"gps.mode=ok@{T_OUT + OUTAGE:g}"])
    g.wait(lambda: g.t_sim > T_OUT + OUTAGE + 15.0, sim_s=70, what="outage and recovery")
    assert g.mode() == 4 and g.armed()                    # no EKF failsafe: still GUIDED
    assert not any("EKF failsafe" in t for t in g.texts), g.texts
    s.stop()
    r = _flight_log(s)
    t = r["time_s"]
    tp, ep = r["true_pos"], r["est_pos"]
    i0 = int(np.searchsorted(t, T_OUT))
    dur = (t >= T_OUT + 0.2) & (t < T_OUT + OUTAGE)     # first 0.2 s: fixes already in flight
    drift = np.hypot(tp[dur, 0] - tp[i0, 0], tp[dur, 1] - tp[i0, 1])
    err = np.hypot(ep[dur, 0] - tp[dur, 0], ep[dur, 1] - tp[dur, 1])
    print(f"GPS outage {OUTAGE:g} s: vehicle drift max {drift.max():.2f} m, estimate error max "
          f"{err.max():.2f} m, horizontal 1-sigma at the end {r['sigma_pos'][dur][-1, :2].max():.2f} m")
    assert drift.max() <= 5.0
    assert (tp[dur, 2] < -8.0).all()                       # stayed up (10 m hover)
    assert r["est_valid_pos"][dur].all()                   # 'position' healthy all 20 s
    after = t >= T_OUT + OUTAGE + 5.0
    assert after.any()
    assert np.hypot(ep[after, 0] - tp[after, 0], ep[after, 1] - tp[after, 1]).max() < 0.5
    back = np.hypot(tp[after][-1, 0] - tp[i0, 0], tp[after][-1, 1] - tp[i0, 1])
    assert back < 1.0, back                                # back over the hover point


def test_permanent_gps_outage_lands_instead_of_flying_away(sitl_factory):
    s, g = _hover_with_outage(sitl_factory, [f"gps.mode=lost@{T_OUT:g}"])
    g.wait(lambda: g.mode() == 9 and any("EKF failsafe" in t for t in g.texts), sim_s=60,
           what="EKF failsafe LAND")
    g.wait(lambda: not g.armed(), sim_s=60, what="landed and disarmed")
    s.stop()
    r = _flight_log(s)
    t, tp = r["time_s"], r["true_pos"]
    i0 = int(np.searchsorted(t, T_OUT))
    drift = np.hypot(tp[i0:, 0] - tp[i0, 0], tp[i0:, 1] - tp[i0, 1])
    lost = t[i0:][~r["est_valid_pos"][i0:]]
    print(f"permanent outage: position lost {lost[0] - T_OUT:.1f} s after the GPS, landed "
          f"{drift[-1]:.2f} m from the hover point (max {drift.max():.2f} m)")
    assert drift.max() < 15.0                              # no fly-away
    assert tp[-1, 2] > tp[i0, 2] + 8.0                     # on the ground (10 m below)
    assert math.isfinite(drift[-1])
