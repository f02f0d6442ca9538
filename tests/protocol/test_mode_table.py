"""The mode table is the single source of the MAVLink mode identity: a toy, test-only table
(other numbers, names, autopilot, firmware version, base_mode flags, standard modes) behind the
real Commander and GcsService shows up, unchanged, in HEARTBEAT, AVAILABLE_MODES, CURRENT_MODE,
AUTOPILOT_VERSION, and drives DO_SET_MODE, SET_MODE and DO_SET_STANDARD_MODE."""
from __future__ import annotations

import threading
import time

from gcs_harness import SYSID, recv
from pymavlink import mavutil

from autopilot.commander.commander import Commander
from autopilot.commander.mode_table import ModeEntry, ModeRoles, ModeTable, StandardMode
from autopilot.commander.modes.land import Land
from autopilot.commander.modes.pilot import AltHold, Stabilize
from autopilot.mavlink.dialect import mavlink as M
from autopilot.mavlink.gcs import GcsService
from autopilot.params.store import ParamStore, load_schema
from autopilot.vehicle_api import CopterMode
from sitl.airframe import load_airframe
from sitl.geo import DEFAULT_HOME

HOVER, DROP, STICK = 40, 41, 42
TOY = ModeTable(
    vehicle="toy", autopilot=M.MAV_AUTOPILOT_PX4, firmware_version=(9, 8, 7),
    entries=(
        ModeEntry(STICK, "STICKY", Stabilize, armable=True, stabilize=False),
        ModeEntry(HOVER, "FLOATY", AltHold, armable=True, standard=StandardMode.ALTITUDE_HOLD,
                  guided=True),
        ModeEntry(DROP, "DROPPY", Land, standard=StandardMode.LAND, advanced=True,
                  manual_input=False, guided=True),
    ),
    roles=ModeRoles(boot=STICK, guided=HOVER, auto=HOVER, rtl=DROP, land=DROP, loiter=HOVER,
                    alt_hold=HOVER),
    known={STICK: "STICKY", HOVER: "FLOATY", DROP: "DROPPY", 43: "UNBUILT"})


class ToyVehicle:
    def __init__(self, tmp_path):
        af = load_airframe("os4")
        self.params = ParamStore(load_schema(), af.parameters,
                                 storage_path=tmp_path / "params.parm")
        self.commander = Commander(af, self.params, DEFAULT_HOME, "truth", modes=TOY)
        self.gcs = GcsService(["udpin:127.0.0.1:0"], SYSID, af, self.params, self.commander,
                              modes=self.commander.modes, capabilities=self.commander.caps)
        self.lock = threading.Lock()
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop.is_set():
            with self.lock:
                cm = self.commander
                while cm.messages:
                    self.gcs.statustext(*cm.messages.popleft())
                self.gcs.service(cm.status())
            time.sleep(0.001)

    def stop(self):
        self._stop.set()
        self.thread.join(2)
        self.gcs.close()
        assert self.gcs.errors == 0, self.gcs.last_error


def _cmd(c, cmd, *p):
    p = list(p) + [0.0] * (7 - len(p))
    c.mav.command_long_send(SYSID, 1, cmd, 0, *p)
    return recv(c, ["COMMAND_ACK"], 2.0, lambda a: a.command == cmd)


def _heartbeat(c, cond=lambda m: True):
    return recv(c, ["HEARTBEAT"], 3.0, lambda m: m.get_srcSystem() == SYSID and cond(m))


def test_mavlink_mode_identity_comes_from_the_table(tmp_path):
    v = ToyVehicle(tmp_path)
    try:
        c = mavutil.mavlink_connection(f"udpout:127.0.0.1:{v.gcs.links[0].local_address()[1]}",
                                       source_system=255, source_component=190, dialect="all")
        c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = _heartbeat(c)
        assert hb is not None
        assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.custom_mode == STICK
        assert hb.type == M.MAV_TYPE_QUADROTOR                      # the airframe's type
        assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
        assert hb.base_mode & M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        assert not hb.base_mode & (M.MAV_MODE_FLAG_STABILIZE_ENABLED
                                   | M.MAV_MODE_FLAG_GUIDED_ENABLED)
        # AVAILABLE_MODES: the table's entries, in order, with its numbers and names
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AVAILABLE_MODES, 0).result == 0
        got = []
        while len(got) < 3:
            m = recv(c, ["AVAILABLE_MODES"], 1.0)
            assert m is not None
            got.append(m)
        assert [(m.mode_index, m.number_modes, m.custom_mode, m.mode_name) for m in got] == \
            [(1, 3, STICK, "STICKY"), (2, 3, HOVER, "FLOATY"), (3, 3, DROP, "DROPPY")]
        assert got[1].standard_mode == M.MAV_STANDARD_MODE_ALTITUDE_HOLD
        assert got[2].properties == M.MAV_MODE_PROPERTY_ADVANCED
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AVAILABLE_MODES, 4).result \
            == M.MAV_RESULT_DENIED
        # AUTOPILOT_VERSION: the table's firmware version
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION).result == 0
        av = recv(c, ["AUTOPILOT_VERSION"], 2.0)
        assert av.flight_sw_version >> 8 == (9 << 16) | (8 << 8) | 7
        # DO_SET_MODE with the table's number; HEARTBEAT and CURRENT_MODE follow
        assert _cmd(c, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, HOVER).result \
            == 0
        assert v.commander.mode == HOVER
        cm = recv(c, ["CURRENT_MODE"], 2.0, lambda m: m.custom_mode == HOVER)
        assert cm is not None and cm.standard_mode == M.MAV_STANDARD_MODE_ALTITUDE_HOLD
        hb = _heartbeat(c, lambda m: m.custom_mode == HOVER)
        assert hb.base_mode & M.MAV_MODE_FLAG_STABILIZE_ENABLED
        assert hb.base_mode & M.MAV_MODE_FLAG_GUIDED_ENABLED
        # ArduCopter's numbers mean nothing to this vehicle; a known but unbuilt mode is refused
        assert _cmd(c, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED,
                    int(CopterMode.LOITER)).result == M.MAV_RESULT_DENIED
        st = recv(c, ["STATUSTEXT"], 2.0, lambda m: "unknown mode 5" in m.text)
        assert st is not None
        assert _cmd(c, M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 43).result \
            == M.MAV_RESULT_DENIED
        assert recv(c, ["STATUSTEXT"], 2.0, lambda m: "UNBUILT" in m.text) is not None
        # DO_SET_STANDARD_MODE maps through the table; SET_MODE too
        assert _cmd(c, M.MAV_CMD_DO_SET_STANDARD_MODE, M.MAV_STANDARD_MODE_LAND).result == 0
        assert v.commander.mode == DROP
        hb = _heartbeat(c, lambda m: m.custom_mode == DROP)
        assert not hb.base_mode & M.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
        assert _cmd(c, M.MAV_CMD_DO_SET_STANDARD_MODE,
                    M.MAV_STANDARD_MODE_POSITION_HOLD).result == M.MAV_RESULT_FAILED
        c.mav.set_mode_send(SYSID, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, STICK)
        assert _heartbeat(c, lambda m: m.custom_mode == STICK) is not None
        assert _cmd(c, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_CURRENT_MODE).result == 0
        cm = recv(c, ["CURRENT_MODE"], 2.0, lambda m: m.custom_mode == STICK)
        assert cm is not None and cm.standard_mode == M.MAV_STANDARD_MODE_NON_STANDARD
        # NAV_LOITER_UNLIM goes to the table's loiter role
        assert _cmd(c, M.MAV_CMD_NAV_LOITER_UNLIM).result == 0
        assert v.commander.mode == HOVER
        c.close()
    finally:
        v.stop()
