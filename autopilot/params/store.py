"""The parameter store: schema metadata, airframe overrides, validated writes, atomic storage.

One schema (sitl/params/schema/*.yaml) lists every parameter with name, type, default, range, unit
and description. Values are validated on every write (finite, in range, integral for integer
types); a rejected write leaves the stored value unchanged and says why. Values persist in
`<state_dir>/params.parm` (MAVProxy's `NAME VALUE` format), written atomically.
"""
from __future__ import annotations

import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml

from sitl.paths import SCHEMA_DIR

# MAV_PARAM_TYPE values
PARAM_TYPES = {"int8": 2, "int16": 4, "int32": 6, "float": 9}
_INT_LIMITS = {"int8": (-128, 127), "int16": (-32768, 32767), "int32": (-2**31, 2**31 - 1)}


FLOAT32_MIN_NORMAL = 1.1754943508222875e-38

# Values that describe the running process, not a setting: reset/reload leave them alone.
RUNTIME_PARAMS = ("SYSID_THISMAV",)


class ParamError(ValueError):
    pass


@dataclass(frozen=True, slots=True)
class ParamMeta:
    name: str
    type: str            # float | int8 | int16 | int32
    default: float
    min: float
    max: float
    unit: str
    description: str

    @property
    def mav_type(self) -> int:
        return PARAM_TYPES[self.type]

    @property
    def is_int(self) -> bool:
        return self.type != "float"


_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)     # libyaml: start-up


def load_schema(schema_dir: Path = SCHEMA_DIR) -> dict[str, ParamMeta]:
    """Read every schema file; ParamError on a duplicate, a bad entry or an out-of-range default."""
    metas: dict[str, ParamMeta] = {}
    for path in sorted(Path(schema_dir).glob("*.yaml")):
        with open(path) as f:
            raw = yaml.load(f, Loader=_YAML_LOADER) or {}
        for name, m in raw.items():
            if name in metas:
                raise ParamError(f"{path.name}: duplicate parameter {name}")
            if len(name) > 16 or not name.isascii():
                raise ParamError(f"{path.name}: bad parameter name {name!r} (<= 16 ASCII)")
            t = m.get("type", "float")
            if t not in PARAM_TYPES:
                raise ParamError(f"{name}: unknown type {t}")
            lo, hi = float(m["min"]), float(m["max"])
            if t != "float":
                ilo, ihi = _INT_LIMITS[t]
                if lo < ilo or hi > ihi:
                    raise ParamError(f"{name}: range [{lo}, {hi}] exceeds {t}")
            meta = ParamMeta(name=name, type=t, default=float(m["default"]), min=lo, max=hi,
                             unit=str(m.get("unit", "")), description=str(m.get("description", "")))
            if not lo <= meta.default <= hi:
                raise ParamError(f"{name}: default {meta.default} outside [{lo}, {hi}]")
            metas[name] = meta
    return metas


class ParamStore:
    """Validated parameter values with a stable index order (sorted by name, as ArduPilot)."""

    def __init__(self, metas: dict[str, ParamMeta], overrides: dict[str, float] | None = None,
                 storage_path: Path | None = None):
        self._meta = metas
        self._names = sorted(metas)
        self._index = {n: i for i, n in enumerate(self._names)}
        self._defaults: dict[str, float] = {n: m.default for n, m in metas.items()}
        for name, v in (overrides or {}).items():
            ok, why = self._check(name, v)
            if not ok:
                raise ParamError(f"airframe override {name}: {why}")
            self._defaults[name] = self._coerce(name, float(v))
        self._values = dict(self._defaults)
        self._storage = Path(storage_path) if storage_path else None
        self._listeners: list[Callable[[str, float], None]] = []
        self.load_warnings: list[str] = []
        if self._storage:
            remove_stale_temps(self._storage)
        if self._storage and self._storage.exists():
            self._load_file(self._storage)

    # -- read --------------------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, name: str) -> bool:
        return name in self._meta

    def names(self) -> list[str]:
        return list(self._names)

    def index_of(self, name: str) -> int:
        return self._index[name]

    def name_at(self, index: int) -> str | None:
        return self._names[index] if 0 <= index < len(self._names) else None

    def meta(self, name: str) -> ParamMeta:
        return self._meta[name]

    def get(self, name: str) -> float:
        return self._values[name]

    def __getitem__(self, name: str) -> float:
        return self._values[name]

    def default(self, name: str) -> float:
        return self._defaults[name]

    @property
    def storage_path(self) -> Path | None:
        return self._storage

    # -- write -------------------------------------------------------------------------------
    def _check(self, name: str, value) -> tuple[bool, str]:
        if name not in self._meta:
            return False, f"unknown parameter {name}"
        try:
            v = float(value)
        except (TypeError, ValueError):
            return False, f"{name}: not a number"
        m = self._meta[name]
        if not math.isfinite(v):
            return False, f"{name}: value must be finite, got {v}"
        if 0.0 < abs(v) < FLOAT32_MIN_NORMAL:
            # no ground station means 1e-45: it is an integer sent bytewise (PX4 encoding), which
            # the C cast would silently store as 0 (e.g. FENCE_ENABLE 1 -> 0)
            return False, f"{name}: {v:g} is a subnormal float (a bytewise-encoded integer?)"
        if m.is_int and abs(v - round(v)) > 1e-6:
            return False, f"{name}: {m.type} parameter needs an integer, got {v:g}"
        if not (m.min - 1e-9 * max(1.0, abs(m.min)) <= v <= m.max + 1e-9 * max(1.0, abs(m.max))):
            return False, f"{name}: {v:g} out of range [{m.min:g}, {m.max:g}] {m.unit}".rstrip()
        return True, ""

    def _coerce(self, name: str, v: float) -> float:
        m = self._meta[name]
        if m.is_int:
            return float(int(round(v)))
        return min(m.max, max(m.min, v))

    def set(self, name: str, value, persist: bool = True) -> tuple[bool, str]:
        """Validate and store. Returns (ok, reason); on failure nothing changes. If saving fails
        (OSError) the old value is put back and the error raised: memory never differs from
        the file because of a failed write."""
        ok, why = self._check(name, value)
        if not ok:
            return False, why
        v = self._coerce(name, float(value))
        old = self._values[name]
        changed = v != old
        self._values[name] = v
        if changed:
            if persist:
                try:
                    self.save()
                except BaseException:         # not stored: not changed either (old value back)
                    self._values[name] = old
                    raise
            for cb in self._listeners:
                cb(name, v)
        return True, ""

    def on_change(self, cb: Callable[[str, float], None]) -> None:
        self._listeners.append(cb)

    def reset_to_defaults(self, keep: tuple[str, ...] = RUNTIME_PARAMS) -> None:
        """Every value back to its (airframe) default, except `keep`; then save (may raise OSError)."""
        for n in self._names:
            if n not in keep:
                self.set(n, self._defaults[n], persist=False)
        self.save()

    def reload(self, keep: tuple[str, ...] = RUNTIME_PARAMS) -> list[str]:
        """Values = defaults + the storage file again (MAV_CMD_PREFLIGHT_STORAGE read).

        Listeners hear about every value that changes; `keep` names stay as they are. Returns the
        file's warnings (bad lines are skipped, as at start-up). OSError if the file is unreadable."""
        target = dict(self._defaults)
        warnings: list[str] = []
        if self._storage is not None and self._storage.exists():
            text = self._storage.read_text()
            for name, value, why in self._parse_lines(text, self._storage.name):
                if why:
                    warnings.append(why)
                else:
                    target[name] = self._coerce(name, float(value))
        for n in self._names:
            if n not in keep and target[n] != self._values[n]:
                self.set(n, target[n], persist=False)
        return warnings

    # -- storage -----------------------------------------------------------------------------
    def _parse_lines(self, text: str, label: str):
        """(name, value, "") for each valid NAME VALUE line, (None, None, warning) for bad ones."""
        for ln, line in enumerate(text.splitlines(), 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            parts = line.replace(",", " ").split()
            if len(parts) < 2:
                yield None, None, f"{label}:{ln}: malformed line"
                continue
            ok, why = self._check(parts[0], parts[1])
            if not ok:
                yield None, None, f"{label}:{ln}: {why}"
                continue
            yield parts[0], parts[1], ""

    def _load_file(self, path: Path) -> None:
        """Load NAME VALUE lines; bad lines are skipped with a warning (never fatal)."""
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            self.load_warnings.append(f"cannot read {path}: {exc}")
            return
        for name, value, why in self._parse_lines(text, path.name):
            if why:
                self.load_warnings.append(why)
            else:
                self.set(name, value, persist=False)

    def save(self) -> None:
        """Write only non-default values, atomically (temp file + fsync + rename)."""
        if self._storage is None:
            return
        lines = [f"{n} {self._fmt(n, self._values[n])}" for n in self._names
                 if self._values[n] != self._defaults[n]]
        atomic_write_text(self._storage, "\n".join(lines) + ("\n" if lines else ""))

    def _fmt(self, name: str, v: float) -> str:
        return str(int(v)) if self._meta[name].is_int else repr(float(v))


def remove_stale_temps(path: Path) -> int:
    """Delete the temp files a write of `path` killed mid-way left (`.<name>.XXXX` next to it);
    call at start-up, before anything writes. Returns how many went."""
    path = Path(path)
    n = 0
    try:
        for tmp in path.parent.glob(f".{path.name}.*"):
            try:
                tmp.unlink()
                n += 1
            except OSError:
                pass
    except OSError:
        pass
    return n


def atomic_write_text(path: Path, text: str) -> None:
    """Write `text` so a kill at any moment leaves either the old or the new file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
        dfd = os.open(path.parent, os.O_DIRECTORY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
