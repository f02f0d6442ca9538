"""gcs_scripts.client: the sim clock its waits use, commands and their COMMAND_ACK, modes by name,
and the GUIDED-before-pre-arm order (issue #17 items 1 and 2), against a scripted fake vehicle
on local UDP."""
from __future__ import annotations

import threading
import time

import pytest

from gcs_scripts.client import (ARDUCOPTER_MODES, M, CommandError, SimClock, Vehicle,
                                WaitTimeout, mavutil)
from sitl.testing import free_udp_port

PREARM = M.MAV_SYS_STATUS_PREARM_CHECK


# -- the clock --------------------------------------------------------------------------------
def test_sim_clock_counts_from_the_first_stamp_not_from_boot():
    c = SimClock()
    before = c.stopwatch()
    assert not c.known and before() == 0.0
    c.update(200.0)                      # a vehicle up for 200 s: its first stamped message
    assert c.known and c.boot_s == 200.0
    assert before() == 0.0               # not 200 s: the wait started with no clock
    c.update(200.5)
    assert before() == pytest.approx(0.5)
    after = c.stopwatch()
    c.update(200.4)                      # out of order: ignored
    c.update(201.0)
    assert before() == pytest.approx(1.0) and after() == pytest.approx(0.5)


def test_sim_clock_continues_over_a_reboot():
    c = SimClock()
    c.update(100.0)
    w = c.stopwatch()
    c.update(101.0)
    c.update(0.25, current=True)         # SYSTEM_TIME after a reboot: time_boot_ms starts again
    assert c.reboots == 1 and c.boot_s == 0.25
    assert w() == pytest.approx(1.25)
    c.update(1.25)
    assert w() == pytest.approx(2.25)


def test_sim_clock_ignores_a_message_stamped_long_ago():
    """A re-sent cached sample (stamped 0 or 60 s ago) is no reboot and no jump."""
    c = SimClock()
    c.update(100.0)
    w = c.stopwatch()
    for stale in (0.0, 40.0):
        c.update(stale)
    c.update(100.5)
    assert c.reboots == 0 and c.boot_s == 100.5 and w() == pytest.approx(0.5)


# -- a fake vehicle -------------------------------------------------------------------------------
class FakeVehicle:
    """sysid 1 / compid 1 on udpout to the client's port: HEARTBEAT, SYS_STATUS (pre-arm bit set
    only in GUIDED, as after a landing in LAND), LOCAL_POSITION_NED and SYSTEM_TIME stamped from
    `boot_s` (advancing `rate` sim s per wall s); answers COMMAND_LONG."""

    def __init__(self, port: int, boot_s: float = 200.0, rate: float = 5.0, mode: int = 9,
                 deny_mode_changes: int = 0, modes: dict[str, int] | None = None,
                 drop_from_burst: tuple[int, ...] = ()):
        self.m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1,
                                            source_component=1)
        self.boot_s, self.rate, self.mode = boot_s, rate, mode
        self.deny_mode_changes, self.modes = deny_mode_changes, modes
        self.drop_from_burst = set(drop_from_burst)    # AVAILABLE_MODES indices a burst loses
        self.armed = False
        self.commands: list[tuple[int, list[float]]] = []
        self.stamps = True
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)
        self._t.start()

    def _run(self) -> None:
        t0 = time.monotonic()
        n = 0
        while not self._stop.is_set():
            now_ms = int((self.boot_s + self.rate * (time.monotonic() - t0)) * 1000)
            if n % 5 == 0:
                base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (
                    M.MAV_MODE_FLAG_SAFETY_ARMED if self.armed else 0)
                self.m.mav.heartbeat_send(M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_ARDUPILOTMEGA,
                                          base, self.mode, M.MAV_STATE_STANDBY)
                health = PREARM if self.mode == ARDUCOPTER_MODES["GUIDED"] else 0
                self.m.mav.sys_status_send(0, 0, health, 0, 12000, -1, -1, 0, 0, 0, 0, 0, 0)
            if self.stamps:
                self.m.mav.system_time_send(0, now_ms)
                self.m.mav.local_position_ned_send(now_ms, 0, 0, 0, 0, 0, 0)
            while (msg := self.m.recv_match(blocking=False)) is not None:
                if msg.get_type() == "COMMAND_LONG":
                    self._answer(msg)
            n += 1
            time.sleep(0.01)

    def _answer(self, c) -> None:
        p = [c.param1, c.param2, c.param3, c.param4, c.param5, c.param6, c.param7]
        self.commands.append((c.command, p))
        result = M.MAV_RESULT_ACCEPTED
        if c.command == M.MAV_CMD_DO_SET_MODE:
            if self.deny_mode_changes > 0:
                self.deny_mode_changes -= 1
                result = M.MAV_RESULT_DENIED
            else:
                self.mode = int(p[1])
        elif c.command == M.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = p[0] == 1
        elif (c.command == M.MAV_CMD_REQUEST_MESSAGE
              and int(p[0]) == M.MAVLINK_MSG_ID_AVAILABLE_MODES):
            if self.modes is None:
                result = M.MAV_RESULT_UNSUPPORTED
            else:
                self.m.mav.command_ack_send(c.command, result)
                index = int(p[1])                          # 0: all of them
                for i, (name, num) in enumerate(self.modes.items(), 1):
                    if (index == 0 and i not in self.drop_from_burst) or index == i:
                        self.m.mav.available_modes_send(len(self.modes), i, 0, num, 0,
                                                        name.encode())
                return
        elif c.command == 31999:
            result = M.MAV_RESULT_UNSUPPORTED
        self.m.mav.command_ack_send(c.command, result)

    def close(self) -> None:
        self._stop.set()
        self._t.join(2)
        self.m.close()


@pytest.fixture()
def link():
    made = []

    def make(**kw):
        port = free_udp_port()
        v = Vehicle(f"udpin:127.0.0.1:{port}", wall_timeout=10.0)
        fake = FakeVehicle(port, **kw)
        made.append((v, fake))
        v.connect(timeout=10)
        return v, fake
    yield make
    for v, fake in made:
        fake.close()
        v.close()


def test_sim_wait_does_not_fire_at_once_on_a_vehicle_up_for_longer_than_the_limit(link):
    """Issue #17 item 2: the vehicle has been up 200 s, the wait's limit is 2 s (sim) and no
    time-stamped message has been seen when it starts: it must run ~2 sim s (0.4 wall s at the
    fake's 5x), not fail at once because 200 - 0 > 2."""
    v, fake = link(boot_s=200.0, rate=5.0)
    fake.stamps = False
    v.pump(0.2)
    v.clock = SimClock()                 # nothing stamped seen yet
    fake.stamps = True
    t0 = time.monotonic()
    with pytest.raises(WaitTimeout, match=r"never: not reached within 2 s \(sim\)"):
        v.wait(lambda: False, "never", sim_s=2.0)
    wall = time.monotonic() - t0
    assert wall > 0.3, wall
    assert v.t_sim > 200.0


def test_wall_limit_catches_a_silent_link(link):
    v, fake = link()
    fake.close()
    t0 = time.monotonic()
    with pytest.raises(WaitTimeout, match="link silent"):
        v.wait(lambda: False, "never", sim_s=100.0, wall_s=0.5)
    assert time.monotonic() - t0 < 2.0


def test_commands_named_acks_and_typed_errors(link):
    v, fake = link()
    assert v.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    assert fake.commands[-1] == (M.MAV_CMD_COMPONENT_ARM_DISARM, [1, 0, 0, 0, 0, 0, 0])
    assert v.command_ack(31999).result == M.MAV_RESULT_UNSUPPORTED
    with pytest.raises(CommandError) as e:
        v.command(31999)
    assert e.value.result == M.MAV_RESULT_UNSUPPORTED and e.value.command == 31999
    assert str(e.value) == f"command 31999 answered {M.MAV_RESULT_UNSUPPORTED}, wanted 0"


def test_guided_before_prearm_after_a_landing(link):
    """Issue #17 item 1: in LAND the pre-arm bit is clear until the mode is GUIDED; the client
    switches first (re-asking while the vehicle refuses), then waits for the checks, arms."""
    v, fake = link(mode=ARDUCOPTER_MODES["LAND"], deny_mode_changes=2)
    v.prepare_guided(sim_s=20)
    assert v.mode() == ARDUCOPTER_MODES["GUIDED"] and v.prearm_ok()
    asked = [p for c, p in fake.commands if c == M.MAV_CMD_DO_SET_MODE]
    assert len(asked) == 3 and asked[-1][1] == ARDUCOPTER_MODES["GUIDED"]
    v.arm()
    assert fake.armed


def test_modes_a_burst_lost_are_asked_for_one_by_one(link):
    """A busy shared UDP port (sitl --count N) loses datagrams: the modes missing from the
    burst are requested by index, not left out of the table."""
    v, fake = link(mode=0, modes={"MANUAL": 0, "QHOVER": 18, "GUIDED": 15, "AUTO": 10},
                   drop_from_burst=(2, 3))
    assert v.modes() == {"MANUAL": 0, "QHOVER": 18, "GUIDED": 15, "AUTO": 10}
    asked = [int(p[1]) for c, p in fake.commands
             if c == M.MAV_CMD_REQUEST_MESSAGE and int(p[0]) == M.MAVLINK_MSG_ID_AVAILABLE_MODES]
    assert asked == [0, 2, 3]


def test_mode_names_come_from_the_vehicles_available_modes(link):
    v, fake = link(mode=0, modes={"MANUAL": 0, "QHOVER": 18, "GUIDED": 15})
    assert v.modes() == {"MANUAL": 0, "QHOVER": 18, "GUIDED": 15}
    v.set_mode("qhover")
    assert fake.mode == 18 and v.mode() == 18


def test_mode_names_fall_back_to_the_arducopter_table(link):
    v, fake = link(mode=0)
    assert v.modes()["GUIDED"] == 4 and v.modes()["LAND"] == 9
    v.set_mode("ALT_HOLD")
    assert fake.mode == 2
