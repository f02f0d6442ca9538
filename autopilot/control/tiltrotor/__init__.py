"""Seed 002 §4.3 tilt-rotor control: the aerodynamic model the controller carries, the thrust-vector law, the controller."""
