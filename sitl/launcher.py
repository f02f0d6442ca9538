"""`sitl`: start simbridge (physics) and autopilot (flight stack) as two processes, in lockstep.

Command-line contract (stable; scripts and tests outside the repository rely on it):
    sitl [--airframe NAME|PATH.yaml] [--speedup S] [--mavlink URL]... [--instance N]
         [--count N] [--offset-line BEARING,DIST] [--home LAT,LON,ALT] [--state-dir DIR]
         [--logs full|tlog|none] [--log-keep N] [--log-max-mb MB] [--viewer]
         [--log-level LEVEL] [--version]
SIGINT/SIGTERM stop both processes and exit 0; if either dies the other is stopped and sitl
exits non-zero with a one-line reason.

Several vehicles (`--count N`, ArduPilot's --count): instances I..I+N-1, each a simbridge +
autopilot pair with system id 1+I+k, its own physics port, state dir (`<state-dir>/<airframe>-<n>`)
and seed (--seed + k), started k*DIST metres from --home along --offset-line. Default links:
all on udpout 14550 (one QGroundControl sees every vehicle), each on its own MAVSDK port 14540+n;
given --mavlink URLs: udpout as given, udpin/tcpin ports + 10 k. A vehicle that dies is reported
by id and the others fly on; sitl then exits non-zero when stopped (or when none is left).
"""
from __future__ import annotations

import argparse
import ipaddress
import logging
import math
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
from sitl.geo import DEFAULT_HOME, GeoOrigin, ned_to_geodetic, parse_home
from sitl.ports import (MAX_INSTANCE, default_mavlink_urls, physics_port,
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
  sitl --count 3 --speedup 0            three vehicles, sysid 1..3, 5 m apart eastwards; QGC on
                                         14550 sees all, MAVSDK ports 14540..14542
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
    ap.add_argument("--count", type=int, default=1, metavar="N",
                    help="N vehicles, instances I..I+N-1 (I = --instance): system ids, physics "
                         "ports and state dirs of their own, homes along --offset-line; "
                         "default 1")
    ap.add_argument("--offset-line", default="90,5", metavar="BEARING,DIST",
                    help="with --count: vehicle k starts k*DIST metres from --home along BEARING "
                         "(degrees from north; default 90,5: 5 m apart eastwards)")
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


def unsigned_listen_warning(url: str, state_dir) -> str | None:
    """One line when `url` listens (udpin/tcpin) on a non-loopback address (0.0.0.0: every
    interface) and its link has no signing key stored: anyone who reaches the port can command
    the vehicle (arm, disarm, parameters, missions). None otherwise."""
    from autopilot.mavlink.signing import SigningStore
    kind, _, rest = url.partition(":")
    host, _, _port = rest.rpartition(":")
    if kind not in ("udpin", "tcpin"):
        return None
    try:
        if ipaddress.ip_address(socket.gethostbyname(host)).is_loopback:
            return None
    except (OSError, ValueError):
        pass
    if SigningStore(state_dir).get(url) is not None:
        return None
    where = "every interface" if host in ("0.0.0.0", "::", "") else host
    return (f"WARNING: {url} listens on {where} without signing: anyone who can reach it can "
            f"command the vehicle (enable signing: docs/reliability.md)")


def _warnings(pair) -> list[str]:
    """The banner's unsigned-listen warnings of one vehicle (its links, its state dir's keys)."""
    return [w for w in (unsigned_listen_warning(u, pair.state_dir) for u in pair.urls) if w]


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


def _choose_instance(asked: int | None, count: int = 1) -> int:
    """The first instance of `count` consecutive ones: `asked`, or 0, or (none asked and 0's
    block taken) the first free block; ValueError when an asked instance's physics port is taken,
    naming what to do."""
    def block_free(n: int) -> bool:
        return n + count - 1 <= MAX_INSTANCE and all(port_free(physics_port(n + k))
                                                     for k in range(count))
    n = 0 if asked is None else asked
    if block_free(n):
        return n
    other = next((m for m in range(n + 1, MAX_INSTANCE - count + 2) if block_free(m)), None)
    busy = next(n + k for k in range(count) if not port_free(physics_port(n + k))) \
        if n + count - 1 <= MAX_INSTANCE else n
    taken = f"physics port udp 127.0.0.1:{physics_port(busy)} (instance {busy}) is in use"
    if asked is None and other is not None:
        log.warning("%s: another sitl is running here; using --instance %d "
                    "(system id %d, physics port %d)", taken, other, sysid_for(other),
                    physics_port(other))
        return other
    hint = f"use --instance {other}" if other is not None else "use --instance N"
    raise ValueError(f"{taken}: another sitl is running here? {hint}")


def parse_offset_line(text: str) -> tuple[float, float]:
    """'BEARING,DIST' (degrees from north, metres) -> (bearing_rad, dist_m); ValueError."""
    parts = str(text).split(",")
    if len(parts) != 2:
        raise ValueError(f"--offset-line must be BEARING,DIST, got {text!r}")
    bearing, dist = (float(p) for p in parts)
    if not (math.isfinite(bearing) and math.isfinite(dist)) or not 0.0 <= dist <= 1000.0:
        raise ValueError(f"--offset-line: bearing finite, distance 0..1000 m, got {text!r}")
    return math.radians(bearing), dist


def vehicle_home(home: GeoOrigin, k: int, offset_line: tuple[float, float]) -> GeoOrigin:
    """Vehicle k's (0-based) start: `k * dist` metres from `home` along `bearing`, same altitude
    (sim_vehicle.py's --auto-offset-line rule)."""
    bearing, dist = offset_line
    lat, lon, alt = ned_to_geodetic(home, k * dist * math.cos(bearing),
                                    k * dist * math.sin(bearing), 0.0)
    return GeoOrigin(lat, lon, alt)


def vehicle_urls(urls: list[str], k: int) -> list[str]:
    """Vehicle k's links from the given ones: `udpout` as given (a station tells vehicles apart
    by system id), listening `udpin`/`tcpin` ports + 10 k (ArduPilot's 5760 + 10 I)."""
    out = []
    for url in urls:
        kind, _, rest = url.partition(":")
        host, _, port = rest.rpartition(":")
        out.append(url if kind == "udpout" or k == 0 else f"{kind}:{host}:{int(port) + 10 * k}")
    return out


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


class VehiclePair:
    """One vehicle: its simbridge and autopilot processes, their commands and readiness."""

    def __init__(self, args, airframe_name: str, k: int, instance: int, home: GeoOrigin,
                 urls: list[str], state_dir: Path):
        self.k, self.instance, self.sysid = k, instance, sysid_for(instance)
        self.home, self.urls, self.state_dir = home, urls, state_dir
        self.port = physics_port(instance)
        self.airframe_name = airframe_name
        home_s = f"{home.lat_deg!r},{home.lon_deg!r},{home.alt_amsl_m!r}"
        py = sys.executable
        self.sim_cmd = [py, "-m", "simbridge.cli", "--airframe", args.airframe, "--instance",
                        str(instance), "--port", str(self.port), f"--home={home_s}",
                        "--seed", str(args.seed + k), "--log-level", args.log_level]
        if args.wind:
            self.sim_cmd += [f"--wind={args.wind}"]      # "=": a negative first component is no flag
        for spec in args.fault:
            self.sim_cmd += [f"--fault={spec}"]
        if args.viewer:
            self.sim_cmd += ["--viewer"]
        self.ap_cmd = [py, "-m", "autopilot.cli", "--airframe", args.airframe, "--instance",
                       str(instance), "--speedup", repr(args.speedup), f"--home={home_s}",
                       "--physics", f"127.0.0.1:{self.port}", "--state-dir", str(state_dir),
                       "--physics-timeout", "30", "--log-level", args.log_level,
                       "--logs", args.logs, "--log-keep", str(args.log_keep),
                       "--log-max-mb", repr(args.log_max_mb)]
        for u in urls:
            self.ap_cmd += ["--mavlink", u]
        self.sim = self.ap = None
        self.ready_r: int | None = None
        self.ready = False
        self.ended = ""            # why this vehicle stopped ("" while it flies)

    @property
    def name(self) -> str:
        return f"vehicle {self.sysid} (instance {self.instance})"

    def start(self, env: dict) -> None:
        log.debug("simbridge %d: %s", self.sysid, shlex.join(self.sim_cmd))
        log.debug("autopilot %d: %s", self.sysid, shlex.join(self.ap_cmd))
        self.state_dir.mkdir(parents=True, exist_ok=True)
        # children ignore the terminal's Ctrl-C; the launcher stops them in order; if the
        # launcher is killed (SIGKILL) they get SIGTERM from the kernel instead of living on
        self.sim = subprocess.Popen(self.sim_cmd, env=env, start_new_session=True,
                                    preexec_fn=die_with_parent)
        time.sleep(0.05)
        # ready: the autopilot writes one byte to this pipe at its first physics frame
        ready_r, ready_w = os.pipe()
        self.ap = subprocess.Popen(self.ap_cmd + ["--ready-fd", str(ready_w)], env=env,
                                   start_new_session=True, pass_fds=(ready_w,),
                                   preexec_fn=die_with_parent)
        os.close(ready_w)
        self.ready_r = ready_r

    def check(self) -> str:
        """Poll both processes: the reason this vehicle just ended, else ""."""
        if self.ended:
            return ""
        if self.sim.poll() is not None:
            self.ended = f"simbridge exited with code {self.sim.returncode}"
        elif self.ap.poll() is not None:
            self.ended = f"autopilot exited with code {self.ap.returncode}"
        return self.ended

    def poll_ready(self) -> bool:
        """Read the ready pipe if it has something; True when this vehicle just became ready."""
        if self.ready_r is None or not select.select([self.ready_r], [], [], 0)[0]:
            return False
        got = os.read(self.ready_r, 1)
        self.close_ready()                  # EOF without a byte: the exit shows in check()
        self.ready = bool(got)
        return self.ready

    def close_ready(self) -> None:
        if self.ready_r is not None:
            os.close(self.ready_r)
            self.ready_r = None

    def stop(self) -> None:
        self.close_ready()
        for proc in (self.ap, self.sim):
            if proc is not None:
                _stop(proc)


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    setup_logging("sitl", args.log_level)
    try:
        airframe = load_airframe(args.airframe)
        home = parse_home(args.home) if args.home else DEFAULT_HOME
        if args.speedup < 0 or args.speedup != args.speedup:
            raise ValueError("--speedup must be >= 0")
        if not 1 <= args.count <= MAX_INSTANCE + 1:
            raise ValueError(f"--count must be 1..{MAX_INSTANCE + 1}")
        if args.instance is not None and not 0 <= args.instance <= MAX_INSTANCE + 1 - args.count:
            raise ValueError(f"--instance must be 0..{MAX_INSTANCE + 1 - args.count}"
                             + (f" with --count {args.count}" if args.count > 1 else ""))
        offset_line = parse_offset_line(args.offset_line)
        for u in args.mavlink or ():
            _validate_url(u)
        args.instance = _choose_instance(args.instance, args.count)
        pairs = []
        for k in range(args.count):
            n = args.instance + k
            urls = (vehicle_urls(args.mavlink, k) if args.mavlink is not None
                    else default_mavlink_urls(n))
            busy = _busy_listen_url(urls)
            if busy:
                raise ValueError(f"--mavlink {busy}: the port is in use: another sitl is running "
                                 f"here? use --instance N or another port")
            if args.state_dir is None:
                sd = Path("sitl-state") / f"{airframe.name}-{n}"
            else:
                sd = Path(args.state_dir) if args.count == 1 else \
                    Path(args.state_dir) / f"{airframe.name}-{n}"
            pairs.append(VehiclePair(args, airframe.name, k, n,
                                     vehicle_home(home, k, offset_line), urls, sd))
    except (AirframeError, ValueError) as exc:
        log.error("%s", exc)
        return 2

    speed = "as fast as possible" if args.speedup == 0 else f"{args.speedup:g}x real time"
    # judged before the children start (the keys they will load): the look-ups (and the import
    # of the signing store, which flushes stdout) must neither delay nor split the banner
    warns = {p.k: _warnings(p) for p in pairs}

    def banner():
        if len(pairs) == 1:
            p = pairs[0]
            print(f"sitl: {airframe.name} ({airframe.description}) | {speed} | sysid "
                  f"{p.sysid} | physics udp 127.0.0.1:{p.port} | state {p.state_dir}")
            for u in p.urls:
                print(f"  {_how_to_connect(u)}")
            for w in warns[p.k]:
                print(f"  {w}")
            print("  Ctrl-C stops both processes.", flush=True)
            return
        print(f"sitl: {len(pairs)} x {airframe.name} ({airframe.description}) | {speed} | "
              f"system ids {pairs[0].sysid}..{pairs[-1].sysid}")
        shown = set()
        for p in pairs:
            h = p.home
            print(f"  vehicle {p.sysid}: instance {p.instance} | physics udp 127.0.0.1:{p.port} | "
                  f"home {h.lat_deg:.7f},{h.lon_deg:.7f},{h.alt_amsl_m:g} | state {p.state_dir}")
            for u in p.urls:
                if u not in shown:
                    shown.add(u)
                    shared = sum(u in q.urls for q in pairs) > 1
                    print(f"    {_how_to_connect(u)}" + ("  (all vehicles)" if shared else ""))
            for w in warns[p.k]:
                print(f"    {w}")
        print("  Ctrl-C stops all vehicles.", flush=True)

    stopping = False

    def on_signal(signum, _frame):
        nonlocal stopping
        stopping = True

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    env = dict(os.environ)
    reason = ""
    code = 0
    announced = False
    try:
        for p in pairs:
            p.start(env)
        while not stopping:
            for p in pairs:
                why = p.check()
                if why:
                    code = 1
                    if len(pairs) == 1:
                        reason = why
                    else:
                        p.stop()
                        flying = sum(not q.ended for q in pairs)
                        log.error("%s: %s; stopped it, %d vehicle%s still running", p.name, why,
                                  flying, "" if flying == 1 else "s")
                        reason = "every vehicle has stopped" if not flying else ""
            if reason:
                break
            waiting = [p.ready_r for p in pairs if p.ready_r is not None and not p.ended]
            if waiting:
                select.select(waiting, [], [], 0.05)    # the banner as soon as the last is up
                for p in pairs:
                    if not p.ended:
                        p.poll_ready()
            else:
                time.sleep(0.05)
            if not announced and all(p.ready or p.ended for p in pairs) \
                    and any(p.ready for p in pairs):
                banner()
                announced = True
    finally:
        for p in pairs:
            p.stop()
    if reason:
        log.error("%s; stopped", reason)
    return code


if __name__ == "__main__":
    sys.exit(main())
