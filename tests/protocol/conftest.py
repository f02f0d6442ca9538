"""Fixtures: a GcsService serviced in a background thread + a pymavlink client on loopback."""
from __future__ import annotations

import os

os.environ["MAVLINK20"] = "1"          # before pymavlink is imported anywhere

import pytest  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from gcs_harness import Harness, connect  # noqa: E402


@pytest.fixture
def harness(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    yield h
    h.stop()


@pytest.fixture
def client(harness):
    """A pymavlink 'GCS' talking to the harness's udpin link (it speaks first)."""
    m = connect(harness.port())
    m.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID,
                         0, 0, 0)
    hb = m.wait_heartbeat(timeout=3)
    assert hb is not None, "no heartbeat from the vehicle"
    yield m
    m.close()


