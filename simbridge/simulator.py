"""One vehicle in one world, stepped a frame at a time (the physics side of the lockstep link).

Rigid body (OS4 eq. 2) integrated by MuJoCo (RK4, world = NED, body = FRD, see model_builder);
per substep the rotor wrench (actuators.rotors, OS4 eq. 4-10), the gyroscopic torque (eq. 5) and
body drag (aero.drag) are applied as generalized forces: force in world axes, torque in body axes
(MuJoCo's free-joint rotational dofs are body-frame), held over the substep. The gyroscopic term
uses omega extrapolated to mid-substep with the last acceleration, which makes it second order
(total angular momentum drifts ~3e-6 per second at 1 kHz instead of ~6e-4).
Sensors are sampled once per frame. `faults` (simbridge.faults.FaultState) holds the run-time
sensor and motor faults; scheduled ones are applied at the first frame at or after their time.

Tilt-rotor airframes (`tilt_modules:`, BioTetra seed 000) take `_step_frame_tilt`: the servo
joints are MuJoCo's (model_builder), the rotor wrench is recomputed every substep on the live
thrust axes (simbridge.actuators.tilt), and the state gains "servos" (joint angles). Fixed-rotor
airframes never touch that path.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco

from sitl.airframe import Airframe
from sitl.geo import DEFAULT_HOME, GeoOrigin
from sitl.geometry import G, quat_to_rot
from sitl.tilt_modules import tilt_modules_of
from simbridge.actuators import RotorSet
from simbridge.actuators.tilt import TiltActuators
from simbridge.aero.drag import body_drag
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
        self._opt = self.model.opt
        self.rotors = RotorSet(airframe)
        tm = tilt_modules_of(airframe)
        self.tilt = None if tm is None else TiltActuators(airframe, tm, self.model,
                                                          1.0 / physics_rate_hz)
        self.normals = NormalStream(seed)
        n = self.normals
        self.wind = Wind(wind or WindConfig(), n)
        s = airframe.sensors
        self.imu, self.baro = Imu(s, n), Baro(s, n)
        self.mag, self.gps = Mag(s, n, mag_field_ned_gauss), Gps(s, n, home)
        self.battery = Battery(airframe.battery)
        self.faults = FaultState(n_motors=airframe.n_rotors)
        for sensor in (self.imu, self.baro, self.mag, self.gps):
            sensor.faults = self.faults
        self._drag = airframe.body.drag_coeff_n_s2_m2
        self._rates: dict[float, _Substeps] = {}
        self.reset()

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
        self.rotors.reset()
        if self.tilt is not None:
            self.tilt.reset()
        self.wind.reset()
        self.imu.reset()
        for sensor in (self.baro, self.mag, self.gps, self.battery):
            sensor.reset()
        self.wind_ned = self.wind.cfg.steady_ned_m_s
        self.faults.clear()

    def set_state(self, pos_ned=None, vel_ned=None, quat=None, omega_frd=None,
                  rotor_speeds=None, servo_angles=None) -> None:
        """Place the vehicle (tests, scenarios); unspecified parts keep their value.
        `servo_angles` (tilt modules: alpha_1..n, beta_1..n [rad]) puts the joints there at rest
        and makes that the servo target."""
        d = self.data
        if pos_ned is not None:
            d.qpos[0:3] = pos_ned
        if quat is not None:
            d.qpos[3:7] = quat
        if vel_ned is not None:
            d.qvel[0:3] = vel_ned
        if omega_frd is not None:
            d.qvel[3:6] = omega_frd
        if rotor_speeds is not None:
            self.rotors.reset(rotor_speeds)
        if self.tilt is not None:
            self.tilt.resync()
        if servo_angles is not None:
            if self.tilt is None:
                raise ValueError(f"{self.af.name} has no tilt servos")
            self.tilt.reset(servo_angles)
            if not self.tilt.ideal:
                for j, a in enumerate(self.tilt.target):
                    d.qpos[self.tilt.qadr[j]] = a
                    d.qvel[self.tilt.vadr[j]] = 0.0
                    d.ctrl[j] = a
        mujoco.mj_forward(self.model, d)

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
        """Advance one frame with the given PWM [us] per channel; return the JSON state dict."""
        if self.tilt is not None:
            return self._step_frame_tilt(pwm_us, frame_rate_hz)
        ss = self._substeps(frame_rate_hz)
        m, d = self.model, self.data
        if self._opt.timestep != ss.dt:
            self._opt.timestep = ss.dt
        wn, we, wd = self.wind_ned = self.wind.update(ss.frame_dt)
        cx, cy, cz = self._drag
        qpos, qvel, qacc, qfrc = self._qpos, self._qvel, self._qacc, self._qfrc
        hdt = 0.5 * ss.dt
        step = mujoco.mj_step
        w_cmd = self.rotors.commands(pwm_us)
        if self.faults.motor is not None:
            w_cmd = self._motor_faults(w_cmd)
        for fx, fy, fz, tx, ty, tz, hx, hy, hz in self.rotors.plan(w_cmd, ss.n, ss.dt):
            _, _, _, qw, qx, qy, qz = qpos.tolist()
            vn, ve, vd, p, q, r = qvel.tolist()
            _, _, _, pd, qd, rd = qacc.tolist()          # omega at mid-substep (gyro term)
            p += hdt * pd
            q += hdt * qd
            r += hdt * rd
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_to_rot(qw, qx, qy, qz)
            an, ae, ad = vn - wn, ve - we, vd - wd
            dx, dy, dz = body_drag(cx, cy, cz, r00 * an + r10 * ae + r20 * ad,
                                   r01 * an + r11 * ae + r21 * ad, r02 * an + r12 * ae + r22 * ad)
            fx += dx
            fy += dy
            fz += dz
            qfrc[:] = (r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz,
                       r20 * fx + r21 * fy + r22 * fz,
                       tx - (q * hz - r * hy), ty - (r * hx - p * hz), tz - (p * hy - q * hx))
            step(m, d)
        return self._state(ss.frame_dt)

    def _motor_faults(self, w_cmd: list[float]) -> list[float]:
        """An off motor (faults.motor, 1-based) gets speed command 0: it spins down."""
        off = self.faults.motor
        return [0.0 if k + 1 in off else w for k, w in enumerate(w_cmd)]

    def _step_frame_tilt(self, pwm_us, frame_rate_hz: float) -> dict:
        """step_frame for tilt modules: per substep the servo controls and the rotor wrench on
        the live axes (TiltActuators.substep), then drag and the gyroscopic term as above, with
        the rotors' momentum H and its body-frame rate dH/dt from the module motion."""
        ss = self._substeps(frame_rate_hz)
        m, d = self.model, self.data
        if self._opt.timestep != ss.dt:
            self._opt.timestep = ss.dt
        wn, we, wd = self.wind_ned = self.wind.update(ss.frame_dt)
        cx, cy, cz = self._drag
        qpos, qvel, qacc, qfrc, ctrl = self._qpos, self._qvel, self._qacc, self._qfrc, d.ctrl
        hdt = 0.5 * ss.dt
        step = mujoco.mj_step
        tilt, rotors = self.tilt, self.rotors
        tilt.set_commands(pwm_us, qpos.tolist())
        w_cmd = rotors.commands(pwm_us)
        if self.faults.motor is not None:
            w_cmd = self._motor_faults(w_cmd)
        for w_mid, w_dot in rotors.speed_plan(w_cmd, ss.n, ss.dt):
            qp, qv, qa = qpos.tolist(), qvel.tolist(), qacc.tolist()
            fx, fy, fz, tx, ty, tz, hx, hy, hz, ex, ey, ez = tilt.substep(
                qp, qv, qa, hdt, w_mid, w_dot, ctrl)
            qw, qx, qy, qz = qp[3:7]
            vn, ve, vd, p, q, r = qv[:6]
            p += hdt * qa[3]
            q += hdt * qa[4]
            r += hdt * qa[5]
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = quat_to_rot(qw, qx, qy, qz)
            an, ae, ad = vn - wn, ve - we, vd - wd
            dx, dy, dz = body_drag(cx, cy, cz, r00 * an + r10 * ae + r20 * ad,
                                   r01 * an + r11 * ae + r21 * ad, r02 * an + r12 * ae + r22 * ad)
            fx += dx
            fy += dy
            fz += dz
            qfrc[:6] = (r00 * fx + r01 * fy + r02 * fz, r10 * fx + r11 * fy + r12 * fz,
                        r20 * fx + r21 * fy + r22 * fz,
                        tx - (q * hz - r * hy) - ex, ty - (r * hx - p * hz) - ey,
                        tz - (p * hy - q * hx) - ez)
            step(m, d)
        return self._state(ss.frame_dt)

    def _state(self, frame_dt: float) -> dict:
        d = self.data
        t = d.time
        if self.faults.schedule:
            self.faults.tick(t)
        qp = self._qpos.tolist()
        x, y, z, qw, qx, qy, qz = qp[:7]
        vel = self._qvel.tolist()
        p, q, r = vel[3:6]
        an, ae, ad = self._qacc.tolist()[:3]   # RK4-averaged acceleration of the last substep
        rm = quat_to_rot(qw, qx, qy, qz)
        ad -= G
        accel = [rm[0] * an + rm[3] * ae + rm[6] * ad, rm[1] * an + rm[4] * ae + rm[7] * ad,
                 rm[2] * an + rm[5] * ae + rm[8] * ad]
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
        bat.update(self.rotors.shaft_power_w(), frame_dt)
        out = {"timestamp": t, "imu": {"gyro": gyro, "accel_body": accel},
               "position": pos, "velocity": vel_ned, "quaternion": [qw, qx, qy, qz],
               "frame_count": 0,
               "battery": {"voltage": bat.voltage, "current": bat.current,
                           "consumed_mah": bat.consumed_mah},
               "rpm": self.rotors.speeds(), "on_ground": d.ncon > 0,
               "wind": list(self.wind_ned), "sensors": sensors}
        if self.tilt is not None:
            out["servos"] = self.tilt.measured(qp)
        return out
