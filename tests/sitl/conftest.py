"""Whole-SITL fixtures: a `sitl` launcher subprocess (sitl.testing.SitlProcess) and the ground
station client (gcs_scripts.client.Vehicle) listening for it over UDP, from the project's pytest
plugin (sitl/pytest_plugin.py; imported here too so a checkout without the installed entry
point gets the same fixtures and the logs attached to failing tests)."""
from __future__ import annotations

import pytest

from gcs_scripts.client import M, Vehicle, WaitTimeout  # noqa: F401  (M: re-exported to the tests)
from sitl.pytest_plugin import pytest_runtest_makereport, sitl_vehicle, sitl_vehicle_factory  # noqa: F401
from sitl.testing import REPO, SitlProcess, free_udp_port, next_instance

Sitl = SitlProcess

__all__ = ["REPO", "Gcs", "Sitl", "free_udp_port", "next_instance", "sitl_factory"]


class Gcs(Vehicle):
    """The client as these tests use it: `command` returns the COMMAND_ACK whatever its result
    (the tests assert refusals themselves), and a wait that runs out fails the test."""

    def __init__(self, port: int):
        super().__init__(f"udpin:127.0.0.1:{port}", source_system=250, wall_timeout=90.0,
                         diagnose=True)

    def command(self, cmd: int, *params: float, timeout: float = 3.0, component=None):
        return self.command_ack(cmd, *params, timeout=timeout, component=component)

    def wait(self, cond, sim_s: float = 30.0, wall_s: float | None = None,
             what: str = "condition", **kw):
        try:
            return super().wait(cond, what, sim_s=sim_s, wall_s=wall_s, **kw)
        except WaitTimeout as exc:
            raise AssertionError(str(exc)) from exc


@pytest.fixture()
def sitl_factory(sitl_vehicle_factory):
    """make(speedup=0, extra=(), airframe="os4") -> (Sitl, Gcs): connected, LOCAL_POSITION_NED
    at 20 Hz on the Gcs link (the plugin's factory with this folder's client)."""
    def make(speedup: float = 0, extra=(), airframe: str = "os4"):
        g = sitl_vehicle_factory(airframe=airframe, speedup=speedup, extra=extra, links=1,
                                 client=lambda s: Gcs(s.gcs_port), connect_timeout=30.0)
        return g.sitl, g
    return make
