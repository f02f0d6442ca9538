"""In-process closed loop of the tilt-rotor: simbridge's Simulator (wing, tails, slipstream,
pitot, tilt servos) + the autopilot's truth estimate, airspeed stage, tilt-rotor controller and
allocator, driven by a scripted setpoint schedule (no flight modes: the law alone).

Flight of `fly_profile`: climb to 20 m, hover, forward transition (velocity reference ramped at
1.5 m/s^2 to AIRSPEED_CRUISE), cruise, back transition (ramped down at 2 m/s^2, Q_TRANS_DECEL's
default), hover on the stopping point."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.allocation.tiltrotor_allocator import TiltrotorAllocator
from autopilot.app.sensor_frame import parse_state
from autopilot.control.tiltrotor.controller import (TiltrotorController,
                                                    tiltrotor_config_from_params)
from autopilot.estimation.airspeed import AirspeedStage
from autopilot.estimation.truth import TruthEstimator
from autopilot.params.store import ParamStore, load_schema
from autopilot.types import (ActuatorFeedback, FlightPhase, MotorState,
                             Setpoint, SetpointKind)
from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME
from sitl.geometry import quat_to_matrix

RATE_HZ = 250
ALT = 20.0


@dataclass
class Trace:
    t: list = field(default_factory=list)
    pos: list = field(default_factory=list)
    vel: list = field(default_factory=list)
    aoa: list = field(default_factory=list)       # truth wing AoA of the body [rad]
    beta: list = field(default_factory=list)
    airspeed: list = field(default_factory=list)  # truth |v - wind|
    airspeed_est: list = field(default_factory=list)
    tilt: list = field(default_factory=list)      # measured s_0 [rad]
    pitch: list = field(default_factory=list)
    thrust: list = field(default_factory=list)    # T_c the controller asked [N]
    rotor_f: list = field(default_factory=list)   # allocated rotor thrusts sum [N]

    def arrays(self):
        return {k: np.asarray(v) for k, v in self.__dict__.items()}


class TiltrotorLoop:
    def __init__(self, params: dict | None = None, seed: int = 0, wind=None):
        from simbridge.simulator import Simulator
        self.af = load_airframe("tiltrotor")
        self.params = ParamStore(load_schema(), self.af.parameters, None)
        for k, v in (params or {}).items():
            ok, why = self.params.set(k, v, persist=False)
            assert ok, why
        self.sim = Simulator(self.af, DEFAULT_HOME, seed, wind=wind)
        self.est = TruthEstimator()
        self.air = AirspeedStage(self.params, has_sensor=True)
        self.ctl = TiltrotorController(self.af, tiltrotor_config_from_params(self.params))
        self.alloc = TiltrotorAllocator(self.af)
        self.alloc.configure(self.params)
        self.out, self.status = self.alloc.idle(0.0, False)
        self.n = 0
        self.frame = None

    def step(self, sp: Setpoint | None):
        state = self.sim.step_frame(self.out.pwm_us, RATE_HZ)
        self.n += 1
        fr = parse_state(state, self.n)
        self.frame = fr
        est = self.air.update(self.est.update(fr), fr)
        fb = ActuatorFeedback(fr.time_s, fr.rotor_speed_rad_s, fr.servo_angle_rad)
        if sp is None:
            sp = Setpoint(fr.time_s, SetpointKind.IDLE)
        w = self.ctl.update(est, sp, self.status)
        motors = MotorState.SPIN_ARM if sp.kind == SetpointKind.IDLE else MotorState.RUN
        self.out, self.status = self.alloc.allocate(w, FlightPhase.HOVER, fb, motors)
        return fr, est


def truth_air(fr):
    R = quat_to_matrix(fr.q_ned_frd)
    vb = R.T @ np.asarray(fr.vel_ned_m_s)
    V = float(np.linalg.norm(vb))
    a = math.atan2(vb[2], vb[0])
    b = math.asin(max(-1.0, min(1.0, vb[1] / V))) if V > 1e-6 else 0.0
    return V, a, b, R


@dataclass(frozen=True)
class Profile:
    t_climb: float = 2.0          # RUN from here; climb at 3 m/s to ALT
    t_fwd: float = 14.0           # forward transition starts
    v_cruise: float = 14.0
    accel: float = 1.5
    t_back: float = 40.0          # back transition starts
    decel: float = 2.0
    t_end: float = 58.0


def profile_setpoint(pr: Profile, t: float, x_stop: list) -> Setpoint:
    if t < pr.t_climb:
        return None
    z = -min(ALT, 3.0 * (t - pr.t_climb))
    vz = -3.0 if -z < ALT else 0.0
    if t < pr.t_fwd:
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, z), vel_ned_m_s=(0.0, 0.0, vz))
    if t < pr.t_back:
        v = min(pr.v_cruise, pr.accel * (t - pr.t_fwd))
        a = pr.accel if v < pr.v_cruise else 0.0
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, -ALT),
                        vel_ned_m_s=(v, 0.0, 0.0), accel_ned_m_s2=(a, 0.0, 0.0),
                        use_position_xy=False)
    v = max(0.0, pr.v_cruise - pr.decel * (t - pr.t_back))
    if v > 0.0:
        return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(0.0, 0.0, -ALT),
                        vel_ned_m_s=(v, 0.0, 0.0), accel_ned_m_s2=(-pr.decel, 0.0, 0.0),
                        use_position_xy=False)
    return Setpoint(t, SetpointKind.POSITION, pos_ned_m=(x_stop[0], x_stop[1], -ALT))


def fly_profile(pr: Profile = Profile(), params: dict | None = None, each=None) -> Trace:
    lp = TiltrotorLoop(params)
    tr = Trace()
    x_stop = [0.0, 0.0]
    t = 0.0
    stopped = False
    while t < pr.t_end:
        sp = profile_setpoint(pr, t, x_stop)
        fr, est = lp.step(sp)
        t = fr.time_s
        if not stopped and t >= pr.t_back + pr.v_cruise / pr.decel:
            # hold where the vehicle is when the reference stops (the stopping point)
            x_stop[0], x_stop[1] = fr.pos_ned_m[0], fr.pos_ned_m[1]
            stopped = True
        V, a, b, R = truth_air(fr)
        tr.t.append(t)
        tr.pos.append(fr.pos_ned_m)
        tr.vel.append(fr.vel_ned_m_s)
        tr.aoa.append(a)
        tr.beta.append(b)
        tr.airspeed.append(V)
        tr.airspeed_est.append(est.airspeed.airspeed_m_s)
        tr.tilt.append(float(np.mean(fr.servo_angle_rad)) if fr.servo_angle_rad else 0.0)
        tr.pitch.append(math.asin(max(-1.0, min(1.0, -R[2, 0]))))
        tr.thrust.append(lp.ctl.last_thrust_n)
        tr.rotor_f.append(float(np.sum(lp.alloc.last_thrust_n)))
        if each is not None:
            each(fr, est, lp)
    return tr
