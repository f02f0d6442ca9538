"""simbridge's state line read by ArduPilot's own JSON parser (libraries/SITL/SIM_JSON.cpp).

ArduPilot does not parse JSON: for each (section, key) of its keytable it takes the FIRST
occurrence of the section's name anywhere in the line (`strstr`), then the first occurrence of
the key after it, skips `key":` and reads the value with atof/sscanf. Our line repeats names
(`imu`, `gyro`, `airspeed`, ... inside `sensors`), so ArduPilot reads the right values only if
the top-level keys it wants come before `sensors`. This test ports that parser and pins the
order for every airframe: each value ArduPilot reads must be the top-level one.
"""
from __future__ import annotations

import re

import pytest

from sitl.airframe import available_airframes, load_airframe
from sitl.jsonlink import encode_state
from simbridge.simulator import Simulator

# SIM_JSON.h keytable (ArduPilot 4.6/4.7): section, key, type, required. Types: d (double),
# v3 (vector), q (quaternion [w, x, y, z]), f (float), b (bool)
KEYTABLE = [
    ("", "timestamp", "d", True), ("", "latitude", "d", False), ("", "longitude", "d", False),
    ("", "altitude", "d", False), ("imu", "gyro", "v3", True), ("imu", "accel_body", "v3", True),
    ("", "position", "v3", False), ("", "attitude", "v3", False), ("", "quaternion", "q", False),
    ("", "velocity", "v3", True),
    *[("", f"rng_{i}", "f", False) for i in range(1, 7)],
    ("", "velocity_wind", "v3", False), ("windvane", "direction", "f", False),
    ("windvane", "speed", "f", False), ("", "airspeed", "f", False),
    ("", "no_time_sync", "b", False), ("", "no_lockstep", "b", False),
    *[("rc", f"rc_{i}", "f", False) for i in range(1, 13)],
    ("battery", "voltage", "f", False), ("battery", "current", "f", False),
]

_NUM = r"\s*([-+0-9.eEnaNinf]+)\s*"


def ardupilot_parse(line: str) -> dict:
    """What JSON::parse_sensors reads: {(section, key): value}; a required key missing -> {}."""
    got = {}
    for section, key, kind, required in KEYTABLE:
        p = line.find(section)                  # strstr(json, section); "" -> the start
        if p < 0:
            if required:
                return {}
            continue
        p = line.find(key, p + len(section) + 1)
        if p < 0:
            if required:
                return {}
            continue
        rest = line[p + len(key) + 2:]          # skip `key":`
        if kind in ("v3", "q"):
            n = 3 if kind == "v3" else 4
            m = re.match(r"\[" + ",".join([_NUM] * n) + r"\]", rest)     # sscanf "[%f, %f, %f]"
            got[(section, key)] = tuple(float(x) for x in m.groups()) if m else "unparsed"
        elif kind == "b":
            got[(section, key)] = rest.startswith("true")
        else:
            m = re.match(r"\s*[-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?", rest)  # atof: 0 if no number
            got[(section, key)] = float(m.group()) if m else 0.0
    return got


def _lines(name: str, frames: int = 60):
    """State lines of a vehicle spinning its rotors near hover on the ground (GPS, baro, mag and
    component sensors all sample within 60 frames at 250 Hz)."""
    sim = Simulator(load_airframe(name))
    pwm = [1400.0] * 16
    for _ in range(frames):
        state = sim.step_frame(pwm, 250)
        state["frame_count"] = 1
        yield state, encode_state(state).decode().strip()


# one airframe per kind of extra key a component adds (rpm, servos, joints, the pitot's
# airspeed); os4x is the one a real ArduCopter flies (docs/link.md)
AIRFRAMES = [n for n in ("os4x", "biotetra", "hexarm", "tiltrotor") if n in available_airframes()]


@pytest.mark.parametrize("name", AIRFRAMES)
def test_ardupilot_reads_the_top_level_values(name):
    seen_sensors: set[str] = set()
    for state, line in _lines(name):
        seen_sensors |= set(state["sensors"])
        got = ardupilot_parse(line)
        assert got, f"{name}: a required key is missing for ArduPilot: {line[:200]}"
        assert got[("", "timestamp")] == state["timestamp"]
        assert got[("imu", "gyro")] == pytest.approx(state["imu"]["gyro"], abs=0, rel=1e-15)
        assert got[("imu", "accel_body")] == pytest.approx(state["imu"]["accel_body"], rel=1e-15)
        assert got[("", "position")] == pytest.approx(state["position"], rel=1e-15)
        assert got[("", "velocity")] == pytest.approx(state["velocity"], rel=1e-15)
        assert got[("", "quaternion")] == pytest.approx(state["quaternion"], rel=1e-15)
        assert got[("battery", "voltage")] == pytest.approx(state["battery"]["voltage"])
        assert got[("battery", "current")] == pytest.approx(state["battery"]["current"])
        if "airspeed" in state:                 # ArduPilot's optional scalar (a pitot)
            assert got[("", "airspeed")] == pytest.approx(state["airspeed"])
        # what we do not send must not be read from something else (e.g. `sensors.gps.alt...`)
        for (section, key), v in got.items():
            if section == "" and key not in state:
                pytest.fail(f"{name}: ArduPilot reads {key!r} = {v!r}, which we never send")
        # the order itself: ArduPilot's keys before the `sensors` object that repeats names
        keys = list(state)
        for k in ("timestamp", "imu", "position", "velocity", "quaternion", "battery"):
            assert keys.index(k) < keys.index("sensors"), (name, keys)
        assert keys[-1] == "sensors", (name, keys)
    assert {"imu", "baro", "mag", "gps"} <= seen_sensors, (name, seen_sensors)
