"""Fixtures for the real-client tests (MAVSDK-Python, MAVProxy): each test gets its own `sitl`
subprocess (sitl.testing: a free instance) with one link per client plus one for a passive
pymavlink observer (the ground-station client) that provides sim time and an independent view
of the vehicle."""
from __future__ import annotations

from dataclasses import dataclass, field

import pytest

from gcs_scripts.client import Vehicle
from sitl.testing import SitlProcess, free_udp_port
from tests.clients.helpers import MavProxy, mavproxy_script, observer, wait_for


@dataclass
class Rig:
    sitl: SitlProcess
    obs: Vehicle
    client_port: int
    extras: dict = field(default_factory=dict)

    def stop(self) -> int:
        """SIGTERM the launcher and return its exit code (tests assert it is 0)."""
        self.obs.close()
        return self.sitl.stop()


@pytest.fixture()
def rig_factory(tmp_path):
    """make(speedup=0) -> Rig: sitl with a client link (udpout to rig.client_port) and an
    observer link; the observer has seen the first heartbeat when this returns."""
    rigs: list[Rig] = []

    def make(speedup: float = 0, extra=()) -> Rig:
        client_port, obs_port = free_udp_port(), free_udp_port()
        obs = observer(obs_port)               # bind before sitl starts sending
        sitl = SitlProcess(tmp_path, links=[client_port, obs_port], speedup=speedup,
                           extra=extra)
        rig = Rig(sitl, obs, client_port)
        rigs.append(rig)
        obs.connect(timeout=60, process=sitl)
        return rig

    yield make
    for r in rigs:
        try:
            r.obs.close()
        except Exception:
            pass
        if r.sitl.running():
            r.sitl.stop()


# ---------------------------------------------------------------------------------------------
# MAVSDK
# ---------------------------------------------------------------------------------------------

class Drone:
    """A MAVSDK-Python 4.x ground station connected to one sitl, with its plugins."""

    def __init__(self, rig: Rig, timeout: float = 30.0):
        from mavsdk import ComponentType, Configuration, ConnectionResult, Mavsdk
        from mavsdk.plugins.action import Action
        from mavsdk.plugins.param import Param
        from mavsdk.plugins.telemetry import Telemetry

        self.rig, self.obs = rig, rig.obs
        self.mavsdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        r = self.mavsdk.add_any_connection(f"udpin://127.0.0.1:{rig.client_port}")
        assert r == ConnectionResult.SUCCESS, r
        self.system = self.mavsdk.first_autopilot(timeout)
        assert self.system is not None, "MAVSDK found no autopilot"
        self.action = Action(self.system)
        self.telemetry = Telemetry(self.system)
        self.param = Param(self.system)

    def wait(self, cond, what: str, sim_s: float = 60.0, wall_s: float = 60.0):
        return wait_for(cond, what, obs=self.obs, sim_s=sim_s, wall_s=wall_s,
                        diag=lambda: f"mavsdk mode {self.telemetry.flight_mode()!r}, "
                                     f"position {self.telemetry.position()}")

    def wait_ready(self):
        """All MAVSDK health flags and is_armable (what MAVSDK examples wait for)."""
        def ok():
            h = self.telemetry.health()
            return (self.telemetry.health_all_ok() and h.is_armable
                    and h.is_gyrometer_calibration_ok and h.is_accelerometer_calibration_ok
                    and h.is_magnetometer_calibration_ok and h.is_local_position_ok
                    and h.is_global_position_ok and h.is_home_position_ok)
        self.wait(ok, "MAVSDK health_all_ok and is_armable", sim_s=120, wall_s=60)

    def takeoff(self, alt: float):
        self.wait_ready()
        self.action.set_takeoff_altitude(alt)
        self.action.arm()
        self.action.takeoff()
        self.wait(lambda: abs(self.telemetry.position().relative_altitude_m - alt) < 0.3
                  and self.telemetry.in_air(), f"relative altitude {alt} m", sim_s=40)

    def close(self):
        try:
            self.mavsdk.destroy()
        except Exception:
            pass


@pytest.fixture()
def drone(rig_factory):
    """sitl at --speedup 0 + a connected MAVSDK Drone."""
    rig = rig_factory(speedup=0)
    d = Drone(rig)
    yield d
    d.close()


# ---------------------------------------------------------------------------------------------
# MAVProxy
# ---------------------------------------------------------------------------------------------

@pytest.fixture()
def mavproxy_factory(tmp_path):
    """make(rig) -> MavProxy on rig.client_port, cwd = a fresh folder (mav.tlog, *.parm)."""
    procs: list[MavProxy] = []
    try:
        mavproxy_script()
    except FileNotFoundError as e:
        pytest.skip(str(e))

    def make(rig: Rig, extra=()) -> MavProxy:
        cwd = tmp_path / f"mavproxy-{len(procs)}"
        cwd.mkdir()
        mp = MavProxy(cwd, rig.client_port, extra)
        mp.cwd = cwd
        procs.append(mp)
        return mp

    yield make
    for mp in procs:
        mp.close()
