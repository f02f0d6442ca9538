"""ISA troposphere (ICAO 1993), valid to 11 km: temperature, pressure and density from altitude
AMSL."""
from __future__ import annotations

from sitl.geometry import G

T0_K = 288.15          # sea-level temperature
P0_PA = 101325.0       # sea-level pressure
LAPSE_K_M = 0.0065     # temperature lapse rate
EXP = G * 0.0289644 / (8.31446 * LAPSE_K_M)   # g M / (R L) = 5.2559
R_AIR = 8.31446 / 0.0289644                    # specific gas constant of dry air [J/(kg K)]
SEA_LEVEL_DENSITY = P0_PA / (R_AIR * T0_K)    # 1.2250 kg/m^3


def temperature_k(alt_m: float) -> float:
    return T0_K - LAPSE_K_M * alt_m


def pressure_pa(alt_m: float) -> float:
    return P0_PA * (temperature_k(alt_m) / T0_K) ** EXP


def altitude_m(p_pa: float) -> float:
    """Inverse of pressure_pa (pressure altitude)."""
    return (T0_K / LAPSE_K_M) * (1.0 - (p_pa / P0_PA) ** (1.0 / EXP))


def density(alt_m: float) -> float:
    """Air density [kg/m^3] (ideal gas, rho = p / (R T))."""
    t = T0_K - LAPSE_K_M * alt_m
    return P0_PA * (t / T0_K) ** EXP / (R_AIR * t)
