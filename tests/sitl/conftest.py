"""Whole-SITL fixtures: a `sitl` launcher subprocess (sitl.testing.SitlProcess) and the ground
station client (gcs_scripts.client.Vehicle) listening for it over UDP."""
from __future__ import annotations

import pytest

from gcs_scripts.client import M, Vehicle, WaitTimeout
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
def sitl_factory(tmp_path):
    """make(speedup=0, extra=(), airframe="os4") -> (Sitl, Gcs): connected, LOCAL_POSITION_NED
    at 20 Hz on the Gcs link."""
    running: list[SitlProcess] = []
    gcss: list[Gcs] = []

    def make(speedup: float = 0, extra=(), airframe: str = "os4"):
        s = SitlProcess(tmp_path, airframe=airframe, speedup=speedup, extra=extra)
        running.append(s)
        g = Gcs(s.gcs_port)
        gcss.append(g)
        g.connect(process=s)
        g.set_rate(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, 20)
        return s, g

    yield make
    for g in gcss:
        g.close()
    for s in running:
        if s.running():
            s.stop()
