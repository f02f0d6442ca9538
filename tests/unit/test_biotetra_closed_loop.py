"""BioTetra closed loop in one process (simbridge Simulator + full-pose controller + tilt
allocator, truth estimator): the seed's experiments without the MAVLink layer. The SITL versions
(tests/sitl/test_biotetra_sitl.py) fly the same over UDP."""
import math

import numpy as np
import pytest

from autopilot.allocation.rotor_monitor import RotorFailureDetector
from autopilot.allocation.tilt_allocator import TiltAllocator
from autopilot.app.sensor_frame import parse_state
from autopilot.control.full_pose import (FullPoseController, attitude_error,
                                         full_pose_config_from_params)
from autopilot.estimation.truth import TruthEstimator
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import FlightPhase, MotorState, Setpoint, SetpointKind
from simbridge.simulator import Simulator
from sitl.airframe import load_airframe

RATE = 250
SETTLE_S = 3.0
WX, WY = 0.135, 0.27


class Loop:
    def __init__(self, airframe: str, params=None, alt=1.0):
        self.af = load_airframe(airframe)
        p = ParamStore(load_schema(), {}, None)
        for k, v in (params or {}).items():
            p.set(k, v, persist=False)
        self.sim = Simulator(self.af)
        self.est = TruthEstimator()
        self.ctl = FullPoseController(self.af, full_pose_config_from_params(p))
        self.alloc = TiltAllocator(self.af)
        self.alloc.configure(p)
        self.monitor = RotorFailureDetector(self.alloc.rotor_max_speed)
        self.monitor.configure(p)
        self.n = 1
        f = parse_state(self.sim.step_frame([0.0] * 16, RATE), 1)
        self.z = f.pos_ned_m[2] - alt
        self.sim.set_state(pos_ned=(0.0, 0.0, self.z), rotor_speeds=[self.af.hover_speed_rad_s()] * 4)
        self.out, self.status = self.alloc.idle(0.0, True)
        while self.sim.time_s < SETTLE_S:          # servos to hover, transient of the release
            self.step(lambda t: Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, self.z)))

    def step(self, sp_fn):
        self.n += 1
        f = parse_state(self.sim.step_frame(self.out.pwm_us, RATE), self.n)
        e = self.est.update(f)
        sp = sp_fn(f.time_s)
        self.fb = self.monitor.update(f, self.out.rotor_speed_rad_s, frozenset(), True)
        w = self.ctl.update(e, sp, self.status)
        self.out, self.status = self.alloc.allocate(w, FlightPhase.HOVER, self.fb, MotorState.RUN)
        return f, sp


def eight_setpoint(z, t0):
    def sp(t):
        s = max(0.0, t - t0)
        on = t >= t0
        pos = (0.5 * math.sin(WX * s), -0.7 * math.sin(WY * s), z)
        vel = (0.5 * WX * math.cos(WX * s) * on, -0.7 * WY * math.cos(WY * s) * on, 0.0)
        acc = (-0.5 * WX ** 2 * math.sin(WX * s), 0.7 * WY ** 2 * math.sin(WY * s), 0.0)
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=pos, vel_ned_m_s=vel,
                        accel_ned_m_s2=acc)
    return sp


@pytest.mark.parametrize("airframe,params,limit_mm", [
    ("biotetra_ideal", {"TILT_ALLOC_DRAG": 0, "OMNI_POS_KI": 0}, 0.25),   # the seed's set-up
    ("biotetra_ideal", {}, 0.25),
    ("biotetra", {}, 0.25),            # servo/motor dynamics, moving masses (truth estimator)
])
def test_eight_tracking(airframe, params, limit_mm):
    """Eq. 29 from hover at 1 m: max error after a 10 s transient within the seed's 0.25 mm
    (measured here: 0.002 mm seed set-up, 0.001 mm defaults, 0.011 mm real actuators)."""
    lp = Loop(airframe, params)
    sp = eight_setpoint(lp.z, SETTLE_S)
    err = []
    while True:
        f, s = lp.step(sp)
        if f.time_s >= SETTLE_S + 10.0:
            err.append(math.dist(f.pos_ned_m, s.pos_ned_m))
        if f.time_s >= SETTLE_S + 30.0:
            break
    assert max(err) * 1000 <= limit_mm


def test_full_turn_about_y_holding_position():
    """360 deg about body Y in 10 s (smoothstep, rate feed-forward), position held within
    5 cm; the servos turn through a full revolution without any sub-target (measured here:
    position within 2.5 mm, attitude error max 0.32 deg, RMS 0.17 deg)."""
    lp = Loop("biotetra", alt=1.5)
    dur = 10.0
    pos_err, att_err = [], []

    def sp(t):
        x = min(max((t - SETTLE_S) / dur, 0.0), 1.0)
        ang = 2 * math.pi * (3 * x * x - 2 * x ** 3)
        rate = 2 * math.pi * (6 * x - 6 * x * x) / dur
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, lp.z),
                        q_ned_frd=(math.cos(ang / 2), 0.0, math.sin(ang / 2), 0.0),
                        omega_ff_frd_rad_s=(0.0, rate, 0.0))
    while True:
        f, s = lp.step(sp)
        pos_err.append(math.dist(f.pos_ned_m, s.pos_ned_m))
        att_err.append(attitude_error(f.q_ned_frd, s.q_ned_frd)[1])
        if f.time_s >= SETTLE_S + dur + 3.0:
            break
    assert max(pos_err) < 0.05
    assert math.degrees(max(att_err)) < 2.0
    turned = np.degrees(np.array(f.servo_angle_rad))
    # beta of modules 1/3 and alpha of modules 2/4 each went through one full turn
    assert abs(abs(turned[4] - (-35.26)) - 360) < 2 and abs(abs(turned[1]) - 360) < 2
    assert attitude_error(f.q_ned_frd, (1.0, 0.0, 0.0, 0.0))[1] < math.radians(0.5)


@pytest.mark.parametrize("instance", [1, 2, 3, 4])
def test_module_failure_detected_and_station_kept(instance):
    lp = Loop("biotetra", alt=1.5)
    hold = Setpoint(0.0, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, lp.z))
    err = []
    failed_at = None
    while True:
        f, _ = lp.step(lambda t: hold)
        if failed_at is None and f.time_s >= SETTLE_S + 1.0:
            lp.sim.faults.apply({"motor": {"instance": instance, "mode": "off"}}, f.time_s)
            failed_at = f.time_s
        if failed_at is not None:
            err.append(math.dist(f.pos_ned_m, hold.pos_ned_m))
        if f.time_s >= SETTLE_S + 8.0:
            break
    assert lp.fb.failed == frozenset({instance - 1})
    assert max(err) < 0.3
    assert err[-1] < 0.01


def test_detected_failure_reaches_the_commander_health():
    """Full pipeline (OfflineLoop): a motor cut in simbridge without telling the autopilot is
    detected from the rotor-speed feedback, announced, and clears the motor-outputs health bit."""
    from autopilot.app.offline import OfflineLoop
    lp = OfflineLoop(load_airframe("biotetra"), params={"AHRS_EKF_TYPE": 10})
    c = lp.commander
    lp.run_for(1.0)
    assert c.set_mode(4).result == 0 and c.arm().result == 0 and c.takeoff(1.5).result == 0
    lp.run_for(6.0)
    assert "MOTOR_OUTPUTS" in c.status().sensors.healthy
    lp.sim.faults.apply({"motor": {"instance": 4, "mode": "off"}}, lp.sim.time_s)
    lp.run_for(3.0)
    assert lp.ap.status.failed == frozenset({3})
    assert any("Motor 4 failed" in text for _, text in c.messages)
    assert "MOTOR_OUTPUTS" not in c.status().sensors.healthy
    assert lp.frame.pos_ned_m[2] < -1.0          # still flying (1.5 m above the start)
