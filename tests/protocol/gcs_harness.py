"""Protocol-test helpers: a GcsService serviced in a background thread, pymavlink clients."""
from __future__ import annotations

import os
import threading
import time

os.environ["MAVLINK20"] = "1"

from pymavlink import mavutil  # noqa: E402

from autopilot.mavlink.gcs import GcsService  # noqa: E402
from autopilot.params.store import ParamStore, load_schema  # noqa: E402
from sitl.airframe import load_airframe  # noqa: E402

from fake_vehicle import FakeVehicle  # noqa: E402

SYSID = 1


class Harness:
    """Runs gcs.service(vehicle.status()) at ~1 kHz in a thread until stopped."""

    def __init__(self, urls, tmp_path, period_s=0.001, params=None, airframe="os4",
                 vehicle=None):
        self.vehicle = vehicle if vehicle is not None else FakeVehicle()
        self.params = params if params is not None else ParamStore(
            load_schema(), storage_path=tmp_path / "params.parm")
        self.airframe = load_airframe(airframe)
        self.gcs = GcsService(urls, SYSID, self.airframe, self.params, self.vehicle)
        self.period = period_s
        self._stop = threading.Event()
        self.exc: BaseException | None = None
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        try:
            while not self._stop.is_set():
                self.gcs.service(self.vehicle.status())
                time.sleep(self.period)
        except BaseException as exc:     # service() must never raise; surface it if it does
            self.exc = exc

    def port(self, i=0) -> int:
        return self.gcs.links[i].local_address()[1]

    def stop(self):
        self._stop.set()
        self.thread.join(2)
        self.gcs.close()
        assert self.exc is None, f"service() raised {self.exc!r}"


def connect(port: int, kind="udpout", source_system=255, source_component=190):
    # "all" (a superset of ardupilotmega): pymavlink's dialect is process-wide, and a harness
    # that set ardupilotmega took AVAILABLE_MODES from every later connection in the worker
    m = mavutil.mavlink_connection(f"{kind}:127.0.0.1:{port}", source_system=source_system,
                                   source_component=source_component, dialect="all")
    return m


def recv(m, types, timeout=2.0, cond=lambda msg: True):
    """First message of `types` satisfying `cond` within `timeout`, else None."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        msg = m.recv_match(type=types, blocking=True, timeout=max(0.0, deadline - time.monotonic()))
        if msg is not None and cond(msg):
            return msg
    return None
