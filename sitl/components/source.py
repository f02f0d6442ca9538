"""Reading airframe YAML with the file and line of every key, and typed access that rejects
unknown keys (every parser in sitl/components uses `Section`).

`load_yaml(path)` composes the file with a loader that records, for each mapping, the line of
each key (`YMap.key_line`); `Section` hands a parser the values with checks (numbers, finite
3-vectors, ranges) and `done()` raises for every key the parser did not read, naming the file,
the line and the key. Errors are `AirframeError` ("FILE:LINE: PATH.KEY: what is wrong").
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterator

import yaml


class AirframeError(ValueError):
    """The airframe file is missing, malformed or physically inconsistent."""


class YMap(dict):
    """A YAML mapping that knows where it and each of its keys came from."""
    file: str = "?"
    line: int = 0

    def __init__(self, *a, **k):
        super().__init__(*a, **k)
        self.key_line: dict[Any, int] = {}


class YSeq(list):
    file: str = "?"
    line: int = 0


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):
    """libyaml's parser where PyYAML has it (10x faster than the pure-Python one: start-up),
    with the same safe constructors and marks."""


def _construct_map(loader: _Loader, node: yaml.MappingNode) -> YMap:
    loader.flatten_mapping(node)                       # YAML merge keys (<<: *anchor)
    m = YMap()
    m.file, m.line = loader.source_file, node.start_mark.line + 1
    for k_node, v_node in node.value:
        k = loader.construct_object(k_node, deep=True)
        line = k_node.start_mark.line + 1
        if k in m:
            raise AirframeError(f"{m.file}:{line}: duplicate key {k!r}")
        m[k] = loader.construct_object(v_node, deep=True)
        m.key_line[k] = line
    return m


def _construct_seq(loader: _Loader, node: yaml.SequenceNode) -> YSeq:
    s = YSeq(loader.construct_object(v, deep=True) for v in node.value)
    s.file, s.line = loader.source_file, node.start_mark.line + 1
    return s


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_map)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_seq)


def load_yaml(path: Path | str) -> YMap:
    """The top-level mapping of a YAML file, with line marks."""
    path = str(path)
    try:
        with open(path) as f:
            loader = _Loader(f)
            loader.source_file = path
            try:
                data = loader.get_single_data()
            finally:
                loader.dispose()
    except yaml.YAMLError as exc:
        raise AirframeError(f"{path}: {exc}") from exc
    if not isinstance(data, YMap):
        raise AirframeError(f"{path}: not a mapping")
    return data


def deep_merge(base: YMap, over: YMap) -> YMap:
    """`over` on top of `base` (mappings merge key by key, anything else is replaced); each key
    keeps the file and line it came from."""
    out = YMap(base)
    out.file, out.line = over.file, over.line
    out.key_line = dict(base.key_line)
    for k, v in over.items():
        out[k] = deep_merge(out[k], v) if isinstance(v, YMap) and isinstance(out.get(k), YMap) \
            else v
        out.key_line[k] = over.key_line.get(k, over.line)
    return out


_MISSING = object()


class Section:
    """Typed, checked access to one YAML mapping at `path` (e.g. "hinges.m1.axes.beta").
    Call `done()` when the parser has read what it knows: any other key is an error."""

    def __init__(self, data: Any, path: str, file: str = "?", line: int = 0):
        if data is None:
            data = YMap()
        if not isinstance(data, dict):
            raise AirframeError(f"{getattr(data, 'file', file)}:{getattr(data, 'line', line)}: "
                                f"{path}: expected a mapping, got {data!r}")
        self.d = data
        self.path = path
        self.file = getattr(data, "file", file)
        self.line = getattr(data, "line", line) or line
        self._used: set = set()
        self._asked: list = []          # every key a parser looked for (the known keys)

    # -- where -----------------------------------------------------------------------------
    def line_of(self, key: Any) -> int:
        return getattr(self.d, "key_line", {}).get(key, self.line)

    def error(self, key: Any | None, msg: str) -> AirframeError:
        where = self.path if key is None else (f"{self.path}.{key}" if self.path else str(key))
        line = self.line if key is None else self.line_of(key)
        return AirframeError(f"{self.file}:{line}: {where}: {msg}")

    # -- access ----------------------------------------------------------------------------
    def has(self, key: str) -> bool:
        return key in self.d

    def keys(self) -> list:
        return list(self.d.keys())

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        if key not in self._asked:
            self._asked.append(key)
        if key not in self.d:
            if default is _MISSING:
                raise self.error(None, f"missing '{key}'")
            return default
        self._used.add(key)
        return self.d[key]

    def num(self, key: str, default: Any = _MISSING, *, positive: bool = False,
            nonneg: bool = False) -> float:
        v = self.raw(key, default)
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise self.error(key, f"expected a number, got {v!r}") from None
        if not math.isfinite(x):
            raise self.error(key, f"must be finite, got {v!r}")
        if positive and not x > 0:
            raise self.error(key, f"must be > 0, got {x}")
        if nonneg and x < 0:
            raise self.error(key, f"must be >= 0, got {x}")
        return x

    def integer(self, key: str, default: Any = _MISSING, lo: int | None = None,
                hi: int | None = None) -> int:
        v = self.raw(key, default)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.error(key, f"expected an integer, got {v!r}")
        if (lo is not None and v < lo) or (hi is not None and v > hi):
            raise self.error(key, f"must be in [{lo}, {hi}], got {v}")
        return v

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise self.error(key, f"expected true or false, got {v!r}")
        return v

    def text(self, key: str, default: Any = _MISSING, choices=None) -> str:
        v = self.raw(key, default)
        if not isinstance(v, str):
            raise self.error(key, f"expected a string, got {v!r}")
        if choices is not None and v not in choices:
            raise self.error(key, f"{v!r} is not one of {sorted(choices)}")
        return v

    def vec(self, key: str, n: int = 3, default: Any = _MISSING) -> tuple[float, ...]:
        v = self.raw(key, default)
        try:
            out = tuple(float(x) for x in v)
        except (TypeError, ValueError):
            raise self.error(key, f"expected {n} numbers, got {v!r}") from None
        if len(out) != n or not all(math.isfinite(x) for x in out):
            raise self.error(key, f"expected {n} finite numbers, got {v!r}")
        return out

    def unit3(self, key: str, default: Any = _MISSING) -> tuple[float, float, float]:
        """A direction: 3 numbers, normalised (zero is an error)."""
        v = self.vec(key, 3, default)
        n = math.sqrt(sum(x * x for x in v))
        if n < 1e-9:
            raise self.error(key, "is zero")
        return tuple(x / n for x in v)  # type: ignore[return-value]

    def section(self, key: str) -> "Section":
        """The sub-mapping `key` (an empty one if absent)."""
        v = self.raw(key, None)
        return Section(v, f"{self.path}.{key}" if self.path else key, self.file,
                       self.line_of(key))

    def items(self) -> Iterator[tuple[str, "Section"]]:
        """(key, Section) of every entry of a mapping of mappings (each entry is read)."""
        for k in list(self.d.keys()):
            yield k, self.section(k)

    def seq(self, key: str) -> list:
        v = self.raw(key, None)
        if v is None:
            return []
        if not isinstance(v, list):
            raise self.error(key, f"expected a list, got {v!r}")
        return v

    def done(self) -> None:
        """Every key must have been read: the first unknown one is an error."""
        for k in self.d:
            if k not in self._used:
                known = ", ".join(map(str, self._asked))
                raise self.error(k, f"unknown key (known here: {known})" if known
                                 else "unknown key")
