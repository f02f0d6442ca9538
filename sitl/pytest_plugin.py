"""pytest plugin (entry point `pytest11`, loaded when pysitl is installed): SITL vehicles for
your own tests.

    def test_takeoff(sitl_vehicle):                       # os4, as fast as possible
        sitl_vehicle.prepare_guided(); sitl_vehicle.arm()
        ...

    @pytest.mark.sitl_vehicle(airframe="os4", params={"WPNAV_SPEED": 300}, seed=3,
                              wind=(2, 0, 0), faults=["gps.mode=lost@40"])
    def test_gps_loss(sitl_vehicle): ...

    def test_two(sitl_vehicle_factory):
        a = sitl_vehicle_factory(airframe="os4"); b = sitl_vehicle_factory(airframe="os4x")

Each vehicle is a `sitl` launcher (simbridge + autopilot) on a host-wide claimed slot
(`sitl.slots`: lock files, so parallel pytest processes and CI jobs on one machine never share
ports), with a fresh state dir under the test's tmp_path, and two ground-station links: the
fixture's connected client (`gcs_scripts.client.Vehicle`, LOCAL_POSITION_NED at 20 Hz) on the
first, the second free for a script under test (`vehicle.sitl.url(1)`, a pymavlink `udpin:`
URL). Teardown closes the clients and stops the processes (SIGTERM, then the whole tree is
killed); the launcher dies with the test process even if pytest is killed.

When a test fails, its report gets, per vehicle: the last STATUSTEXTs, the tail of the
launcher's output and the list of its log files; with `--sitl-log-dir DIR` the vehicle's state
dir (logs: .tlog, .flight, .sensors.jsonl, params.parm) is copied to DIR/<test>/ for CI
artifacts. Guide: docs/testing_with_sitl.md.
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from sitl.slots import kill_tree

# the client (pymavlink) and sitl.testing are imported when a fixture is used, not when pytest
# loads the plugin (it is loaded in every pytest run of an environment that has pysitl)
_VEHICLES = pytest.StashKey[list]()
OUTPUT_LINES = 60
TEXTS = 20


def pytest_addoption(parser):
    g = parser.getgroup("sitl", "SITL vehicles (pysitl)")
    g.addoption("--sitl-log-dir", default=None, metavar="DIR",
                help="copy the state dir (logs, params) of a failing test's vehicles to DIR")


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "sitl_vehicle(airframe='os4', speedup=0, params=None, faults=(), seed=None, "
                   "wind=None, extra=()): how the sitl_vehicle fixture starts its vehicle")


def _default_client(s):
    from gcs_scripts.client import Vehicle
    return Vehicle(s.url(0), source_system=250, wall_timeout=90.0, diagnose=True)


@pytest.fixture()
def sitl_vehicle_factory(request, tmp_path):
    """make(airframe="os4", speedup=0, params=None, faults=(), seed=None, wind=None, extra=(),
    links=2, client=None, connect_timeout=60) -> a connected client with `.sitl` (the
    `sitl.testing.SitlProcess`). client: a callable SitlProcess -> client (default: a
    `gcs_scripts.client.Vehicle` on link 0); links: ground-station links (>= 1)."""
    from gcs_scripts.client import M
    from sitl.testing import SitlProcess
    vehicles: list = []
    request.node.stash[_VEHICLES] = vehicles
    n = 0

    def make(airframe: str = "os4", speedup: float = 0, params=None, faults=(), seed=None,
             wind=None, extra=(), links: int = 2, client=None, connect_timeout: float = 60.0):
        nonlocal n
        n += 1
        s = SitlProcess(tmp_path / f"vehicle{n}", airframe=airframe, speedup=speedup,
                        links=links, params=params, faults=faults, seed=seed, wind=wind,
                        extra=extra)
        entry = {"sitl": s, "client": None}
        vehicles.append(entry)
        v = (client or _default_client)(s)
        entry["client"] = v
        v.sitl = s
        v.connect(timeout=connect_timeout, process=s)
        v.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        return v

    yield make
    for e in vehicles:
        if e["client"] is not None:
            try:
                e["client"].close()
            except Exception:
                pass
    for e in vehicles:
        s = e["sitl"]
        try:
            s.stop()
        except AssertionError:
            kill_tree(s.proc.pid)
            s.proc.wait(5)
            s._release()


@pytest.fixture()
def sitl_vehicle(request, sitl_vehicle_factory):
    """One connected vehicle, configured by `@pytest.mark.sitl_vehicle(...)` (default os4 at
    --speedup 0)."""
    marker = request.node.get_closest_marker("sitl_vehicle")
    return sitl_vehicle_factory(*(marker.args if marker else ()),
                                **(marker.kwargs if marker else {}))


def _sections(entry: dict) -> list[tuple[str, str]]:
    s, v = entry["sitl"], entry["client"]
    title = f"sitl instance {s.instance} ({s.airframe}, sysid {s.sysid})"
    out = []
    if v is not None and getattr(v, "texts", None):
        out.append((f"{title}: last STATUSTEXTs", "\n".join(v.texts[-TEXTS:])))
    try:
        tail = "\n".join(s.output().splitlines()[-OUTPUT_LINES:])
    except OSError:
        tail = "(no output file)"
    out.append((f"{title}: launcher output (last {OUTPUT_LINES} lines)", tail))
    logs = sorted(p for p in (s.state_dir / "logs").glob("*") if p.is_file()) \
        if (s.state_dir / "logs").exists() else []
    listing = "\n".join(f"{p} ({p.stat().st_size} B)" for p in logs) or "(none)"
    out.append((f"{title}: logs", f"state dir {s.state_dir}\n{listing}"))
    return out


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    rep = yield
    vehicles = item.stash.get(_VEHICLES, None)
    if not vehicles or not rep.failed:
        return rep
    have = {t for t, _ in rep.sections}
    for e in vehicles:
        for title, text in _sections(e):
            if title not in have:                      # once, even if registered twice
                rep.sections.append((title, text))
    dest = item.config.getoption("--sitl-log-dir", None)
    if dest:
        safe = re.sub(r"[^A-Za-z0-9_.-]+", "_", item.nodeid)[-120:]
        for e in vehicles:
            s = e["sitl"]
            target = Path(dest) / safe / f"instance-{s.instance}"
            if s.state_dir.exists():
                shutil.copytree(s.state_dir, target, dirs_exist_ok=True)
            if s.out_path.exists():
                target.mkdir(parents=True, exist_ok=True)
                shutil.copy2(s.out_path, target / "sitl.log")
    return rep


__all__ = ["sitl_vehicle", "sitl_vehicle_factory"]
