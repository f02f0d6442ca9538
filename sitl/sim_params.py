"""The run-time simulation parameters (SIM_*, ArduPilot's names) shared by both processes.

Their one definition is sitl/params/schema/sim_physics.yaml (in the parameter schema): the
autopilot's parameter store holds and persists them like any parameter, and forwards the names of
that file to simbridge in a control datagram `{"sim_params": {NAME: value, ...}}`; simbridge checks
them against the same file (simbridge/sim_params.py applies them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import yaml

from sitl.paths import SCHEMA_DIR

SCHEMA_FILE = SCHEMA_DIR / "sim_physics.yaml"


class SimParamError(ValueError):
    pass


@dataclass(frozen=True, slots=True)
class SimParamSpec:
    name: str
    is_int: bool
    default: float
    min: float
    max: float


@lru_cache(maxsize=1)
def specs() -> dict[str, SimParamSpec]:
    with open(SCHEMA_FILE) as f:
        raw = yaml.safe_load(f) or {}
    return {n: SimParamSpec(n, m.get("type", "float") != "float", float(m["default"]),
                            float(m["min"]), float(m["max"])) for n, m in raw.items()}


def names() -> frozenset[str]:
    return frozenset(specs())


def defaults() -> dict[str, float]:
    return {n: s.default for n, s in specs().items()}


def validate(updates) -> dict[str, float]:
    """{name: value} checked as a whole (known name, finite number in range, integral for int
    types); SimParamError naming the first bad entry."""
    if not isinstance(updates, dict):
        raise SimParamError(f"sim_params must be an object, got {type(updates).__name__}")
    sp = specs()
    out = {}
    for name, v in updates.items():
        s = sp.get(name)
        if s is None:
            raise SimParamError(f"unknown simulation parameter {name!r}")
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or not s.min <= v <= s.max:
            raise SimParamError(f"{name}: expected a number in [{s.min:g}, {s.max:g}], got {v!r}")
        if s.is_int and v != int(v):
            raise SimParamError(f"{name}: expected an integer, got {v!r}")
        out[name] = float(v)
    return out
