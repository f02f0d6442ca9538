"""SIM_* parameters over MAVLink (issue #15 item 6), end to end: a PARAM_SET from the ground
station reaches simbridge while the vehicle runs (GPS_RAW_INT's altitude moves by the glitch while
the simulator's truth, SIM_STATE / SIMSTATE, does not), the value is persisted like any parameter,
and after a restart it is in force from the first frame; and SIM_WIND_SPD set while hovering tilts
the true attitude (SIMSTATE) as much as the estimate."""
from __future__ import annotations

import pytest

from tests.sitl.conftest import M

pytestmark = pytest.mark.sitl
GLITCH_M = 40.0


def _gap(g, n=6):
    """Median of GPS_RAW_INT altitude minus SIM_STATE's true altitude over n fixes [m]."""
    out, truth = [], None
    while len(out) < n:
        m = g.recv(("GPS_RAW_INT", "SIM_STATE"), timeout=5.0)
        assert m is not None, "no GPS_RAW_INT / SIM_STATE"
        if m.get_type() == "SIM_STATE":
            truth = m
        elif truth is not None and m.fix_type >= 3:
            out.append(m.alt / 1000.0 - truth.alt)
    return sorted(out)[n // 2], truth


def test_sim_param_reaches_physics_and_persists(sitl_factory, tmp_path):
    state = tmp_path / "state"
    extra = ("--state-dir", str(state))
    s, g = sitl_factory(speedup=0, extra=extra)
    g.set_rate(M.MAVLINK_MSG_ID_SIM_STATE, 10)
    g.set_rate(M.MAVLINK_MSG_ID_GPS_RAW_INT, 10)
    g.set_rate(M.MAVLINK_MSG_ID_SIMSTATE, 10)
    gap0, truth = _gap(g)
    assert abs(gap0) < 3.0
    simstate = g.recv("SIMSTATE", timeout=5.0)
    assert simstate is not None and abs(simstate.lat - truth.lat_int) < 100      # same truth
    assert abs(truth.lat - truth.lat_int * 1e-7) < 1e-5 and abs(truth.q1) > 0.99   # on the gear
    g.set_param("SIM_GPS1_GLTCH_Z", GLITCH_M)
    g.sleep_sim(1.0)
    gap1, _ = _gap(g)
    assert gap1 - gap0 == pytest.approx(GLITCH_M, abs=2.0)
    assert "SIM_GPS1_GLTCH_Z 40" in (state / "params.parm").read_text()
    g.close()
    assert s.stop() == 0
    s2, g2 = sitl_factory(speedup=0, extra=extra)
    assert g2.read_param("SIM_GPS1_GLTCH_Z") == GLITCH_M
    g2.set_rate(M.MAVLINK_MSG_ID_SIM_STATE, 10)
    g2.set_rate(M.MAVLINK_MSG_ID_GPS_RAW_INT, 10)
    gap2, _ = _gap(g2)
    assert gap2 - gap0 == pytest.approx(GLITCH_M, abs=2.0)


def _mean_pitch(g, n=20):
    """Mean true pitch (SIMSTATE) and estimated pitch (ATTITUDE) over n SIMSTATEs [rad]."""
    true, est = [], []
    while len(true) < n:
        m = g.recv(("SIMSTATE", "ATTITUDE"), timeout=5.0)
        assert m is not None, "no SIMSTATE / ATTITUDE"
        (true if m.get_type() == "SIMSTATE" else est).append(m.pitch)
    return sum(true) / len(true), sum(est) / max(1, len(est))


def test_wind_from_the_ground_station_in_flight(sitl_factory):
    """SIM_WIND_SPD set while hovering: the true attitude (SIMSTATE) leans into the new wind from
    the north (nose down), the estimate follows it, and the vehicle holds its position."""
    s, g = sitl_factory(speedup=0)
    g.takeoff(5.0)
    g.set_rate(M.MAVLINK_MSG_ID_SIMSTATE, 20)
    g.set_rate(M.MAVLINK_MSG_ID_ATTITUDE, 20)
    g.sleep_sim(2.0)
    calm, _ = _mean_pitch(g)
    g.set_param("SIM_WIND_TC", 0.5)
    g.set_param("SIM_WIND_DIR", 0.0)                   # from the north: it pushes south
    g.set_param("SIM_WIND_SPD", 8.0)
    g.sleep_sim(6.0)
    windy, est = _mean_pitch(g)
    assert windy < calm - 0.1, (calm, windy)           # leans north: nose down, > 5.7 deg more
    assert abs(est - windy) < 0.02, (est, windy)       # the estimator sees the same lean
    n, e, _ = g.pos()
    assert abs(n) < 2.0 and abs(e) < 2.0, (n, e)
