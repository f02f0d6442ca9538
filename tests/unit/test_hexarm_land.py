"""hexarm_ideal in the whole autopilot pipeline (OfflineLoop: in-process MuJoCo, truth state):
GUIDED take-off to 2 m, hover, LAND at LAND_SPEED, touchdown, disarm. The velocity-driven z of
LAND is tracked directly (TargetTracker), not re-planned each step (it crawled at ~3 mm/s)."""
import time

import numpy as np
import pytest

from autopilot.app.offline import OfflineLoop
from sitl.airframe import load_airframe


def test_hexarm_ideal_takes_off_hovers_and_lands_at_land_speed():
    L = OfflineLoop(load_airframe("hexarm_ideal"))
    c = L.commander
    L.run_for(1.0)
    z_ground = L.sim.com_ned_m()[2]
    L.guided_takeoff(2.0, 6.0)
    hover = []
    L.run_for(2.0, lambda f, lp: hover.append(lp.sim.com_ned_m()))
    err = np.max(np.linalg.norm(np.array(hover) - (0.0, 0.0, z_ground - 2.0), axis=1))
    assert c.set_mode(c.modes.roles.land).result == 0
    log = []
    w0, n0 = time.perf_counter(), L.n
    L.run_for(10.0, lambda f, lp: log.append((f.time_s, lp.sim.com_ned_m()[2], c.armed)))
    cost = (time.perf_counter() - w0) / (L.n - n0)
    log = np.array(log, float)
    band = (log[:, 1] > z_ground - 1.5) & (log[:, 1] < z_ground - 0.3)
    rate = np.polyfit(log[band, 0], log[band, 1], 1)[0]
    land_speed = L.ap.params["LAND_SPEED"] / 100.0
    disarmed = np.nonzero(log[:, 2] == 0.0)[0]
    print(f"hexarm_ideal: hover max CoM error {err * 1e3:.2f} mm, LAND descent {rate:.4f} m/s "
          f"(LAND_SPEED {land_speed} m/s), disarmed {log[disarmed[0], 0] - log[0, 0]:.2f} s "
          f"after LAND, pipeline step {cost * 1e3:.2f} ms")
    assert err < 0.01
    assert rate == pytest.approx(land_speed, rel=0.1)
    assert len(disarmed) and log[-1, 1] == pytest.approx(z_ground, abs=0.02)
