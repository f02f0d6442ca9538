"""Mission execution over MAVLink: set current, start, MISSION_CURRENT, MISSION_ITEM_REACHED."""
from __future__ import annotations

import time

from autopilot.vehicle_api import CommandResult, MavResult
from gcs_harness import recv
from test_mission_helpers import mc, mh  # noqa: F401  (fixtures)
from test_mission_helpers import (M, SYSID, payload_u32, sample_fence, sample_mission,
                                  sample_rally, upload)


def _current(c, cond=lambda m: True, timeout=2.0):
    return recv(c, "MISSION_CURRENT", timeout=timeout, cond=cond)


def _ext_ids(m):
    """MISSION_CURRENT extensions after seq/total/state/mode (offset 6)."""
    return payload_u32(m, 6), payload_u32(m, 10), payload_u32(m, 14)


def test_mission_current_contents(mc, mh):
    for t, items in ((0, sample_mission(7)), (1, sample_fence()), (2, sample_rally())):
        assert upload(mc, items, t)[0].type == M.MAV_MISSION_ACCEPTED
    ids = tuple(mh.store.plan_id(t) for t in (0, 1, 2))
    assert all(ids)
    m = _current(mc, cond=lambda m: _ext_ids(m) == ids)
    assert m is not None, "MISSION_CURRENT never carried the plan ids"
    assert m.total == 7 and m.seq == 0                       # ArduPilot: total counts home
    assert m.mission_state == M.MISSION_STATE_NO_MISSION      # the vehicle's word
    assert m.mission_mode == 2                               # not in AUTO: "suspended"
    mh.vehicle.mission_state = M.MISSION_STATE_NOT_STARTED
    m = _current(mc, cond=lambda m: m.mission_state == M.MISSION_STATE_NOT_STARTED)
    assert m is not None and m.total == 7


def test_mission_current_home_only_and_nothing(mc, mh):
    m = _current(mc)
    assert m.total == 1 and _ext_ids(m) == (0, 0, 0)
    mh.vehicle.home = None
    assert _current(mc, cond=lambda m: m.total == 0) is not None


def test_mission_current_sent_at_once_on_change(mc, mh):
    upload(mc, sample_mission(6))
    _current(mc)
    time.sleep(0.05)
    while mc.recv_match(blocking=False) is not None:
        pass
    t0 = time.monotonic()
    mh.vehicle.mission_seq = 3
    mh.vehicle.mission_state = M.MISSION_STATE_ACTIVE
    mh.vehicle.mode = 3
    m = _current(mc, cond=lambda m: m.seq == 3, timeout=1.0)
    assert m is not None and time.monotonic() - t0 < 0.3         # not the 1 Hz stream
    assert m.mission_state == M.MISSION_STATE_ACTIVE and m.mission_mode == 1


def test_mission_set_current_message(mc, mh):
    upload(mc, sample_mission(6))
    mc.mav.mission_set_current_send(SYSID, 1, 4)
    m = _current(mc, cond=lambda m: m.seq == 4, timeout=1.0)
    assert m is not None
    assert ("mission_set_current", 4) in mh.vehicle.calls


def test_mission_set_current_rejected(mc, mh):
    mh.vehicle.set_current_result = CommandResult(MavResult.DENIED, "Mission: no item 40")
    mc.mav.mission_set_current_send(SYSID, 1, 40)
    st = recv(mc, "STATUSTEXT", cond=lambda m: "no item 40" in m.text)
    assert st is not None
    assert _current(mc, cond=lambda m: m.seq == 40, timeout=0.5) is None


def test_do_set_mission_current_command(mc, mh):
    upload(mc, sample_mission(6))
    mc.mav.command_long_send(SYSID, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, 2, 0, 0, 0, 0, 0, 0)
    ack = recv(mc, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_DO_SET_MISSION_CURRENT)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert _current(mc, cond=lambda m: m.seq == 2, timeout=1.0) is not None
    assert ("mission_set_current", 2) in mh.vehicle.calls
    for bad in (float("nan"), -3, 70000, 1.5):
        mc.mav.command_long_send(SYSID, 1, M.MAV_CMD_DO_SET_MISSION_CURRENT, 0, bad, 0, 0, 0, 0,
                                 0, 0)
        ack = recv(mc, "COMMAND_ACK",
                   cond=lambda m: m.command == M.MAV_CMD_DO_SET_MISSION_CURRENT)
        assert ack.result == M.MAV_RESULT_DENIED, bad
    assert len(mh.vehicle.called("mission_set_current")) == 1


def test_mission_start_command(mc, mh):
    upload(mc, sample_mission(6))
    mc.mav.command_long_send(SYSID, 1, M.MAV_CMD_MISSION_START, 0, 1, 4, 0, 0, 0, 0, 0)
    ack = recv(mc, "COMMAND_ACK", cond=lambda m: m.command == M.MAV_CMD_MISSION_START)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert mh.vehicle.called("mission_start") == [("mission_start", 1, 4)]
    m = _current(mc, cond=lambda m: m.mission_state == M.MISSION_STATE_ACTIVE, timeout=1.0)
    assert m is not None and m.mission_mode == 1


def test_item_reached_forwarded(mc, mh):
    upload(mc, sample_mission(6))
    mh.vehicle.reach(1, 2, 3)
    got = []
    deadline = time.monotonic() + 2
    while len(got) < 3 and time.monotonic() < deadline:
        m = mc.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.1)
        if m is not None:
            got.append(m.seq)
    assert got == [1, 2, 3]
    assert mc.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.2) is None


def test_capabilities_advertise_fence_and_rally(mc, mh):
    mc.mav.command_long_send(SYSID, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                             M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    av = recv(mc, "AUTOPILOT_VERSION")
    for bit in (M.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE, M.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY,
                M.MAV_PROTOCOL_CAPABILITY_MISSION_INT, M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT):
        assert av.capabilities & bit


def test_missions_persist_in_the_store(mc, mh, tmp_path):
    from autopilot.mission.store import MissionStore
    upload(mc, sample_fence(), 1)
    again = MissionStore(tmp_path / "missions")
    assert again.items(1) == mh.store.items(1) and again.plan_id(1) == mh.store.plan_id(1)
