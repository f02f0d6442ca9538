"""Allocator contract: a body wrench in, named actuator commands and a status value out."""
from __future__ import annotations

from typing import Protocol, runtime_checkable

from autopilot.types import (ActuatorCommand, ActuatorFeedback, AllocatorStatus, FlightPhase,
                             MotorState, Wrench)


@runtime_checkable
class Allocator(Protocol):
    param_prefixes: tuple[str, ...]          # parameters whose change calls configure()
    rotor_max_speed: tuple[float, ...]       # per rotor index (rad/s): the monitor's scale

    def configure(self, params) -> None:
        """Read this stage's parameters from a parameter store."""

    def allocate(self, wrench: Wrench, phase: FlightPhase, fb: ActuatorFeedback,
                 motors: MotorState) -> tuple[ActuatorCommand, AllocatorStatus]:
        """Turn the wrench into rotor speeds / servo angles (and their PWM channels) for this
        phase, given the measured actuator state and failures; MotorState OFF / SPIN_ARM give
        the idle outputs. The status (saturation, achieved axes, thrust, failed rotors) is the
        next step's input to the controller and the commander."""

    def idle(self, time_s: float, armed: bool) -> tuple[ActuatorCommand, AllocatorStatus]:
        """Motors stopped (disarmed) or at spin-arm idle (armed, on the ground)."""
