"""Local tangent plane (NED) <-> geodetic conversions, on the WGS-84 ellipsoid's local radii.

Good to millimetres within a few kilometres of the origin, which is all a SITL flight needs.
Geodetic latitude/longitude are in degrees at this boundary only (MAVLink and users speak
degrees); everything else is metres.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

_A = 6378137.0               # WGS-84 semi-major axis [m]
_E2 = 6.69437999014e-3       # first eccentricity squared


@dataclass(frozen=True, slots=True)
class GeoOrigin:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float

    @property
    def radii(self) -> tuple[float, float]:
        """(meridian radius M, prime-vertical radius N * cos(lat)) at the origin [m/rad]."""
        phi = math.radians(self.lat_deg)
        s = math.sin(phi)
        w = math.sqrt(1.0 - _E2 * s * s)
        m = _A * (1.0 - _E2) / (w ** 3)
        n = _A / w
        return m, n * math.cos(phi)


def ned_to_geodetic(origin: GeoOrigin, n: float, e: float, d: float) -> tuple[float, float, float]:
    m, nc = origin.radii
    return (origin.lat_deg + math.degrees(n / m),
            origin.lon_deg + math.degrees(e / nc),
            origin.alt_amsl_m - d)


def geodetic_to_ned(origin: GeoOrigin, lat_deg: float, lon_deg: float,
                    alt_amsl_m: float) -> tuple[float, float, float]:
    m, nc = origin.radii
    dlon = (lon_deg - origin.lon_deg + 180.0) % 360.0 - 180.0
    return (math.radians(lat_deg - origin.lat_deg) * m,
            math.radians(dlon) * nc,
            origin.alt_amsl_m - alt_amsl_m)


def parse_home(text: str) -> GeoOrigin:
    """'LAT,LON,ALT' (degrees, degrees, metres AMSL) -> GeoOrigin; ValueError when malformed."""
    parts = [p.strip() for p in str(text).split(",")]
    if len(parts) not in (3, 4):
        raise ValueError(f"home must be LAT,LON,ALT[,HEADING], got {text!r}")
    lat, lon, alt = (float(p) for p in parts[:3])
    if not (math.isfinite(lat) and math.isfinite(lon) and math.isfinite(alt)):
        raise ValueError("home must be finite")
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 180.0 and -500.0 < alt < 9000.0):
        raise ValueError(f"home out of range: {text!r}")
    return GeoOrigin(lat, lon, alt)


# ArduPilot SITL's default location (CMAC, Canberra), so users see a familiar map.
DEFAULT_HOME = GeoOrigin(-35.363261, 149.165230, 584.0)
