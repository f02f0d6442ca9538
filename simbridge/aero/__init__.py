"""Aerodynamic loads on the airframe body (rotor loads live in simbridge.actuators)."""
