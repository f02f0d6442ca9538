"""One vehicle in one world, stepped a frame at a time (the physics side of the lockstep link).

Rigid body (OS4 eq. 2) integrated by MuJoCo (RK4, world = NED, body = FRD, see model_builder);
the airframe's components (simbridge.components: hinges, rotors, body, ...) each contribute
their wrench every substep through one interface, summed here and applied as generalized
forces: force in world axes, torque in body axes (MuJoCo's free-joint rotational dofs are
body-frame), held over the substep. Components get the body rates at mid-substep, extrapolated
with the last acceleration (second-order gyroscopic terms: total angular momentum drifts ~3e-6
per second at 1 kHz instead of ~6e-4). Joints of the components (servos) are MuJoCo's.
Sensors are sampled once per frame. `faults` (simbridge.faults.FaultState) holds the run-time
sensor and motor faults; scheduled ones are applied at the first frame at or after their time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from sitl.airframe import Airframe
from sitl.geo import DEFAULT_HOME, GeoOrigin
from sitl.geometry import G, quat_to_rot
from simbridge.components import PHYSICS, FrameInput, PhysicsComponent
from simbridge.environment.magfield import CANBERRA_NED_GAUSS
from simbridge.environment.wind import Wind, WindConfig
from simbridge.faults import FaultState
from simbridge.model_builder import build_mjcf
from simbridge.sensors.baro import Baro
from simbridge.sensors.battery import Battery
from simbridge.sensors.gps import Gps
from simbridge.sensors.imu import Imu
from simbridge.sensors.mag import Mag
from simbridge.sensors.noise import NormalStream
from simbridge.sim_params import SimParams

SETTLE_S = 1.0   # reset() lets the vehicle settle on its gear, then restarts the clock at 0


@dataclass(frozen=True)
class _Substeps:
    n: int
    dt: float
    frame_dt: float


class Simulator:
    def __init__(self, airframe: Airframe, home: GeoOrigin = DEFAULT_HOME, seed: int = 0,
                 physics_rate_hz: float = 1000.0, wind: WindConfig | None = None,
                 mag_field_ned_gauss=CANBERRA_NED_GAUSS):
        if not physics_rate_hz > 0:
            raise ValueError("physics rate must be > 0")
        self.af, self.home, self.physics_rate_hz = airframe, home, float(physics_rate_hz)
        self.model = mujoco.MjModel.from_xml_string(build_mjcf(airframe, 1.0 / physics_rate_hz))
        self.data = mujoco.MjData(self.model)
        self._qpos, self._qvel = self.data.qpos, self.data.qvel
        self._qacc, self._qfrc = self.data.qacc, self.data.qfrc_applied
        self._v0 = None                      # free-joint velocity at the start of the frame
        self._opt = self.model.opt
        self.parts: dict = {}
        for kind, cls in PHYSICS.items():
            if cls.present(airframe):
                self.parts[kind] = cls(airframe, self.model, self.data, 1.0 / physics_rate_hz,
                                       self.parts)
        self._comps = list(self.parts.values())
        base = PhysicsComponent
        self._measured = [c.measured for c in self._comps if type(c).measured is not base.measured]
        self._power = [c.power_w for c in self._comps if type(c).power_w is not base.power_w]
        self._begin = [c.begin_frame for c in self._comps
                       if type(c).begin_frame is not base.begin_frame]
        self._pre = [c.substep for c in self._comps if c.has_substep and not c.has_wrench]
        self._subs = [c.substep for c in self._comps if c.has_substep and c.has_wrench]
        self._planners = [c.frame_plan for c in self._comps if c.has_plan]
        self._zero_rows: dict[int, list] = {}
        self._frame = FrameInput(home_alt_m=home.alt_amsl_m)
        self._drag = tuple(sum(c.drag_coeff_n_s2_m2()[i] for c in self._comps) for i in range(3))
        self.normals = NormalStream(seed)
        n = self._frame.normals = self.normals
        for c in self._comps:
            c.normals = n                # components' sensor noise (encoders): the one stream
        self.wind = Wind(wind or WindConfig(), n)
        s = airframe.sensors
        self.imu, self.baro = Imu(s, n), Baro(s, n)
        self.mag, self.gps = Mag(s, n, mag_field_ned_gauss), Gps(s, n, home)
        self.battery = Battery(airframe.battery)
        self.faults = FaultState(n_motors=airframe.n_rotors)
        for sensor in (self.imu, self.baro, self.mag, self.gps):
            sensor.faults = self.faults
        self._rates: dict[float, _Substeps] = {}
        self.sim_params = None
        self.reset()
        self.sim_params = SimParams(self)    # run-time SIM_* parameters (applied on change)

    # -- state -------------------------------------------------------------------------------
    def reset(self) -> None:
        """Back to the start: on the gear at the NED origin, motors stopped, same random stream,
        no active faults (a fault schedule is kept)."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.opt.timestep = 1.0 / self.physics_rate_hz
        for _ in range(int(SETTLE_S * self.physics_rate_hz)):
            mujoco.mj_step(m, d)
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self.normals.reset()
        for c in self._comps:
            c.reset()
        self.wind.reset()
        self.imu.reset()
        for sensor in (self.baro, self.mag, self.gps, self.battery):
            sensor.reset()
        self.wind_ned = self.wind.steady
        self.faults.clear()
        if self.sim_params is not None:
            self.sim_params.reapply()

    def set_state(self, pos_ned=None, vel_ned=None, quat=None, omega_frd=None,
                  rotor_speeds=None, servo_angles=None, surface_angles=None,
                  joint_angles=None) -> None:
        """Place the vehicle (tests, scenarios); unspecified parts keep their value.
        `rotor_speeds` [rad/s] in rotor order; `servo_angles` [rad] in servo order (every hinge
        axis by ascending channel, sitl.components.servo_axes; BioTetra: alpha_1..n,
        beta_1..n) puts the joints there at rest and makes that the servo target;
        `surface_angles` [rad] the control surfaces (ascending channel) at rest there; `joint_angles`
        [rad] (arm joints, link order) puts the arm there at rest."""
        d = self.data
        if pos_ned is not None:
            d.qpos[0:3] = pos_ned
        if quat is not None:
            d.qpos[3:7] = quat
        if vel_ned is not None:
            d.qvel[0:3] = vel_ned
        if omega_frd is not None:
            d.qvel[3:6] = omega_frd
        given = {k: v for k, v in (("rotor_speeds", rotor_speeds),
                                   ("servo_angles", servo_angles),
                                   ("surface_angles", surface_angles),
                                   ("joint_angles", joint_angles)) if v is not None}
        for c in self._comps:
            c.place(d, given)
        if given:
            raise ValueError(f"{self.af.name} has nothing to take {sorted(given)}")
        mujoco.mj_forward(self.model, d)

    def com_ned_m(self) -> list[float]:
        """The whole vehicle's CoM now (NED, truth): the body origin of a rigid airframe, moved
        by an arm's links (tests; not on the hot path: it recomputes MuJoCo's kinematics)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        return self.data.subtree_com[1].tolist()

    @property
    def time_s(self) -> float:
        return self.data.time

    def _substeps(self, frame_rate_hz: float) -> _Substeps:
        s = self._rates.get(frame_rate_hz)
        if s is None:
            if not frame_rate_hz > 0:
                raise ValueError(f"frame rate must be > 0, got {frame_rate_hz}")
            n = max(1, math.ceil(self.physics_rate_hz / frame_rate_hz - 1e-9))
            s = self._rates[frame_rate_hz] = _Substeps(n, 1.0 / (frame_rate_hz * n),
                                                        1.0 / frame_rate_hz)
        return s

    # -- the hot path ------------------------------------------------------------------------
    def step_frame(self, pwm_us, frame_rate_hz: float) -> dict:
        """Advance one frame with the given PWM [us] per channel; return the JSON state dict.
        Every component takes its commands (`begin_frame`), then per substep each adds its
        wrench (FRD, at the CoM) and MuJoCo steps."""
        ss = self._substeps(frame_rate_hz)
        m, d = self.model, self.data
        if self._opt.timestep != ss.dt:
            self._opt.timestep = ss.dt
        qpos, qvel, qacc, qfrc = self._qpos, self._qvel, self._qacc, self._qfrc
        fr = self._frame
        fr.pwm_us, fr.n, fr.dt, fr.frame_dt = pwm_us, ss.n, ss.dt, ss.frame_dt
        fr.wind_ned = self.wind_ned = self.wind.update(ss.frame_dt)
        wn, we, wd = self.wind_ned
        fr.motor_off = self.faults.motor
        fr.qpos = qpos.tolist()
        for begin in self._begin:
            begin(fr)
        rows = self._rows(ss.n)
        self._v0 = qvel[:3].tolist()       # the frame's mean acceleration is (v1 - v0) / dt
        self._q0 = qpos[3:7].tolist()      # ... rotated into the body at mid-frame attitude
        hdt = 0.5 * ss.dt
        step = mujoco.mj_step
        pre, subs = self._pre, self._subs
        cx, cy, cz = self._drag
        for k in range(ss.n):
            fx, fy, fz, tx, ty, tz, hx, hy, hz = rows[k]    # planned: F, T, carried momentum H
            qp, qv, qa = qpos.tolist(), qvel.tolist(), qacc.tolist()
            p = qv[3] + hdt * qa[3]                      # omega at mid-substep (gyro terms)
            q = qv[4] + hdt * qa[4]
            r = qv[5] + hdt * qa[5]
            rot = quat_to_rot(qp[3], qp[4], qp[5], qp[6])
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
            an, ae, ad = qv[0] - wn, qv[1] - we, qv[2] - wd
            u = r00 * an + r10 * ae + r20 * ad           # air-relative velocity, FRD
            v = r01 * an + r11 * ae + r21 * ad
            w = r02 * an + r12 * ae + r22 * ad
            air = (u, v, w)
            tx -= q * hz - r * hy                        # gyroscopic -omega x H (OS4 eq. 5)
            ty -= r * hx - p * hz
            tz -= p * hy - q * hx
            if pre:                                      # state-only parts first (joints)
                for fn in pre:
                    fn(k, qp, qv, qa, p, q, r, rot, air)
            if subs:                                     # state-dependent wrenches
                for fn in subs:
                    a, b, c, e, f, g = fn(k, qp, qv, qa, p, q, r, rot, air)
                    fx += a
                    fy += b
                    fz += c
                    tx += e
                    ty += f
                    tz += g
            fx -= cx * u * abs(u)                        # quadratic drag (aero.drag.body_drag)
            fy -= cy * v * abs(v)
            fz -= cz * w * abs(w)
            qfrc[:6] = (r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz,
                        r20 * fx + r21 * fy + r22 * fz, tx, ty, tz)
            step(m, d)
        return self._state(ss.frame_dt)

    def _rows(self, n: int) -> list:
        """This frame's planned rows [F, T, H] per substep, summed over the planning components
        (zeros when none plans)."""
        plans = [p for p in (fp() for fp in self._planners) if p is not None]
        if len(plans) == 1:
            return plans[0]
        if plans:
            return np.sum(plans, axis=0).tolist()
        z = self._zero_rows.get(n)
        if z is None:
            z = self._zero_rows[n] = [(0.0,) * 9] * n
        return z

    def _state(self, frame_dt: float) -> dict:
        d = self.data
        t = d.time
        if self.faults.schedule:
            self.faults.tick(t)
        qp = self._qpos.tolist()
        x, y, z, qw, qx, qy, qz = qp[:7]
        vel = self._qvel.tolist()
        p, q, r = vel[3:6]
        # the accelerometer's specific force is the frame's mean (velocity change over the
        # frame / its length), as a real IMU integrates at kHz behind its anti-alias filter: the
        # last substep's acceleration alone misses a contact impulse in an earlier substep
        # (touchdown: up to 0.5 m/s of velocity the EKF never saw, issue #17 item 11)
        v0 = self._v0
        rm = quat_to_rot(qw, qx, qy, qz)
        if v0 is not None:
            an, ae, ad = ((vel[0] - v0[0]) / frame_dt, (vel[1] - v0[1]) / frame_dt,
                          (vel[2] - v0[2]) / frame_dt)
            a0, a1, a2, a3 = self._q0
            if a0 * qw + a1 * qx + a2 * qy + a3 * qz < 0.0:
                a0, a1, a2, a3 = -a0, -a1, -a2, -a3
            mw, mx, my, mz = a0 + qw, a1 + qx, a2 + qy, a3 + qz      # mid-frame attitude
            k = 1.0 / math.sqrt(mw * mw + mx * mx + my * my + mz * mz)
            ra = quat_to_rot(mw * k, mx * k, my * k, mz * k)
        else:
            an, ae, ad = self._qacc.tolist()[:3]
            ra = rm
        ad -= G
        accel = [ra[0] * an + ra[3] * ae + ra[6] * ad, ra[1] * an + ra[4] * ae + ra[7] * ad,
                 ra[2] * an + ra[5] * ae + ra[8] * ad]
        gyro = [p, q, r]
        pos = [x, y, z]
        vel_ned = vel[:3]
        ig, ia = self.imu.measure(gyro, accel, frame_dt)
        sensors = {"imu": {"gyro": ig, "accel": ia}}
        baro = self.baro.sample(t, self.home.alt_amsl_m - z)
        if baro is not None:
            sensors["baro"] = baro
        mag = self.mag.sample(t, rm)
        if mag is not None:
            sensors["mag"] = mag
        gps = self.gps.sample(t, pos, vel_ned)
        if gps is not None:
            sensors["gps"] = gps
        bat = self.battery
        power = 0.0
        for pw in self._power:
            power += pw()
        bat.update(power, frame_dt)
        out = {"timestamp": t, "imu": {"gyro": gyro, "accel_body": accel},
               "position": pos, "velocity": vel_ned, "quaternion": [qw, qx, qy, qz],
               "frame_count": 0,
               "battery": {"voltage": bat.voltage, "current": bat.current,
                           "consumed_mah": bat.consumed_mah},
               "on_ground": d.ncon > 0, "wind": list(self.wind_ned)}
        for meas in self._measured:
            m = meas(qp)
            extra = m.pop("sensors", None)       # a component's simulated sensor (the pitot)
            out.update(m)
            if extra:
                sensors.update(extra)
        # last: ArduPilot's parser takes the first match of each name, and `sensors` repeats
        # `imu`, `gyro`, `airspeed` (tests/unit/test_ardupilot_json_keys.py)
        out["sensors"] = sensors
        return out
