"""simbridge: the physics process of the SITL (MuJoCo rigid body, rotors, environment, sensors).

It speaks only the ArduPilot-JSON-shaped link of `sitl.jsonlink`; it knows nothing of MAVLink,
flight modes or ground stations. Conventions: world NED, body FRD, SI units, radians,
quaternion (w, x, y, z) rotating FRD -> NED.
"""
