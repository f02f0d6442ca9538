#!/usr/bin/env python3
"""Full parameter download speed against a real `sitl` at --speedup 1.

    python benchmarks/param_download.py [--port 14642] [--runs 5]

Starts `python -m sitl.launcher --speedup 1 --instance 42 --mavlink udpout:127.0.0.1:PORT`,
waits for its heartbeat, then measures (best and median of --runs):
  - PARAM_REQUEST_LIST: request to the last index, re-requesting missing indices by index after
    0.3 s of silence (as MAVProxy does), parameters per second;
  - MAVLink FTP @PARAM/param.pck: OpenFileRO + BurstReadFile until burst_complete, decoded.
Target: >= 2000 parameters/s (ArduCopter SITL here: 1354 params in 0.72 s).
"""
from __future__ import annotations

import argparse
import os
import signal
import statistics
import struct
import subprocess
import sys
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "gcs_scripts"))

from params import ParamClient  # noqa: E402

from autopilot.params import param_pck  # noqa: E402


def ftp_download(pc: ParamClient, session: int = 7, seq: int = 0, timeout: float = 5.0):
    m = pc.m

    def send(op, seq, size=0, offset=0, data=b""):
        hdr = struct.pack("<HBBBBBBI", seq, session, op, size or len(data), 0, 0, 0, offset)
        m.mav.file_transfer_protocol_send(0, pc.sysid, 1, list((hdr + data).ljust(251, b"\0")))

    def reply(req):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            r = m.recv_match(type="FILE_TRANSFER_PROTOCOL", blocking=True, timeout=0.5)
            if r is not None:
                raw = bytes(r.payload)
                if raw[5] == req:
                    return raw
        return None

    t0 = time.perf_counter()
    send(4, seq, data=b"@PARAM/param.pck\0")
    raw = reply(4)
    if raw is None or raw[3] != 128:
        return None, 0.0
    size = struct.unpack_from("<I", raw, 12)[0]
    send(15, seq + 1, size=239)
    chunks = {}
    while True:
        raw = reply(15)
        if raw is None or raw[3] != 128:
            break
        chunks[struct.unpack_from("<I", raw, 8)[0]] = raw[12:12 + raw[4]]
        if raw[6]:
            break
    dt = time.perf_counter() - t0
    send(1, seq + 2)
    reply(1)
    data = b"".join(chunks[k] for k in sorted(chunks))
    if len(data) != size:
        return None, dt
    return param_pck.decode(data), dt


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--port", type=int, default=14642)
    ap.add_argument("--runs", type=int, default=5)
    a = ap.parse_args()
    cmd = [sys.executable, "-m", "sitl.launcher", "--speedup", "1", "--instance", "42",
           "--mavlink", f"udpout:127.0.0.1:{a.port}"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        pc = ParamClient(f"udpin:127.0.0.1:{a.port}", timeout=30.0)
        list_rates, list_n, ftp_rates, ftp_n = [], 0, [], 0
        for run in range(a.runs):
            t0 = time.perf_counter()
            got, count = pc.fetch_all(timeout=10.0)
            dt = time.perf_counter() - t0
            if count is None or len(got) != count:
                print(f"list run {run}: incomplete {len(got)}/{count}")
                continue
            list_n = count
            list_rates.append((count / dt, dt))
            time.sleep(0.2)
            dec, dt = ftp_download(pc, seq=10 * run)
            if dec is None:
                print(f"ftp run {run}: failed")
                continue
            ftp_n = dec[1]
            ftp_rates.append((ftp_n / dt, dt))
            time.sleep(0.2)
        for label, rates, n in (("PARAM_REQUEST_LIST", list_rates, list_n),
                                ("FTP @PARAM/param.pck", ftp_rates, ftp_n)):
            if not rates:
                print(f"{label}: no complete download")
                continue
            best = max(rates)
            med = statistics.median(r for r, _ in rates)
            print(f"{label:22s} {n} parameters: best {best[0]:8.0f} params/s ({best[1] * 1e3:.1f} ms),"
                  f" median {med:8.0f} params/s over {len(rates)} runs")
        ok = list_rates and statistics.median(r for r, _ in list_rates) >= 2000
        print("target >= 2000 params/s (PARAM_REQUEST_LIST median):", "met" if ok else "NOT met")
        return 0 if ok else 1
    finally:
        try:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(5)
        except Exception:
            os.killpg(proc.pid, signal.SIGKILL)


if __name__ == "__main__":
    sys.exit(main())
