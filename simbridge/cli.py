"""`simbridge` command line: build the airframe's physics and serve the lockstep UDP link."""
from __future__ import annotations

import argparse
import errno
import logging
import math
import os
import signal
import sys

# physics only: MuJoCo's import then skips its OpenGL context (glfw), a third of its import
# time (start-up); the live viewer chooses its backend itself (simbridge.render.gl). MuJoCo
# reads MUJOCO_GL once, at its import (below): the variable is removed again after it, so that
# a process that imports this module (the tests) does not pass "disable" on to its children
# (sitl-render would then refuse to render).
_GL_DISABLED_HERE = "--viewer" not in sys.argv[1:] and "MUJOCO_GL" not in os.environ
if _GL_DISABLED_HERE:
    os.environ["MUJOCO_GL"] = "disable"

from sitl.airframe import AirframeError, load_airframe
from sitl.cli_common import add_common_arguments, setup_logging
from sitl.geo import DEFAULT_HOME, parse_home
from sitl.jsonlink import physics_port
from simbridge.environment.wind import Gust, WindConfig
from simbridge.faults import FaultError, parse_fault_arg
from simbridge.link.server import PhysicsServer, log
from simbridge.simulator import Simulator

if _GL_DISABLED_HERE:
    del os.environ["MUJOCO_GL"]

_log = logging.getLogger(__name__)


class _Parser(argparse.ArgumentParser):
    def error(self, message):            # one line, non-zero exit
        self.exit(2, f"simbridge: error: {message}\n")


def _vec3(text: str) -> tuple[float, float, float]:
    try:
        v = tuple(float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected N,E,D numbers, got {text!r}") from None
    if len(v) != 3:
        raise argparse.ArgumentTypeError(f"expected 3 comma-separated numbers, got {text!r}")
    return v  # type: ignore[return-value]


def _home(text: str):
    try:
        return parse_home(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _nonneg(text: str) -> float:
    v = float(text)
    if not v >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text}")
    return v


def _positive(text: str) -> float:
    v = float(text)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return v


def _gust(text: str) -> Gust:
    """N,E,D@T[:DURATION] -> a 1-cosine gust of that peak (m/s) starting at T (s), default 2 s."""
    try:
        vec, when = text.split("@", 1)
        t, _, dur = when.partition(":")
        g = Gust(float(t), float(dur) if dur else 2.0, _vec3(vec))
    except (ValueError, argparse.ArgumentTypeError):
        raise argparse.ArgumentTypeError(f"expected N,E,D@T[:DURATION], got {text!r}") from None
    if not (g.duration_s > 0 and g.start_s >= 0 and all(map(math.isfinite, (*g.peak_ned_m_s, g.start_s, g.duration_s)))):
        raise argparse.ArgumentTypeError(f"gust needs T >= 0 and DURATION > 0, got {text!r}")
    return g


def _fault(text: str) -> tuple[float, dict]:
    try:
        return parse_fault_arg(text)
    except FaultError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def parse_args(argv=None) -> argparse.Namespace:
    p = _Parser(prog="simbridge", description="Physics process of the SITL (ArduPilot JSON link).")
    p.add_argument("--airframe", default="os4", help="airframe NAME (searched in $SITL_PARAMS_DIR, then the "
                   "shipped airframes) or PATH.yaml (default os4)")
    p.add_argument("--instance", type=int, default=0, help="port = 9002 + 10 * N")
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=None, help="overrides the instance's port")
    p.add_argument("--home", type=_home, default=DEFAULT_HOME, help="LAT,LON,ALT (deg, deg, m)")
    p.add_argument("--seed", type=int, default=0, help="seed of all sensor noise and turbulence")
    p.add_argument("--physics-rate", type=_positive, default=1000.0, help="min physics rate [Hz]")
    p.add_argument("--wind", type=_vec3, default=(0.0, 0.0, 0.0), help="steady wind N,E,D [m/s]")
    p.add_argument("--turbulence", type=_nonneg, default=0.0, help="gust std per axis [m/s]")
    p.add_argument("--turbulence-time", type=_positive, default=2.0,
                   help="gust correlation time [s]")
    p.add_argument("--gust", type=_gust, action="append", default=[], metavar="N,E,D@T[:DUR]",
                   help="discrete 1-cosine gust of peak N,E,D m/s from sim time T over DUR s "
                        "(default 2), repeatable")
    p.add_argument("--fault", type=_fault, action="append", default=[], metavar="KEY=VALUE@T",
                   help="scripted sensor or motor fault at sim time T [s], repeatable, applied "
                        "in order (gps.mode=lost@30, mag.disturbance_gauss=0.3,0,0@10, "
                        "baro.clear@60, motor.off=2@20, motor.ok=2@40, clear@90; see "
                        "docs/faults.md)")
    p.add_argument("--viewer", action="store_true",
                   help="MuJoCo's interactive viewer on the live simulation (needs a display; "
                        "without one: a message and normal operation)")
    add_common_arguments(p)
    a = p.parse_args(argv)
    if a.instance < 0:
        p.error("--instance must be >= 0")
    if a.port is not None and not 0 <= a.port <= 65535:
        p.error("--port must be 0..65535")
    return a


def main(argv=None) -> int:
    a = parse_args(argv)
    setup_logging("simbridge", a.log_level)
    try:
        af = load_airframe(a.airframe)
    except (AirframeError, OSError, ValueError) as exc:
        _log.error("error: %s", exc)
        return 2
    port = physics_port(a.instance) if a.port is None else a.port
    sim = Simulator(af, home=a.home, seed=a.seed, physics_rate_hz=a.physics_rate,
                    wind=WindConfig(a.wind, a.turbulence, a.turbulence_time, tuple(a.gust)))
    try:
        for t, spec in a.fault:
            sim.faults.add_scheduled(t, spec)      # validated again against this vehicle
    except FaultError as exc:
        _log.error("error: argument --fault: %s", exc)
        return 2
    viewer = None
    if a.viewer:
        from simbridge.render.viewer import open_viewer
        viewer = open_viewer(af, _log.warning)
    try:
        server = PhysicsServer(sim, a.host, port,
                               on_state=viewer.after_frame if viewer is not None else None)
    except OSError as exc:
        hint = ": another sitl is running here? use --instance N" \
            if exc.errno == errno.EADDRINUSE else ""
        _log.error("error: cannot bind udp %s:%s: %s%s", a.host, port, exc, hint)
        if viewer is not None:
            viewer.close()
        return 1
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: server.stop())
    host, port = server.address
    log(f"{af.name} listening on udp {host}:{port}")
    try:
        server.serve_forever()
    finally:
        server.close()
        if viewer is not None:
            viewer.close()
    st = server.stats
    n = st.get("stepped") or 0
    per = server.busy_s / n * 1e6 if n else 0.0
    parts = (f"step {server.step_s / n * 1e6:.1f}, encode {server.encode_s / n * 1e6:.1f}, "
             f"io {server.io_s / n * 1e6:.1f} us" if n else "")
    log(f"stopped at t={sim.time_s:.3f} s: " + ", ".join(f"{k} {v}" for k, v in st.items())
        + f", {per:.1f} us per stepped frame ({parts})"
        + "; control " + ", ".join(f"{k} {v}" for k, v in server.control_stats.items()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
