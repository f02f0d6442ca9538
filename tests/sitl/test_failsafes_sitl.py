"""Failsafes and system commands over MAVLink against the real two-process SITL."""
import math
import os
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil  # noqa: E402

pytestmark = pytest.mark.sitl
M = mavutil.mavlink


def test_gcs_heartbeat_loss_triggers_rtl_in_wall_time(sitl_factory):
    s, g = sitl_factory(speedup=1)
    g.send_heartbeat()
    g.set_param("FS_GCS_ENABLE", 1)
    g.set_param("FS_GCS_TIMEOUT", 2)
    t_hb = time.monotonic()

    def beat():
        nonlocal t_hb
        if time.monotonic() - t_hb > 0.5:
            g.send_heartbeat()
            t_hb = time.monotonic()
        return False
    g.wait(g.prearm_ok, what="pre-arm")
    assert g.command(176, 1, 4).result == 0
    assert g.command(400, 1).result == 0
    assert g.command(22, 0, 0, 0, math.nan, 0, 0, 5).result == 0
    g.wait(lambda: beat() or -g.pos()[2] > 4.5, what="take-off", sim_s=20)
    assert g.mode() == 4
    t_stop = time.monotonic()                              # stop sending heartbeats
    g.wait(lambda: g.mode() == 6, what="RTL after GCS loss", sim_s=10)
    assert 2.0 <= time.monotonic() - t_hb < 4.0          # FS_GCS_TIMEOUT after the last beat
    assert time.monotonic() - t_stop < 4.0
    # the text may arrive after the HEARTBEAT showing RTL (issue #17 item 10): wait for it
    g.wait(lambda: any("GCS Failsafe" in t for t in g.texts), what="'GCS Failsafe' text",
           sim_s=2)


def test_reboot_restarts_the_autopilot_while_physics_runs(sitl_factory):
    s, g = sitl_factory(speedup=1)
    g.set_param("WPNAV_SPEED", 700)
    g.wait(lambda: "SYSTEM_TIME" in g.last, what="SYSTEM_TIME")
    t_before = g.last["SYSTEM_TIME"].time_boot_ms
    a = g.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1)
    assert a.result == M.MAV_RESULT_ACCEPTED
    g.last.pop("HEARTBEAT", None)
    g.wait(lambda: g.heartbeat() is not None, what="heartbeat after reboot", sim_s=60)
    g.wait(lambda: any("Rebooting" in t for t in g.texts), what="reboot text", sim_s=5)
    assert s.proc.poll() is None                           # sitl still running
    g.wait(lambda: g.last["SYSTEM_TIME"].time_boot_ms > t_before, what="time goes on")
    g.m.mav.param_request_read_send(g.m.target_system, 1, b"WPNAV_SPEED", -1)
    g.wait(lambda: g.last["PARAM_VALUE"].param_id == "WPNAV_SPEED", what="param read")
    assert g.last["PARAM_VALUE"].param_value == 700.0      # persisted across the reboot
    assert "autopilot restart" in s.output()


def test_reboot_is_denied_when_armed_and_termination_stops_motors(sitl_factory):
    s, g = sitl_factory()
    g.takeoff(4.0)
    assert g.command(M.MAV_CMD_PREFLIGHT_REBOOT_SHUTDOWN, 1).result == M.MAV_RESULT_DENIED
    assert g.command(M.MAV_CMD_DO_FLIGHTTERMINATION, 1).result == M.MAV_RESULT_ACCEPTED
    g.wait(lambda: not g.armed(), what="disarmed by termination", sim_s=2)
    g.wait(lambda: g.pos()[2] > -0.2, what="fell to the ground", sim_s=10)
