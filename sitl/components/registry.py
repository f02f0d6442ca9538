"""The open table of airframe component kinds.

A kind is one YAML section of the airframe file, parsed by the module that owns it:

    @component("hinges")
    def parse_hinges(sec: Section, parsed: dict) -> tuple[Hinge, ...]: ...

`parsed` holds the kinds parsed before this one (kinds are parsed in registration order; a kind
that refers to another, as rotors name their hinge `mount`, is registered after it). A YAML
section that is not a registered kind (nor an airframe scalar key) is an error. A new kind of
part (arm links, lifting surfaces) is one new module with one `@component` function, imported
in sitl/components/__init__.py; its parsed value is `Airframe.component(kind)`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from sitl.components.source import Section


@dataclass(frozen=True)
class ComponentKind:
    section: str
    parse: Callable[[Section, dict[str, Any]], Any]


KINDS: dict[str, ComponentKind] = {}
MAX_CHANNEL = 31          # servo packets carry at most 32 channels (0-based)


def component(section: str):
    """Register `parse(sec, parsed) -> value` for the YAML section `section`."""
    def register(fn):
        if section in KINDS:
            raise ValueError(f"component kind {section!r} registered twice")
        KINDS[section] = ComponentKind(section, fn)
        return fn
    return register
