"""Flight modes as classes and the mode table (issue #9 item 4).

- every mode of the ArduCopter table can be entered from a hover and flown, each step giving a
  finite Setpoint of this step's time (full-attitude vehicles: with q_ned_frd);
- the table is consistent: one class per number, roles name real modes, standard modes unique;
- ArduCopter's numbers are written down only in the copter table (the grep);
- parameters reach the modes as SI configs, rebuilt when a parameter changes.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from autopilot.commander.config import ModeConfig
from autopilot.commander.mode_table import StandardMode
from autopilot.commander.modes.base import Mode
from autopilot.commander.vehicles import TABLES, mode_table_for
from autopilot.commander.vehicles.copter import COPTER_TABLE, CopterMode
from autopilot.mission.items import FRAME_GLOBAL_RELATIVE_ALT_INT, MissionItem
from autopilot.types import Setpoint, SetpointKind
from autopilot.vehicle_api import MavResult
from sitl.airframe import load_airframe
from sitl.geo import ned_to_geodetic
from tests.unit.test_commander_full_pose import DT, Kinematic

REPO = Path(__file__).resolve().parents[2]


def _finite_setpoint(sp: Setpoint) -> bool:
    vals = [sp.time_s, sp.roll_rad, sp.pitch_rad, sp.yaw_rad, sp.yaw_rate_rad_s, sp.thrust_norm,
            *sp.pos_ned_m, *sp.vel_ned_m_s, *sp.accel_ned_m_s2]
    if sp.q_ned_frd is not None:
        vals += list(sp.q_ned_frd)
    return all(math.isfinite(v) for v in vals)


def _upload_square(k: Kinematic) -> None:
    """A plan: home, take-off, two waypoints, RTL."""
    def wp(seq, cmd, n, e, alt):
        lat, lon, _ = ned_to_geodetic(k.c.origin, n, e, 0.0)
        return MissionItem(seq, FRAME_GLOBAL_RELATIVE_ALT_INT, cmd, 0, 1, 0.0, 0.0, 0.0, math.nan,
                           int(lat * 1e7), int(lon * 1e7), alt)
    items = [wp(0, 16, 0, 0, 0), wp(1, 22, 0, 0, 5), wp(2, 16, 4, 0, 5), wp(3, 16, 4, 4, 5),
             wp(4, 20, 0, 0, 0)]
    k.missions.replace(0, items)


def test_copter_table_is_selected_by_the_airframe_vehicle():
    af = load_airframe("os4")
    assert af.vehicle == "copter"
    assert mode_table_for(af.vehicle) is COPTER_TABLE
    with pytest.raises(ValueError, match="copter"):
        mode_table_for("submarine")
    assert set(TABLES) == {"copter"}


def test_table_is_consistent():
    t = COPTER_TABLE
    numbers = [e.number for e in t.entries]
    assert len(numbers) == len(set(numbers))
    assert all(issubclass(e.behaviour, Mode) for e in t.entries)
    for role in ("boot", "guided", "auto", "rtl", "land", "loiter", "alt_hold"):
        assert t.entry(getattr(t.roles, role)) is not None, role
    std = [e.standard for e in t.entries if e.standard != StandardMode.NON_STANDARD]
    assert len(std) == len(set(std))
    assert t.from_standard(StandardMode.POSITION_HOLD) == CopterMode.LOITER
    # every implemented mode is ArduCopter's number and name
    for e in t.entries:
        assert CopterMode(e.number).name == e.name
    assert t.is_known(CopterMode.ACRO) and t.entry(CopterMode.ACRO) is None


@pytest.mark.parametrize("airframe", ["os4", "biotetra"])
@pytest.mark.parametrize("number", [e.number for e in COPTER_TABLE.entries],
                         ids=[e.name for e in COPTER_TABLE.entries])
def test_every_mode_enters_and_flies(airframe, number):
    k = Kinematic(airframe)
    _upload_square(k)
    k.hover(5.0)
    c = k.c
    r = c.set_mode(number)
    assert r.result == MavResult.ACCEPTED, r.reason
    assert c.mode == number and type(c._mode_obj) is COPTER_TABLE.entry(number).behaviour
    assert any(m == f"Mode {COPTER_TABLE.name(number)}" for _, m in c.messages)
    for _ in range(int(3.0 / DT)):
        sp = k.step()
        assert isinstance(sp, Setpoint)
        assert sp.time_s == pytest.approx(k.t)
        assert _finite_setpoint(sp)
        assert (sp.q_ned_frd is not None) == c.caps.full_attitude
    if number in (CopterMode.LAND, CopterMode.RTL, CopterMode.AUTO):
        assert sp.kind != SetpointKind.IDLE or not c.armed
    else:
        assert c.armed and not c.landed          # the hover modes keep flying
        assert sp.kind in (SetpointKind.POSITION, SetpointKind.ATTITUDE_ALT,
                           SetpointKind.ATTITUDE)


def test_mode_state_lives_in_the_mode_object():
    k = Kinematic("os4").hover(5.0)
    c = k.c
    assert c.set_mode(CopterMode.LOITER).result == 0
    loiter = c._mode_obj
    c.manual_control(0.8, 0.0, 0.5, 0.0)
    k.step(50)
    assert loiter.moving
    c.manual_control(0.0, 0.0, 0.5, 0.0)
    k.step(1)
    assert not loiter.moving
    assert not hasattr(c, "_loiter_moving")


def test_parameters_are_converted_once_and_rebuilt_on_change():
    k = Kinematic("os4")
    c = k.c
    cfg = c.cfg
    assert cfg == ModeConfig.from_params(k.params)
    assert cfg.wpnav_speed_m_s == pytest.approx(k.params["WPNAV_SPEED"] / 100.0)
    assert cfg.angle_max_rad == pytest.approx(math.radians(k.params["ANGLE_MAX"] / 100.0))
    assert cfg.rtl_loiter_time_s == pytest.approx(k.params["RTL_LOIT_TIME"] / 1000.0)
    k.step(5)
    assert c.cfg is cfg                                 # not rebuilt per step
    ok, _ = k.params.set("WPNAV_SPEED", 800.0, persist=False)
    assert ok and c.cfg is not cfg and c.cfg.wpnav_speed_m_s == pytest.approx(8.0)
    assert c.ctx.cfg is c.cfg and c.ctx.limits().speed_xy == pytest.approx(8.0)


# -- the grep: mode numbers only in the tables ---------------------------------------------------
_PATTERNS = (
    re.compile(r"\bCopterMode\b"),
    re.compile(r"\b(custom_mode|mode)\s*(==|!=)\s*\d"),
    re.compile(r"\bset_mode\(\s*\d"),
)
# the one re-export of CopterMode for callers that name ArduCopter modes (no number in it)
_ALLOWED = {("autopilot/vehicle_api.py", 'if name == "CopterMode":'),
            ("autopilot/vehicle_api.py", "from autopilot.commander.vehicles.copter import CopterMode"),
            ("autopilot/vehicle_api.py", "return CopterMode"),
            ("autopilot/vehicle_api.py", '"""`CopterMode` is defined by the copter mode table '
                                         "(autopilot/commander/vehicles/copter.py)"),
            # a log column's description text (flight_log.FIELDS, mirrored in docs/logs.md)
            ("autopilot/logs/flight_log.py", '("mode", "u1", 1, "", "", (), "ArduCopter '
                                             'custom_mode number (CopterMode)"),')}


def test_no_mode_numbers_outside_the_mode_tables():
    hits = []
    for path in sorted((REPO / "autopilot").rglob("*.py")):
        rel = path.relative_to(REPO).as_posix()
        if rel.startswith("autopilot/commander/vehicles/"):
            continue
        for i, line in enumerate(path.read_text().splitlines(), 1):
            if any(p.search(line) for p in _PATTERNS) and (rel, line.strip()) not in _ALLOWED:
                hits.append(f"{rel}:{i}: {line.strip()}")
    assert hits == []
