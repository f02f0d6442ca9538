"""Short logged flights for the renderer's tests and benchmark (OfflineLoop + OfflineRecorder:
the same .flight the two-process SITL writes)."""
from __future__ import annotations

import math

from autopilot.app.offline import OfflineLoop
from autopilot.logs import open_logs
from autopilot.logs.replay import OfflineRecorder
from sitl.airframe import load_airframe


def _start(state_dir, airframe: str, alt: float, settle_s: float):
    af = load_airframe(airframe)
    L = OfflineLoop(af)
    logs = open_logs(state_dir, meta={"airframe": af.name, "airframe_path": af.source_path,
                                      "estimator": L.ap.estimator.name})
    rec = OfflineRecorder(L, logs)
    rec.run_for(0.5)
    c = L.commander
    for step in (lambda: c.set_mode(c.modes.roles.guided), c.arm, lambda: c.takeoff(alt)):
        r = step()
        assert r.result == 0, r
    rec.run_for(settle_s)
    return L, logs, rec


def os4_flight(state_dir):
    """OS4: take off to 2 m, then fly to (12, 8) m at 2.5 m. Returns the .flight path; the move
    starts at t = 5 s, from 5.5 s to past 8.5 s it flies at > 0.5 m/s."""
    L, logs, rec = _start(state_dir, "os4", 2.0, 4.5)
    assert L.commander.reposition((12.0, 8.0, -2.5), None, False).result == 0
    rec.run_for(5.0)
    rec.detach()
    logs.close()
    return logs.paths()["flight"]


TURN_START_S = 5.0       # about when the BioTetra's turn starts in its log


def biotetra_turn(state_dir, duration: float = 8.0):
    """BioTetra: take off to 1.5 m, then a 360 deg turn about body Y in `duration` s holding
    position (seed 000 Sec. V-A, as gcs_scripts/omni_rotate.py streams it), 2 s level."""
    L, logs, rec = _start(state_dir, "biotetra", 1.5, 4.0)
    c = L.commander
    hold = tuple(L.frame.pos_ned_m)
    t0 = L.frame.time_s

    def each(f, _L):
        x = min(max((f.time_s - t0) / duration, 0.0), 1.0)
        ang = 2 * math.pi * (3 * x * x - 2 * x ** 3)
        rate = 2 * math.pi * (6 * x - 6 * x * x) / duration
        c.set_guided_target(hold, (0.0, 0.0, 0.0), None, None, None)
        c.set_attitude_target((math.cos(ang / 2), 0.0, math.sin(ang / 2), 0.0), None,
                              (0.0, rate, 0.0))
    rec.run_for(duration + 2.0, each)
    rec.detach()
    logs.close()
    return logs.paths()["flight"]


REACH_START_S = 4.0      # about when hexarm_ideal's reach starts in its log


def hexarm_reach(state_dir):
    """hexarm_ideal: take off to 1.5 m, then the joints to (0.6, -0.9) rad (the commander's
    DO_SET_SERVO path, Commander.set_arm_joints) for 2.5 s and back for 1.5 s."""
    L, logs, rec = _start(state_dir, "hexarm_ideal", 1.5, 3.0)
    c = L.commander
    assert c.set_arm_joints((0.6, -0.9)).result == 0
    rec.run_for(2.5)
    assert c.set_arm_joints((0.0, 0.0)).result == 0
    rec.run_for(1.5)
    rec.detach()
    logs.close()
    return logs.paths()["flight"]


DASH_START_S = 3.0       # about when the tiltrotor's dash starts in its log


def tiltrotor_dash(state_dir):
    """tiltrotor: take off to 2 m, then toward (40, 0) m for 5 s (~5 m/s airspeed at the end):
    the ailerons, elevator and rudder deflect by several degrees."""
    L, logs, rec = _start(state_dir, "tiltrotor", 2.0, 3.0)
    assert L.commander.reposition((40.0, 0.0, -2.0), None, False).result == 0
    rec.run_for(5.0)
    rec.detach()
    logs.close()
    return logs.paths()["flight"]
