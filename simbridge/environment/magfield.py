"""Earth magnetic field at the vehicle: a constant NED vector [gauss].

Default: WMM-2020 near ArduPilot's default home (CMAC, Canberra, -35.36 149.17): total intensity
~0.57 G, inclination -66 deg (field points up in the southern hemisphere), declination +12 deg E:
N = H cos(12 deg), E = H sin(12 deg), D = -F sin(66 deg) with H = F cos(66 deg).
"""
from __future__ import annotations

CANBERRA_NED_GAUSS = (0.227, 0.048, -0.521)
