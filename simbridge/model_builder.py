"""Build the MuJoCo model (MJCF text) of a rigid-body airframe.

The MuJoCo world itself is NED: gravity is +z (down), the ground plane is turned over
(quat 0 1 0 0) so its normal points up (-z), and the vehicle body's local axes are FRD. The
free joint's quaternion is therefore q_ned_frd directly, its linear velocity is NED and its
angular velocity is omega_frd (the body rates of OS4 eq. 2).

Landing gear: one small sphere per `body.gear_points_frd_m`. Contact is a heavily overdamped soft
constraint (solref time constant 4 ms, damping ratio 10) so the vehicle rests on its gear with
~0.04 mm sink and lands from 1 m (4.4 m/s) with < 0.02 m/s rebound (a critically damped
contact gives back e^-2 = 13.5 % of the impact speed as the contact relaxes).
"""
from __future__ import annotations

from sitl.airframe import Airframe

G = 9.80665                      # standard gravity [m/s^2], the same value the IMU model uses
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
    """MJCF for `af`: one free body with the YAML's mass/inertia and gear contact spheres."""
    r = af.body.gear_radius_m
    gear = "\n".join(
        f'      <geom name="gear{i}" type="sphere" size="{r!r}" pos="{_f(p)}" '
        f'contype="1" conaffinity="0" condim="3" friction="{GEAR_FRICTION}" '
        f'solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"/>'
        for i, p in enumerate(af.body.gear_points_frd_m))
    rotors = "\n".join(
        f'      <site name="rotor{i}" type="cylinder" size="0.05 0.003" pos="{_f(ro.position_frd_m)}"'
        f' rgba="0.2 0.6 1 0.4"/>' for i, ro in enumerate(af.rotors))
    return f"""<mujoco model="{af.name}">
  <compiler angle="radian"/>
  <option timestep="{timestep_s!r}" integrator="RK4" gravity="0 0 {gravity!r}" cone="elliptic"/>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" quat="0 1 0 0" contype="0" conaffinity="1"
          condim="3" friction="{GEAR_FRICTION}" solref="{CONTACT_SOLREF}" solimp="{CONTACT_SOLIMP}"
          rgba="0.5 0.6 0.5 1"/>
    <body name="vehicle" pos="0 0 {start_height_m(af)!r}">
      <freejoint name="root"/>
      <inertial pos="0 0 0" mass="{af.mass_kg!r}" diaginertia="{_f(af.inertia_kg_m2)}"/>
      <site name="imu" pos="0 0 0"/>
{rotors}
{gear}
    </body>
  </worldbody>
</mujoco>
"""
