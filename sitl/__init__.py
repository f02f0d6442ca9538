"""Shared contract of the two SITL processes: airframe files, the physics link packets, launcher.

`autopilot` and `simbridge` both import from here and never from each other, so either side can
be swapped for a third-party one that speaks the same ArduPilot-JSON-shaped link.
"""
