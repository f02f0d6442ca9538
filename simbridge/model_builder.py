"""Build the MuJoCo model (MJCF text) of a rigid-body airframe.

The MuJoCo world itself is NED: gravity is +z (down), the ground plane is turned over
(quat 0 1 0 0) so its normal points up (-z), and the vehicle body's local axes are FRD. The
free joint's quaternion is therefore q_ned_frd directly, its linear velocity is NED and its
angular velocity is omega_frd (the body rates of OS4 eq. 2).

Landing gear: one small sphere per `body.gear_points_frd_m`. Contact is a heavily overdamped soft
constraint (solref time constant 4 ms, damping ratio 10) so the vehicle rests on its gear with
~0.04 mm sink and lands from 1 m (4.4 m/s) with < 0.02 m/s rebound (a critically damped
contact gives back e^-2 = 13.5 % of the impact speed as the contact relaxes).

Tilt-rotor modules (BioTetra, seed 000; `tilt_modules:` in the YAML, sitl/tilt_modules.py): see
`_tilt_bodies` below and docs/simbridge.md.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sitl.airframe import Airframe
from sitl.geometry import G
from sitl.tilt_modules import TiltModuleSet, tilt_modules_of
CONTACT_SOLREF = "0.004 10"      # time constant [s], damping ratio (overdamped: no rebound)
CONTACT_SOLIMP = "0.99 0.999 0.001"
GEAR_FRICTION = "0.8 0.005 0.0001"


def _f(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def start_height_m(af: Airframe) -> float:
    """NED z of the CoM with the lowest gear sphere touching the ground plane z = 0."""
    pts = af.body.gear_points_frd_m
    if not pts:
        return 0.0
    return -(max(p[2] for p in pts) + af.body.gear_radius_m)


def build_mjcf(af: Airframe, timestep_s: float = 0.001, gravity: float = G) -> str:
    """MJCF for `af`: one free body with the YAML's mass/inertia and gear contact spheres
    (tilt-rotor airframes: plus the module joints, `_build_tilt_mjcf`)."""
    tm = tilt_modules_of(af)
    if tm is not None:
        return _build_tilt_mjcf(af, tm, timestep_s, gravity)
    rotors = "\n".join(
        f'      <site name="rotor{i}" type="cylinder" size="0.05 0.003" pos="{_f(ro.position_frd_m)}"'
        f' rgba="0.2 0.6 1 0.4"/>' for i, ro in enumerate(af.rotors))
    inertial = f'<inertial pos="0 0 0" mass="{af.mass_kg!r}" diaginertia="{_f(af.inertia_kg_m2)}"/>'
    return _mjcf(af, timestep_s, gravity, inertial, rotors)


def _gear_geoms(af: Airframe) -> str:
    r = af.body.gear_radius_m
    return "\n".join(
        f'      <geom name="gear{i}" type="sphere" size="{r!r}" pos="{_f(p)}" '
        f'contype="1" conaffinity="0" condim="3" friction="{GEAR_FRICTION}" '
        f'solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"/>'
        for i, p in enumerate(af.body.gear_points_frd_m))


def _mjcf(af: Airframe, timestep_s: float, gravity: float, inertial: str, children: str,
          actuators: str = "") -> str:
    """The one MJCF template: NED world with the turned-over ground plane, the vehicle's free
    body with `inertial`, an IMU site, `children` (rotor sites or module bodies) and the gear."""
    return f"""<mujoco model="{af.name}">
  <compiler angle="radian"/>
  <option timestep="{timestep_s!r}" integrator="RK4" gravity="0 0 {gravity!r}" cone="elliptic"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" quat="0 1 0 0" contype="0" conaffinity="1"
          condim="3" friction="{GEAR_FRICTION}" solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"
          rgba="0.5 0.6 0.5 1"/>
    <body name="vehicle" pos="0 0 {start_height_m(af)!r}">
      <freejoint name="root"/>
      {inertial}
      <site name="imu" pos="0 0 0"/>
{children}
{_gear_geoms(af)}
    </body>
  </worldbody>{actuators}
</mujoco>
"""


# -- tilt-rotor modules --------------------------------------------------------------------------
MIN_STAGE_MASS_KG = 1e-4          # a stage given as massless still needs a body to carry a joint
MIN_STAGE_INERTIA_KG_M2 = 1e-8
SERVO_VELOCITY_LOOP_S = 0.002     # servo's inner (velocity) loop time constant, see ServoGains


def _skew_sq(p: np.ndarray) -> np.ndarray:
    """|p|^2 I - p p^T: the parallel-axis term of a unit point mass at p."""
    return float(p @ p) * np.eye(3) - np.outer(p, p)


@dataclass(frozen=True)
class StageInertia:
    """What the servos of one module move (the same for every module). CoM of both stages on the
    hinge intersection p_i, isotropic inertia (the YAML gives one number per stage): the stage
    inertia is the same about any hinge axis and the assembly's inertia does not depend on tilt."""
    alpha_mass_kg: float
    alpha_inertia_kg_m2: float
    beta_mass_kg: float
    beta_inertia_kg_m2: float


def stage_inertia(tm: TiltModuleSet) -> StageInertia:
    return StageInertia(max(tm.alpha_stage_mass_kg, MIN_STAGE_MASS_KG),
                        max(tm.alpha_stage_inertia_kg_m2, MIN_STAGE_INERTIA_KG_M2),
                        max(tm.beta_stage_mass_kg, MIN_STAGE_MASS_KG),
                        max(tm.beta_stage_inertia_kg_m2, MIN_STAGE_INERTIA_KG_M2))


def hub_inertial(af: Airframe, tm: TiltModuleSet) -> tuple[float, np.ndarray, np.ndarray]:
    """(mass, CoM [FRD], inertia about that CoM [3x3, FRD]) of the hub: the YAML's total
    (CoM at the body origin, principal inertia `inertia_kg_m2`) minus the moving stages of every
    module, so the assembled vehicle has exactly the YAML's mass and, at zero tilt (and at any
    tilt, the stages being isotropic about p_i), the YAML's inertia. Ideal actuators have no
    moving bodies: the hub is the whole vehicle."""
    total_j = np.diag(np.asarray(af.inertia_kg_m2, float))
    if tm.ideal_actuators:
        return af.mass_kg, np.zeros(3), total_j
    st = stage_inertia(tm)
    m_stage = st.alpha_mass_kg + st.beta_mass_kg
    i_stage = st.alpha_inertia_kg_m2 + st.beta_inertia_kg_m2
    p = tm.positions_frd_m
    m_hub = af.mass_kg - tm.n * m_stage
    if not m_hub > 0:
        raise ValueError(f"{af.name}: moving module masses ({tm.n} x {m_stage:g} kg) leave no "
                         f"hub mass out of mass_kg = {af.mass_kg:g}")
    com = -m_stage * p.sum(axis=0) / m_hub
    j_hub = total_j - sum(m_stage * _skew_sq(p[i]) + i_stage * np.eye(3) for i in range(tm.n))
    j_hub -= m_hub * _skew_sq(com)                   # about the hub's own CoM
    ev = np.linalg.eigvalsh(j_hub)
    if not (ev[0] > 0 and 2 * ev.max() <= ev.sum() * (1 + 1e-9)):
        raise ValueError(f"{af.name}: inertia_kg_m2 {af.inertia_kg_m2} minus the moving module "
                         f"parts leaves a non-physical hub inertia (eigenvalues {ev})")
    return m_hub, com, j_hub


@dataclass(frozen=True)
class ServoGains:
    """One servo joint as a MuJoCo position actuator: torque = kp (ctrl - q) - kv qdot.

    The servo model (docs/simbridge.md) is a velocity loop (time constant tv, the servo motor's
    mechanical/electrical lag) inside the position loop of time constant T:
        I qddot = kv (v_cmd - qdot),   v_cmd = sat_R((theta_cmd - q) / (T + tv))
    With kv = I (1/T + 1/tv) and kp = kv / (T + tv) = I / (T tv), the unsaturated closed loop
    is exactly two first-order lags in series, 1 / ((T s + 1)(tv s + 1)); when saturated the
    joint moves at exactly the slew-rate limit R (qdot is a first-order filtered v_cmd, so it
    never exceeds R). The simulator writes the saturation as ctrl = x + sat(theta_cmd - x,
    R (T + tv)) around the mid-substep position x (position actuator control = angle).
    Stable with RK4: the fastest pole 1/tv is <= 0.5 / dt (tv = max(2 ms, 2 dt))."""
    inertia_kg_m2: float
    kp: float
    kv: float
    lead_rad: float            # R (T + tv): command offset that means "move at the rate limit"
    range_rad: tuple[float, float] | None
    max_rate_rad_s: float


def servo_gains(tm: TiltModuleSet, timestep_s: float) -> list[ServoGains]:
    """Gains of the 2n joints in the order alpha_1..alpha_n, beta_1..beta_n. The alpha joint moves
    the alpha stage, the beta joint both stages (hinge axes orthogonal and through the common
    CoM: the two joints' inertias are decoupled)."""
    st = stage_inertia(tm)
    tv = max(SERVO_VELOCITY_LOOP_S, 2.0 * timestep_s)
    out = []
    for spec, inertia in ((tm.alpha_servo, st.alpha_inertia_kg_m2),
                          (tm.beta_servo, st.alpha_inertia_kg_m2 + st.beta_inertia_kg_m2)):
        t = max(spec.time_constant_s, 2.0 * timestep_s)
        kv = inertia * (1.0 / t + 1.0 / tv)
        g = ServoGains(inertia, kv / (t + tv), kv, spec.max_rate_rad_s * (t + tv),
                       spec.range_rad, spec.max_rate_rad_s)
        out += [g] * tm.n
    return out


def _tilt_bodies(tm: TiltModuleSet, gains: list[ServoGains]) -> str:
    """Per module: outer body on the beta hinge (axis beta_axis_frd, fixed in the hub) carrying
    the beta stage, inner body on the alpha hinge (axis alpha_axis_frd(i, 0) in the beta body,
    i.e. turned by beta) carrying motor and rotor. Both hinges pass through p_i (seed eq. 1);
    right-handed joint angles are the (alpha, beta) of eq. 16 (sitl/tilt_modules.py)."""
    st = stage_inertia(tm)
    n, out = tm.n, []
    for i in range(n):
        rng = []
        for g, name in ((gains[n + i], "beta"), (gains[i], "alpha")):
            rng.append("" if g.range_rad is None else
                       f' limited="true" range="{g.range_rad[0]!r} {g.range_rad[1]!r}"')
        d0 = tm.thrust_dir_frd(i, 0.0, 0.0)
        out.append(f"""      <body name="m{i}_beta" pos="{_f(tm.positions_frd_m[i])}">
        <joint name="m{i}_beta" type="hinge" axis="{_f(tm.beta_axis_frd(i))}"{rng[0]}/>
        <inertial pos="0 0 0" mass="{st.beta_mass_kg!r}" diaginertia="{_f([st.beta_inertia_kg_m2] * 3)}"/>
        <body name="m{i}_alpha" pos="0 0 0">
          <joint name="m{i}_alpha" type="hinge" axis="{_f(tm.alpha_axis_frd(i, 0.0))}"{rng[1]}/>
          <inertial pos="0 0 0" mass="{st.alpha_mass_kg!r}" diaginertia="{_f([st.alpha_inertia_kg_m2] * 3)}"/>
          <site name="rotor{i}" type="cylinder" size="0.05 0.003" zaxis="{_f(d0)}" rgba="0.2 0.6 1 0.4"/>
        </body>
      </body>""")
    return "\n".join(out)


def _tilt_actuators(tm: TiltModuleSet, gains: list[ServoGains]) -> str:
    n, out = tm.n, []
    for j, g in enumerate(gains):
        name = f"m{j % n}_{'alpha' if j < n else 'beta'}"
        out.append(f'    <general name="{name}" joint="{name}" gaintype="fixed" gainprm="{g.kp!r}" '
                   f'biastype="affine" biasprm="0 {-g.kp!r} {-g.kv!r}"/>')
    return "\n".join(out)


def _build_tilt_mjcf(af: Airframe, tm: TiltModuleSet, timestep_s: float, gravity: float) -> str:
    """The hub (free body, `hub_inertial`) with gear spheres and, unless the actuators are ideal,
    two actuated hinge joints per module (`_tilt_bodies`, `_tilt_actuators`). Ideal actuators:
    one rigid body with the YAML's mass/inertia; the simulator turns the thrust axes itself."""
    m_hub, com, j = hub_inertial(af, tm)
    full = _f([j[0, 0], j[1, 1], j[2, 2], j[0, 1], j[0, 2], j[1, 2]])
    if tm.ideal_actuators:
        modules = "\n".join(
            f'      <site name="rotor{i}" type="cylinder" size="0.05 0.003" '
            f'pos="{_f(tm.positions_frd_m[i])}" zaxis="{_f(tm.thrust_dir_frd(i, 0.0, 0.0))}" '
            f'rgba="0.2 0.6 1 0.4"/>' for i in range(tm.n))
        actuators = ""
    else:
        gains = servo_gains(tm, timestep_s)
        modules = _tilt_bodies(tm, gains)
        actuators = f"\n  <actuator>\n{_tilt_actuators(tm, gains)}\n  </actuator>"
    inertial = f'<inertial pos="{_f(com)}" mass="{m_hub!r}" fullinertia="{full}"/>'
    return _mjcf(af, timestep_s, gravity, inertial, modules, actuators)
