"""Actuators acting on the rigid body: rotors driven by speed-controlled motors."""
from simbridge.actuators.rotors import RotorSet, esc_speed_command

__all__ = ["RotorSet", "esc_speed_command"]
