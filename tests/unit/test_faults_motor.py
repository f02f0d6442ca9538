"""Motor failure faults (simbridge/faults.py "motor" section, docs/faults.md)."""
from __future__ import annotations

import subprocess
import sys

import pytest

from sitl.airframe import load_airframe
from sitl.jsonlink import encode_state
from simbridge.cli import parse_args
from simbridge.faults import FaultError, FaultState, parse_fault_arg
from simbridge.simulator import Simulator


def test_motor_spec_accumulates_and_clears():
    f = FaultState(n_motors=4)
    assert f.motor is None and f.to_dict()["motor"] == {"off": [], "count": 4}
    f.apply({"motor": {"instance": 2, "mode": "off"}}, 1.0)
    f.apply({"motor": {"instance": 4, "mode": "off"}}, 2.0)
    assert f.motor == {2, 4} and f.motor_off_index() == (1, 3) and f.active() == ["motor"]
    f.apply({"motor": {"instance": 2, "mode": "ok"}}, 3.0)
    assert f.to_dict()["motor"]["off"] == [4]
    f.apply({"motor": {"mode": "off"}}, 4.0)                 # instance omitted = 0 = all
    assert f.to_dict()["motor"]["off"] == [1, 2, 3, 4]
    f.apply({"motor": {"instance": 0, "mode": "ok"}}, 5.0)
    assert f.motor is None and f.active() == []
    f.apply({"motor": {"instance": 1, "mode": "off"}, "gps": {"mode": "lost"}}, 6.0)
    f.apply({"motor": {"clear": True}}, 7.0)
    assert f.motor is None and f.active() == ["gps"]
    f.apply({"motor": {"instance": 3, "mode": "off"}}, 8.0)
    f.apply({"clear": True}, 9.0)
    assert f.motor is None and f.active() == []
    encode_state(f.to_dict())


@pytest.mark.parametrize("spec, word", [
    ({"motor": {"instance": 5, "mode": "off"}}, "motor.instance"),
    ({"motor": {"instance": -1, "mode": "off"}}, "motor.instance"),
    ({"motor": {"instance": 1.5, "mode": "off"}}, "integer"),
    ({"motor": {"instance": True, "mode": "off"}}, "motor.instance"),
    ({"motor": {"instance": 1, "mode": "broken"}}, "motor.mode"),
    ({"motor": {"instance": 1}}, "needs a 'mode'"),
    ({"motor": {"instance": 1, "mode": "off", "speed": 0}}, "motor.speed"),
    ({"motor": "off"}, "motor")])
def test_invalid_motor_specs_change_nothing(spec, word):
    f = FaultState(n_motors=4)
    f.apply({"motor": {"instance": 1, "mode": "off"}}, 0.0)
    before = f.to_dict()
    with pytest.raises(FaultError, match=word):
        f.apply(spec, 1.0)
    assert f.to_dict() == before


def test_command_line_grammar():
    assert parse_fault_arg("motor.off=2@10") == (10.0, {"motor": {"instance": 2, "mode": "off"}})
    assert parse_fault_arg("motor.ok=0@20") == (20.0, {"motor": {"instance": 0, "mode": "ok"}})
    assert parse_fault_arg("motor.mode=off@3") == (3.0, {"motor": {"mode": "off"}})
    assert parse_fault_arg("motor.clear@4") == (4.0, {"motor": {"clear": True}})
    with pytest.raises(FaultError, match="motor.instance"):
        parse_fault_arg("motor.off=99@1")
    a = parse_args(["--fault", "motor.off=1@5", "--fault", "motor.ok=1@6"])
    assert [t for t, _ in a.fault] == [5.0, 6.0]


def test_scheduled_motor_fault_and_vehicle_bound():
    sim = Simulator(load_airframe("os4"))
    with pytest.raises(FaultError, match="motor.instance"):
        sim.faults.add_scheduled(1.0, {"motor": {"instance": 5, "mode": "off"}})
    sim.faults.add_scheduled(0.2, {"motor": {"instance": 3, "mode": "off"}})
    for _ in range(150):                                  # 0.4 s after the fault
        s = sim.step_frame([1500.0] * 4, 250)
    assert s["rpm"][2] < 1e-3 * s["rpm"][0] and sim.faults.to_dict()["motor"]["off"] == [3]


def test_cli_rejects_a_motor_the_vehicle_does_not_have():
    r = subprocess.run([sys.executable, "-m", "simbridge", "--airframe", "os4", "--port", "0",
                        "--fault", "motor.off=5@1"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "motor.instance" in lines[0], r.stderr
