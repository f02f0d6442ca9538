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


def registrar(table: dict, what: str, entry: Callable[[str, Any], Any] | None = None):
    """A decorator factory for a table of kinds: `@deco(kind)` enters the decorated object
    (or `entry(kind, obj)`) in `table` under `kind`, and refuses a kind registered twice.
    The airframe's component kinds, simbridge's physics and the renderer's looks use it."""
    def deco(kind: str):
        def register(obj):
            if kind in table:
                raise ValueError(f"{what} {kind!r} registered twice")
            table[kind] = obj if entry is None else entry(kind, obj)
            return obj
        return register
    return deco


def kind_class(kind: str, cls):
    """`registrar` entry for classes: the class itself, told its kind (`cls.kind`)."""
    cls.kind = kind
    return cls


component = registrar(KINDS, "component kind", ComponentKind)
component.__doc__ = "Register `parse(sec, parsed) -> value` for the YAML section `section`."
