#!/usr/bin/env python3
"""Parameters over MAVLink (pymavlink): get, set, export, import.

    python gcs_scripts/params.py --connect udpin:127.0.0.1:14550 get WPNAV_SPEED RTL_ALT
    python gcs_scripts/params.py set WPNAV_SPEED 750          # prints the PARAM_VALUE answer

`get` and `set` print each answer alike: `WPNAV_SPEED = 750 (REAL32, index 211/433)` (the
MAV_PARAM_TYPE by name).
    python gcs_scripts/params.py export saved.parm            # MAVProxy format (default)
    python gcs_scripts/params.py export saved.params --format qgc
    python gcs_scripts/params.py import saved.params          # either format, detected

`set` reports the vehicle's PARAM_VALUE and any STATUSTEXT explaining a rejection; it exits 1
when the value was rejected (or the name is unknown). `export` downloads everything with
PARAM_REQUEST_LIST and re-requests missing indices 10 at a time after a short silence, as
MAVProxy does. `import` sets each parameter in the file and lists the ones that failed.
Exit status: 0 success, 1 something rejected or missing, 2 no vehicle / bad arguments.
"""
from __future__ import annotations

import sys
import time

from autopilot.params import files
from gcs_scripts import HelpFormatter, script_parser
from gcs_scripts.client import M, NoHeartbeat, Vehicle, param_name


def type_name(ptype: int) -> str:
    """MAV_PARAM_TYPE number -> its name without the prefix (9 -> 'REAL32')."""
    e = M.enums["MAV_PARAM_TYPE"].get(ptype)
    return e.name.removeprefix("MAV_PARAM_TYPE_") if e is not None else f"type {ptype}"


def describe(name: str, m) -> str:
    """One PARAM_VALUE as get and set print it: NAME = VALUE (TYPE, index I/N)."""
    return (f"{name} = {m.param_value:g} ({type_name(m.param_type)}, index {m.param_index}"
            f"/{m.param_count})")


def cmd_get(pc: Vehicle, a) -> int:
    code = 0
    for name in a.names:
        m = pc.get_param(name)
        if m is None:
            print(f"{name}: unknown or no answer", file=sys.stderr)
            code = 1
            continue
        print(describe(name, m))
    return code


def cmd_set(pc: Vehicle, a) -> int:
    r = pc.param_set(a.name, a.value)
    ok, pv, reasons = r.accepted, r.value, r.reasons
    if pv is not None:
        print(describe(a.name, pv))
    for r in reasons:
        print(f"STATUSTEXT: {r}")
    if not ok:
        print(f"{a.name}: rejected", file=sys.stderr)
        return 1
    return 0


def cmd_export(pc: Vehicle, a) -> int:
    t0 = time.monotonic()
    got, count = pc.fetch_all_params(a.timeout)
    dt = time.monotonic() - t0
    if count is None:
        print("no parameters received", file=sys.stderr)
        return 1
    items = [(param_name(m.param_id), m.param_value, m.param_type) for m in got.values()]
    text = files.export(items, a.format, **({"sysid": pc.sysid} if a.format == "qgc" else {}))
    with open(a.file, "w") as f:
        f.write(text)
    print(f"Received {len(got)}/{count} parameters in {dt:.2f} s, wrote {a.file} ({a.format})")
    return 0 if len(got) == count else 1


def cmd_import(pc: Vehicle, a) -> int:
    pf = files.read_file(a.file)
    for e in pf.errors:
        print(f"{a.file}: {e}", file=sys.stderr)
    failed = []
    for name, value in pf.values.items():
        r = pc.param_set(name, value)
        ok, pv, reasons = r.accepted, r.value, r.reasons
        if not ok:
            failed.append(name)
            why = "; ".join(reasons) or (f"vehicle kept {pv.param_value:g}" if pv else "no answer")
            print(f"{name}: FAILED ({why})", file=sys.stderr)
    print(f"Set {len(pf.values) - len(failed)}/{len(pf.values)} parameters from {a.file}"
          f" ({pf.format} format, {len(pf.errors)} unreadable lines)")
    return 0 if not failed and not pf.errors else 1


def main(argv=None) -> int:
    ap = script_parser(__doc__)
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--timeout", type=float, default=10.0, help="wall-clock timeout, s")
    sub = ap.add_subparsers(dest="cmd", required=True, metavar="get|set|export|import",
                            help="what to do (`params.py CMD --help` for its arguments)")
    fmt = HelpFormatter
    g = sub.add_parser("get", help="read one or more parameters", formatter_class=fmt)
    g.add_argument("names", nargs="+", metavar="NAME", help="parameter name(s)")
    s = sub.add_parser("set", help="set a parameter, print the vehicle's answer",
                       formatter_class=fmt)
    s.add_argument("name", help="parameter name")
    s.add_argument("value", type=float, help="new value (the vehicle casts it to its type)")
    e = sub.add_parser("export", help="download all parameters to a file", formatter_class=fmt)
    e.add_argument("file", help="output file")
    e.add_argument("--format", choices=("mavproxy", "qgc"), default="mavproxy",
                   help="MAVProxy .parm or QGroundControl .params")
    i = sub.add_parser("import", help="set every parameter of a file (either format)",
                       formatter_class=fmt)
    i.add_argument("file", help="a .parm or .params file")
    a = ap.parse_args(argv)
    try:
        pc = Vehicle(a.connect)
        pc.connect(timeout=a.timeout, announce=True)
    except (NoHeartbeat, OSError) as exc:
        print(f"params: {exc}", file=sys.stderr)
        return 2
    return {"get": cmd_get, "set": cmd_set, "export": cmd_export, "import": cmd_import}[a.cmd](pc, a)


if __name__ == "__main__":
    sys.exit(main())
