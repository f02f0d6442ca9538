"""Flight-phase stage: which effectiveness the allocation uses (multicopters: always HOVER;
the VTOL work adds a scheduler with TRANSITION / FORWARD here)."""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from autopilot.types import Estimate, FlightPhase, Setpoint


@runtime_checkable
class FlightPhaseStage(Protocol):
    param_prefixes: tuple[str, ...]

    def configure(self, params) -> None: ...

    def update(self, est: Estimate, sp: Setpoint) -> FlightPhase: ...


class HoverOnly:
    """Multicopters: the phase is HOVER at all times."""
    param_prefixes: tuple[str, ...] = ()

    def configure(self, params) -> None:
        pass

    def update(self, est: Estimate, sp: Setpoint) -> FlightPhase:
        return FlightPhase.HOVER


PHASES = {"hover": HoverOnly}
