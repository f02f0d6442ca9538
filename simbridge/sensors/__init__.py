"""Sensor models: IMU, barometer, magnetometer, GPS, battery monitor.

Every random draw comes from one seeded stream (`NormalStream`) so that the same seed and the
same actuator frames give bit-identical outputs.
"""
