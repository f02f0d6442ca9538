"""Airframe components: one module per kind of part, each a dataclass plus its YAML parser,
registered in the open table `KINDS` (sitl/components/registry.py). Shared by both processes:
simbridge builds its physics from them, the autopilot its allocation.

Registration order is parse order (a kind may read the kinds before it):
hinges, rotor_models, rotors, body, battery, sensors, arm. A new kind is one new module imported
here (docs/simbridge.md, sitl/params/airframes/README.md).
"""
from sitl.components.source import AirframeError, Section, YMap, deep_merge, load_yaml
from sitl.components.registry import KINDS, ComponentKind, component
from sitl.components.hinges import (Hinge, HingeAxis, PwmMap, ServoRef, ServoSpec,  # noqa: F401
                                    hinge_angles, rotor_poses, rot_about, servo_axes, wrap_pi)
from sitl.components.rotors import Rotor, RotorModel                 # noqa: F401 (registers)
from sitl.components.body import BodyModel                            # noqa: F401
from sitl.components.battery import BatteryModel                      # noqa: F401
from sitl.components.sensors import SENSOR_KEYS                       # noqa: F401
from sitl.components.arm import Arm, ArmJoint, ArmLink, TorquePwm      # noqa: F401

__all__ = ["AirframeError", "Section", "YMap", "deep_merge", "load_yaml", "KINDS",
           "ComponentKind", "component", "Rotor", "RotorModel", "Hinge", "HingeAxis", "PwmMap",
           "ServoRef", "ServoSpec", "hinge_angles", "rotor_poses", "rot_about", "servo_axes",
           "wrap_pi", "BodyModel", "BatteryModel", "SENSOR_KEYS", "Arm", "ArmJoint", "ArmLink",
           "TorquePwm"]
