"""Parameter files in the formats MAVProxy and QGroundControl write (import never raises).

MAVProxy (`param save`, pymavlink mavparm.MAVParmDict.save), also Mission Planner's `.param`:

    ANGLE_MAX        3000
    WPNAV_SPEED      500.000000

one `NAME VALUE` per line, name padded to 16; `#` starts a comment (also after a value); readers
accept `NAME,VALUE` (Mission Planner), extra columns and `0x` hex values.

QGroundControl (`.params`, ParameterManager::writeParametersToStream):

    # Onboard parameters for Vehicle 1
    #
    # Stack: ArduPilot
    # Vehicle: Multi-Rotor
    # Version: ...
    # Git Revision: ...
    #
    # Vehicle-Id Component-Id Name Value Type
    1	1	ANGLE_MAX	3000	4
    1	1	WPNAV_SPEED	500.000000000000000000	9

tab-separated, Type = MAV_PARAM_TYPE (2 int8, 4 int16, 6 int32, 9 real32), floats printed as
the float32 value with 18 decimals, integers plain.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from pathlib import Path

MAV_INT_TYPES = frozenset(range(1, 9))          # UINT8 .. INT64
MAV_FLOAT_TYPES = frozenset((9, 10))            # REAL32, REAL64
MAV_REAL32 = 9
QGC_HEADER = "# Onboard parameters for Vehicle"
QGC_COLUMNS = "# Vehicle-Id Component-Id Name Value Type"


@dataclass
class ParamFile:
    values: dict[str, float] = field(default_factory=dict)
    types: dict[str, int] = field(default_factory=dict)      # MAV_PARAM_TYPE, QGC files only
    errors: list[str] = field(default_factory=list)           # "line N: why"
    format: str = "mavproxy"


def _f32(v: float) -> float:
    try:
        return struct.unpack("<f", struct.pack("<f", float(v)))[0]
    except (OverflowError, struct.error):
        return float(v)


def _name_ok(name: str) -> str:
    if not name or len(name) > 16:
        return f"bad parameter name {name[:40]!r} (1..16 characters)"
    if not name.isascii() or not all(c.isalnum() or c == "_" for c in name):
        return f"bad parameter name {name[:40]!r}"
    return ""


def _number(text: str) -> float:
    t = text.strip()
    if t.lower().startswith(("0x", "-0x")):
        return float(int(t, 16))
    v = float(t)
    if not math.isfinite(v):
        raise ValueError("not finite")
    return v


def detect_format(text: str) -> str:
    """'qgc' if the text looks like a QGroundControl .params file, else 'mavproxy'."""
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith(QGC_HEADER) or s.startswith("# Vehicle-Id"):
            return "qgc"
        if s.startswith("#"):
            continue
        cols = s.split("\t") if "\t" in s else s.split()
        if len(cols) == 5 and cols[0].isdigit() and cols[1].isdigit():
            return "qgc"
        return "mavproxy"
    return "mavproxy"


def parse(text, fmt: str | None = None) -> ParamFile:
    """name -> value with per-line errors; never raises (garbage gives errors, not exceptions)."""
    try:
        if isinstance(text, (bytes, bytearray)):
            text = bytes(text).decode("utf-8", errors="replace")
        text = str(text).replace("\r\n", "\n").replace("\r", "\n").lstrip("\ufeff")
        fmt = fmt or detect_format(text)
        return _parse_qgc(text) if fmt == "qgc" else _parse_mavproxy(text)
    except Exception as exc:                    # belt and braces: never raise on input
        return ParamFile(errors=[f"unreadable: {type(exc).__name__}: {exc}"])


def _parse_mavproxy(text: str) -> ParamFile:
    out = ParamFile(format="mavproxy")
    for ln, line in enumerate(text.split("\n"), 1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        cols = s.replace(",", " ").split()
        if len(cols) < 2:
            out.errors.append(f"line {ln}: expected NAME VALUE, got {s[:40]!r}")
            continue
        why = _name_ok(cols[0])
        if why:
            out.errors.append(f"line {ln}: {why}")
            continue
        try:
            out.values[cols[0]] = _number(cols[1])
        except (ValueError, OverflowError):
            out.errors.append(f"line {ln}: {cols[0]}: bad value {cols[1][:40]!r}")
    return out


def _parse_qgc(text: str) -> ParamFile:
    out = ParamFile(format="qgc")
    comp_seen: set[int] = set()
    for ln, line in enumerate(text.split("\n"), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        cols = s.split("\t") if "\t" in s else s.split()
        cols = [c.strip() for c in cols]
        if len(cols) != 5:
            out.errors.append(f"line {ln}: expected 5 tab-separated columns, got {len(cols)}")
            continue
        sysid, compid, name, value, ptype = cols
        try:
            comp = int(compid)
            int(sysid)
            mav_type = int(ptype)
        except ValueError:
            out.errors.append(f"line {ln}: bad vehicle/component id or type")
            continue
        why = _name_ok(name)
        if why:
            out.errors.append(f"line {ln}: {why}")
            continue
        if mav_type not in MAV_INT_TYPES and mav_type not in MAV_FLOAT_TYPES:
            out.errors.append(f"line {ln}: {name}: unknown MAV_PARAM_TYPE {mav_type}")
            continue
        try:
            v = _number(value)
        except (ValueError, OverflowError):
            out.errors.append(f"line {ln}: {name}: bad value {value[:40]!r}")
            continue
        if mav_type in MAV_INT_TYPES and v != int(v):
            out.errors.append(f"line {ln}: {name}: integer type {mav_type} but value {value}")
            continue
        if comp != 1:
            if comp not in comp_seen:
                out.errors.append(f"line {ln}: component {comp} skipped (only the autopilot, 1)")
                comp_seen.add(comp)
            continue
        out.values[name] = v
        out.types[name] = mav_type
    return out


def read_file(path) -> ParamFile:
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        return ParamFile(errors=[f"cannot read {path}: {exc}"])
    return parse(data)


# -- export --------------------------------------------------------------------------------------
def store_items(store) -> list[tuple[str, float, int]]:
    """(name, value, MAV_PARAM_TYPE) for every parameter of a ParamStore, in index order."""
    return [(n, store.get(n), store.meta(n).mav_type) for n in store.names()]


def _fmt_mavproxy_float(v: float) -> str:
    text = "%f" % v
    if _f32(float(text)) == _f32(v):
        return text
    return "%.9g" % v                          # tiny values %f would round to 0.000000


def export_mavproxy(items) -> str:
    """MAVProxy's `param save` format: "%-16.16s %f" for floats, the integer for int types."""
    lines = []
    for name, value, mav_type in sorted(items, key=lambda t: t[0]):
        if int(mav_type) in MAV_INT_TYPES:
            lines.append("%-16.16s %d" % (name, int(round(value))))
        else:
            lines.append("%-16.16s %s" % (name, _fmt_mavproxy_float(float(value))))
    return "\n".join(lines) + ("\n" if lines else "")


def export_qgc(items, sysid: int = 1, compid: int = 1, stack: str = "ArduPilot",
               vehicle: str = "Multi-Rotor", version: str = "", git: str = "") -> str:
    """QGroundControl's .params format (header, then sysid, compid, name, value, type)."""
    lines = [f"{QGC_HEADER} {sysid}", "#", f"# Stack: {stack}", f"# Vehicle: {vehicle}",
             f"# Version: {version}", f"# Git Revision: {git}", "#", QGC_COLUMNS]
    for name, value, mav_type in sorted(items, key=lambda t: t[0]):
        t = int(mav_type)
        if t in MAV_INT_TYPES:
            text = str(int(round(value)))
        else:
            text = "%.18f" % _f32(float(value))
        lines.append(f"{sysid}\t{compid}\t{name}\t{text}\t{t}")
    return "\n".join(lines) + "\n"


def export(items, fmt: str = "mavproxy", **kw) -> str:
    if fmt == "qgc":
        return export_qgc(items, **kw)
    if fmt == "mavproxy":
        return export_mavproxy(items)
    raise ValueError(f"unknown format {fmt!r} (mavproxy or qgc)")


def apply(store, pf: ParamFile, persist: bool = True) -> tuple[int, list[str]]:
    """Set every value of `pf` in a ParamStore (validated); (changed_or_equal, errors)."""
    ok_count, errors = 0, []
    for name, value in pf.values.items():
        ok, why = store.set(name, value, persist=False)
        if ok:
            ok_count += 1
        else:
            errors.append(why)
    if persist:
        store.save()
    return ok_count, errors
