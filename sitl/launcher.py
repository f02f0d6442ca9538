"""`sitl`: start simbridge (physics) and autopilot (flight stack) as two processes, in lockstep.

Command-line contract (stable; scripts and tests outside the repository rely on it):
    sitl [--airframe NAME|PATH.yaml] [--speedup S] [--mavlink URL]... [--instance N]
         [--home LAT,LON,ALT] [--state-dir DIR] [--logs full|tlog|none] [--log-keep N]
         [--log-max-mb MB] [--viewer] [--log-level LEVEL] [--version]
SIGINT/SIGTERM stop both processes and exit 0; if either dies the other is stopped and sitl
exits non-zero with a one-line reason.
"""
from __future__ import annotations

import argparse
import logging
import os
import select
import shlex
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from sitl.airframe import AirframeError, available_airframes, load_airframe
from sitl.cli_common import add_common_arguments, add_log_arguments, setup_logging
from sitl.geo import DEFAULT_HOME, parse_home
from sitl.ports import (MAX_INSTANCE, default_mavlink_urls, free_instance, physics_port,
                        port_free, sysid_for)
from sitl.slots import die_with_parent

log = logging.getLogger(__name__)

EPILOG = """\
links (pymavlink URL syntax, repeatable --mavlink):
  udpout:HOST:PORT  we send to a station that listens (QGroundControl 14550, MAVSDK 14540)
  udpin:HOST:PORT   we listen and answer whoever speaks
  tcpin:HOST:PORT   TCP server, as ArduPilot's 5760
default: udpout:127.0.0.1:14550 and udpout:127.0.0.1:14540+N (instance N)

examples:
  sitl                                   os4 in real time, QGroundControl autoconnects
  sitl --speedup 0 --mavlink udpin:127.0.0.1:14551   as fast as possible, a script connects
  sitl --instance 1                      a second vehicle: sysid 2, physics port 9012, MAVSDK 14541
                                         (plain `sitl` while another runs picks it and says so)
  sitl --logs tlog                       no high-rate logs (docs/logs.md: ~1.1 GB/h by default)
  sitl --airframe ./my_quad.yaml         your own airframe file (may `inherit: os4`)

airframes: a NAME is looked up in the directories of $SITL_PARAMS_DIR (os.pathsep-separated),
then in the airframes shipped with the package.
"""


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="sitl", description=__doc__.split("\n")[0],
                                 epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--airframe", default="os4",
                    help=f"airframe NAME or PATH.yaml (default os4; have: {', '.join(available_airframes())})")
    ap.add_argument("--speedup", type=float, default=1.0,
                    help="1 paces to the wall clock (default), 0 runs as fast as the CPU allows, "
                         "S paces to S times real time")
    ap.add_argument("--mavlink", action="append", default=None, metavar="URL",
                    help="ground-station link (repeatable), see below")
    ap.add_argument("--instance", type=int, default=None,
                    help="instance N: system id 1+N, physics port 9002+10N, MAVSDK port 14540+N "
                         "(default 0; when another sitl holds instance 0's ports and no "
                         "--instance is given, the first free instance, said on start)")
    ap.add_argument("--home", default=None, metavar="LAT,LON,ALT",
                    help=f"start location (default {DEFAULT_HOME.lat_deg},{DEFAULT_HOME.lon_deg},{DEFAULT_HOME.alt_amsl_m:g})")
    ap.add_argument("--state-dir", default=None, metavar="DIR",
                    help="where parameters, missions and logs persist (default ./sitl-state/<airframe>-<N>)")
    ap.add_argument("--seed", type=int, default=0, help="seed of every random process in the physics")
    ap.add_argument("--wind", default=None, metavar="N,E,D", help="steady wind, m/s NED")
    ap.add_argument("--fault", action="append", default=[], metavar="SPEC@T",
                    help="scripted sensor fault for simbridge, e.g. gps.mode=lost@30 "
                         "(repeatable; grammar in docs/faults.md)")
    ap.add_argument("--viewer", action="store_true",
                    help="MuJoCo's 3-D viewer on the live simulation (needs a display)")
    add_log_arguments(ap)
    add_common_arguments(ap)
    return ap


def _how_to_connect(url: str) -> str:
    kind, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if kind == "udpout":
        if port == "14550":
            return f"{url}  <- QGroundControl autoconnects; MAVProxy: mavproxy.py --master udpin:{host}:{port}"
        return (f"{url}  <- MAVSDK: add_any_connection('udpin://0.0.0.0:{port}'); "
                f"pymavlink: mavlink_connection('udpin:{host}:{port}')")
    if kind == "udpin":
        return f"{url}  <- connect with udpout:{host}:{port} (MAVProxy --master udpout:{host}:{port})"
    if kind == "tcpin":
        return f"{url}  <- connect with tcp:{host}:{port} (QGroundControl TCP link, MAVProxy --master tcp:{host}:{port})"
    return url


def _validate_url(url: str) -> None:
    kind, _, rest = url.partition(":")
    host, _, port = rest.rpartition(":")
    if kind not in ("udpout", "udpin", "tcpin") or not host or not port.isdigit() \
            or not 0 < int(port) < 65536:
        raise ValueError(f"bad --mavlink URL {url!r} (want udpout:|udpin:|tcpin:HOST:PORT)")
    try:
        socket.getaddrinfo(host, int(port), socket.AF_INET)
    except OSError as exc:
        raise ValueError(f"--mavlink {url}: unknown host {host!r} ({exc.strerror or exc})") from None


def _busy_listen_url(urls: list[str]) -> str | None:
    """The first udpin:/tcpin: URL whose port someone else holds, or None."""
    for url in urls:
        kind, _, rest = url.partition(":")
        host, _, port = rest.rpartition(":")
        if kind in ("udpin", "tcpin") and not port_free(int(port), host,
                                                        "tcp" if kind == "tcpin" else "udp"):
            return url
    return None


def _choose_instance(asked: int | None) -> int:
    """`asked`, or 0, or (none asked and 0 taken) the first free instance; ValueError when the
    instance's physics port is taken, naming what to do."""
    n = 0 if asked is None else asked
    if port_free(physics_port(n)):
        return n
    other = free_instance(n + 1)
    taken = f"physics port udp 127.0.0.1:{physics_port(n)} (instance {n}) is in use"
    if asked is None and other is not None:
        log.warning("%s: another sitl is running here; using --instance %d "
                    "(system id %d, physics port %d)", taken, other, sysid_for(other),
                    physics_port(other))
        return other
    hint = f"use --instance {other}" if other is not None else "use --instance N"
    raise ValueError(f"{taken}: another sitl is running here? {hint}")


def _stop(proc: subprocess.Popen, timeout: float = 3.0) -> None:
    if proc.poll() is not None:
        return
    try:
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait(timeout=2.0)
    except ProcessLookupError:
        pass


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging("sitl", args.log_level)
    try:
        airframe = load_airframe(args.airframe)
        home = parse_home(args.home) if args.home else DEFAULT_HOME
        if args.speedup < 0 or args.speedup != args.speedup:
            raise ValueError("--speedup must be >= 0")
        if args.instance is not None and not 0 <= args.instance <= MAX_INSTANCE:
            raise ValueError(f"--instance must be 0..{MAX_INSTANCE}")
        for u in args.mavlink or ():
            _validate_url(u)
        args.instance = _choose_instance(args.instance)
        urls = args.mavlink if args.mavlink is not None else default_mavlink_urls(args.instance)
        busy = _busy_listen_url(urls)
        if busy:
            raise ValueError(f"--mavlink {busy}: the port is in use: another sitl is running "
                             f"here? use --instance N or another port")
    except (AirframeError, ValueError) as exc:
        log.error("%s", exc)
        return 2
    state_dir = Path(args.state_dir or Path("sitl-state") / f"{airframe.name}-{args.instance}")
    state_dir.mkdir(parents=True, exist_ok=True)
    port = physics_port(args.instance)
    home_s = f"{home.lat_deg},{home.lon_deg},{home.alt_amsl_m}"
    py = sys.executable
    sim_cmd = [py, "-m", "simbridge.cli", "--airframe", args.airframe, "--instance",
               str(args.instance), "--port", str(port), f"--home={home_s}", "--seed", str(args.seed),
               "--log-level", args.log_level]
    if args.wind:
        sim_cmd += [f"--wind={args.wind}"]       # "=": a negative first component is no flag
    for spec in args.fault:
        sim_cmd += [f"--fault={spec}"]
    if args.viewer:
        sim_cmd += ["--viewer"]
    ap_cmd = [py, "-m", "autopilot.cli", "--airframe", args.airframe, "--instance",
              str(args.instance), "--speedup", repr(args.speedup), f"--home={home_s}",
              "--physics", f"127.0.0.1:{port}", "--state-dir", str(state_dir),
              "--physics-timeout", "30", "--log-level", args.log_level, "--logs", args.logs,
              "--log-keep", str(args.log_keep), "--log-max-mb", repr(args.log_max_mb)]
    for u in urls:
        ap_cmd += ["--mavlink", u]

    speed = "as fast as possible" if args.speedup == 0 else f"{args.speedup:g}x real time"

    def banner():
        print(f"sitl: {airframe.name} ({airframe.description}) | {speed} | sysid "
              f"{sysid_for(args.instance)} | physics udp 127.0.0.1:{port} | state {state_dir}")
        for u in urls:
            print(f"  {_how_to_connect(u)}")
        print("  Ctrl-C stops both processes.", flush=True)

    stopping = False

    def on_signal(signum, _frame):
        nonlocal stopping
        stopping = True

    log.debug("simbridge: %s", shlex.join(sim_cmd))
    log.debug("autopilot: %s", shlex.join(ap_cmd))
    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    env = dict(os.environ)
    # children ignore the terminal's Ctrl-C; the launcher stops them in order; if the launcher
    # is killed (SIGKILL) they get SIGTERM from the kernel instead of living on as orphans
    sim = subprocess.Popen(sim_cmd, env=env, start_new_session=True, preexec_fn=die_with_parent)
    time.sleep(0.05)
    # the banner waits for the autopilot's first physics frame (both processes up): it writes
    # one byte to this pipe then
    ready_r, ready_w = os.pipe()
    ap = subprocess.Popen(ap_cmd + ["--ready-fd", str(ready_w)], env=env,
                          start_new_session=True, pass_fds=(ready_w,),
                          preexec_fn=die_with_parent)
    os.close(ready_w)
    reason = ""
    code = 0
    try:
        while not stopping:
            if sim.poll() is not None:
                reason, code = f"simbridge exited with code {sim.returncode}", 1
                break
            if ap.poll() is not None:
                reason, code = f"autopilot exited with code {ap.returncode}", 1
                break
            if ready_r is not None:
                if select.select([ready_r], [], [], 0.05)[0]:
                    if os.read(ready_r, 1):
                        banner()
                    os.close(ready_r)           # EOF without a byte: the exit shows next turn
                    ready_r = None
            else:
                time.sleep(0.05)
    finally:
        if ready_r is not None:
            os.close(ready_r)
        _stop(ap)
        _stop(sim)
    if reason:
        log.error("%s; stopped", reason)
    return code


if __name__ == "__main__":
    sys.exit(main())
