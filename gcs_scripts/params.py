#!/usr/bin/env python3
"""Parameters over MAVLink (pymavlink): get, set, export, import.

    python gcs_scripts/params.py --connect udpin:127.0.0.1:14550 get WPNAV_SPEED
    python gcs_scripts/params.py set WPNAV_SPEED 750          # prints the PARAM_VALUE answer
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

import argparse
import os
import struct
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

from autopilot.params import files  # noqa: E402

M = mavutil.mavlink


def _name(pid) -> str:
    if isinstance(pid, bytes):
        pid = pid.decode("ascii", errors="replace")
    return str(pid).split("\0", 1)[0]


def _f32(v: float) -> float:
    return struct.unpack("<f", struct.pack("<f", float(v)))[0]


class ParamClient:
    def __init__(self, url: str, timeout: float = 10.0, source_system: int = 254):
        self.m = mavutil.mavlink_connection(url, source_system=source_system,
                                            source_component=190)
        self.timeout = timeout
        self.texts: list[str] = []
        deadline = time.monotonic() + timeout
        hb = None
        while hb is None and time.monotonic() < deadline:
            self.m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = self.m.wait_heartbeat(timeout=0.5)
        if hb is None:
            raise TimeoutError(f"no heartbeat on {url} within {timeout:g} s")
        self.sysid = self.m.target_system
        self.compid = 1

    def _recv(self, types, timeout):
        m = self.m.recv_match(type=list(types) + ["STATUSTEXT"], blocking=True, timeout=timeout)
        if m is not None and m.get_type() == "STATUSTEXT":
            self.texts.append(_name(m.text))
            return m
        return m

    # -- single parameters -----------------------------------------------------------------------
    def get(self, name: str, retries: int = 3):
        """PARAM_VALUE for `name` or None (unknown / no answer)."""
        for _ in range(retries):
            self.m.mav.param_request_read_send(self.sysid, self.compid, name.encode(), -1)
            deadline = time.monotonic() + 1.0
            while time.monotonic() < deadline:
                m = self._recv(("PARAM_VALUE", "PARAM_ERROR"), deadline - time.monotonic())
                if m is None:
                    break
                t = m.get_type()
                if t == "PARAM_VALUE" and _name(m.param_id) == name:
                    return m
                if t == "PARAM_ERROR" and _name(m.param_id) == name:
                    return None
        return None

    def set(self, name: str, value: float, ptype: int = M.MAV_PARAM_TYPE_REAL32,
            retries: int = 3):
        """(accepted, PARAM_VALUE or None, reasons). Accepted: the answer carries our value."""
        self.texts.clear()
        for _ in range(retries):
            self.m.mav.param_set_send(self.sysid, self.compid, name.encode(), float(value), ptype)
            deadline = time.monotonic() + 1.0
            answer = None
            while time.monotonic() < deadline:
                m = self._recv(("PARAM_VALUE", "PARAM_ERROR"), deadline - time.monotonic())
                if m is None:
                    break
                t = m.get_type()
                if t == "PARAM_ERROR" and _name(m.param_id) == name:
                    self._drain(0.2)
                    return False, None, self._reasons(name) or [f"{name}: no such parameter"]
                if t == "PARAM_VALUE" and _name(m.param_id) == name:
                    answer = m
                    break
            if answer is not None:
                ok = _f32(answer.param_value) == _f32(value)
                if not ok:
                    self._drain(0.2)                  # a rejection's STATUSTEXT follows at once
                return ok, answer, self._reasons(name)
        return False, None, ["no PARAM_VALUE answer"]

    def _drain(self, dt: float) -> None:
        deadline = time.monotonic() + dt
        while time.monotonic() < deadline:
            if self._recv(("STATUSTEXT",), deadline - time.monotonic()) is None:
                break

    def _reasons(self, name: str) -> list[str]:
        return [t for t in self.texts if name in t]

    # -- everything --------------------------------------------------------------------------
    def fetch_all(self, timeout: float | None = None, silence: float = 0.3, chunk: int = 10):
        """{index: PARAM_VALUE} for every index 0..count-1, and count (None if none arrived)."""
        timeout = self.timeout if timeout is None else timeout
        got: dict[int, object] = {}
        count = None
        self.m.mav.param_request_list_send(self.sysid, self.compid)
        t_list = last_rx = time.monotonic()
        deadline = t_list + timeout
        while time.monotonic() < deadline:
            m = self.m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.02)
            now = time.monotonic()
            if m is not None:
                if m.get_srcSystem() != self.sysid or m.get_srcComponent() != self.compid:
                    continue
                last_rx = now
                if m.param_index < m.param_count:
                    count = m.param_count
                    got[m.param_index] = m
                    if len(got) >= count:
                        break
                continue
            if count is None:
                if now - t_list > 1.0:                    # the list request itself was lost
                    self.m.mav.param_request_list_send(self.sysid, self.compid)
                    t_list = now
            elif now - last_rx > silence:
                missing = [i for i in range(count) if i not in got][:chunk]
                for i in missing:
                    self.m.mav.param_request_read_send(self.sysid, self.compid, b"", i)
                last_rx = now
        return got, count


def cmd_get(pc: ParamClient, a) -> int:
    m = pc.get(a.name)
    if m is None:
        print(f"{a.name}: unknown or no answer", file=sys.stderr)
        return 1
    print(f"{a.name} = {m.param_value:g} (type {m.param_type}, index {m.param_index}"
          f"/{m.param_count})")
    return 0


def cmd_set(pc: ParamClient, a) -> int:
    ok, pv, reasons = pc.set(a.name, a.value)
    if pv is not None:
        print(f"PARAM_VALUE {a.name} = {pv.param_value:g} (type {pv.param_type})")
    for r in reasons:
        print(f"STATUSTEXT: {r}")
    if not ok:
        print(f"{a.name}: rejected", file=sys.stderr)
        return 1
    return 0


def cmd_export(pc: ParamClient, a) -> int:
    t0 = time.monotonic()
    got, count = pc.fetch_all(a.timeout)
    dt = time.monotonic() - t0
    if count is None:
        print("no parameters received", file=sys.stderr)
        return 1
    items = [(_name(m.param_id), m.param_value, m.param_type) for m in got.values()]
    text = files.export(items, a.format, **({"sysid": pc.sysid} if a.format == "qgc" else {}))
    with open(a.file, "w") as f:
        f.write(text)
    print(f"Received {len(got)}/{count} parameters in {dt:.2f} s, wrote {a.file} ({a.format})")
    return 0 if len(got) == count else 1


def cmd_import(pc: ParamClient, a) -> int:
    pf = files.read_file(a.file)
    for e in pf.errors:
        print(f"{a.file}: {e}", file=sys.stderr)
    failed = []
    for name, value in pf.values.items():
        ok, pv, reasons = pc.set(name, value)
        if not ok:
            failed.append(name)
            why = "; ".join(reasons) or (f"vehicle kept {pv.param_value:g}" if pv else "no answer")
            print(f"{name}: FAILED ({why})", file=sys.stderr)
    print(f"Set {len(pf.values) - len(failed)}/{len(pf.values)} parameters from {a.file}"
          f" ({pf.format} format, {len(pf.errors)} unreadable lines)")
    return 0 if not failed and not pf.errors else 1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--connect", default="udpin:127.0.0.1:14550", help="pymavlink URL")
    ap.add_argument("--timeout", type=float, default=10.0, help="wall-clock timeout, s")
    sub = ap.add_subparsers(dest="cmd", required=True)
    g = sub.add_parser("get")
    g.add_argument("name")
    s = sub.add_parser("set")
    s.add_argument("name")
    s.add_argument("value", type=float)
    e = sub.add_parser("export")
    e.add_argument("file")
    e.add_argument("--format", choices=("mavproxy", "qgc"), default="mavproxy")
    i = sub.add_parser("import")
    i.add_argument("file")
    a = ap.parse_args(argv)
    try:
        pc = ParamClient(a.connect, a.timeout)
    except (TimeoutError, OSError) as exc:
        print(f"params: {exc}", file=sys.stderr)
        return 2
    return {"get": cmd_get, "set": cmd_set, "export": cmd_export, "import": cmd_import}[a.cmd](pc, a)


if __name__ == "__main__":
    sys.exit(main())
