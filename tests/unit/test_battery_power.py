"""Issue #11 item 5 (power): the motors' electrical power drains the battery and reaches
BATTERY_STATUS / SYS_STATUS, so hover and cruise consumption are measurable over MAVLink.

In hover the rotors' electrical power is momentum theory's ideal T^1.5 / sqrt(2 rho A) per rotor
over the figure of merit FM = b^1.5 / (d sqrt(2 rho A)) the rotor model implies and the motor+ESC
efficiency; the autopilot integrates the measured V and I into consumed mAh and energy."""
from __future__ import annotations

import math

import pytest

from autopilot.app.offline import OfflineLoop
from autopilot.mavlink import telemetry as T
from simbridge.environment import atmosphere
from sitl.airframe import load_airframe
from sitl.geometry import G


def test_hover_power_energy_and_charge_reach_battery_status():
    af = load_airframe("tiltrotor")
    L = OfflineLoop(af)
    L.run_for(0.5)                          # pre-arm checks settle
    L.guided_takeoff(3.0, 4.0)
    c = L.commander
    e0, q0 = c._energy_j, c._consumed_mah
    dt = 1.0 / L.ap.frame_rate
    acc = {"vi": 0.0, "i": 0.0, "n": 0}

    def each(f, _):
        acc["vi"] += f.battery_voltage_v * f.battery_current_a * dt
        acc["i"] += f.battery_current_a * dt
        acc["n"] += 1
    f = L.run_for(2.0, each)
    # energy = integral of V I dt, charge = integral of I dt, both from the frames the autopilot saw
    assert c._energy_j - e0 == pytest.approx(acc["vi"], rel=1e-9)
    assert c._consumed_mah - q0 == pytest.approx(acc["i"] / 3.6, rel=1e-9)
    # mean electrical power of the rotors against the closed form at thrust = weight
    m = af.rotors[0].model
    rho = atmosphere.density(L.sim.home.alt_amsl_m - f.pos_ned_m[2])
    area = math.pi * m.radius_m ** 2
    fm = m.thrust_coeff_b ** 1.5 / (m.drag_coeff_d * math.sqrt(2 * rho * area))
    assert fm == pytest.approx(0.60, abs=0.01)             # the YAML's figure of merit
    t = af.mass_kg * G / 4
    want = 4 * t * math.sqrt(t / (2 * rho * area)) / (fm * af.battery.motor_efficiency)
    mean_v = acc["vi"] / acc["i"]
    p_rotors = acc["vi"] / 2.0 - mean_v * af.battery.avionics_current_a
    assert p_rotors == pytest.approx(want, rel=0.03)          # 370 W (the hover thrust wanders)
    # what a ground station reads
    st = c.status()
    b = T.battery_status(st, T.Identity(1, 2))
    assert b.energy_consumed == round(c._energy_j / 100.0)
    assert b.current_consumed == round(c._consumed_mah)
    assert b.current_battery == round(f.battery_current_a * 100)
    cap = float(L.ap.params["BATT_CAPACITY"])
    assert b.battery_remaining == int(100 * (1 - c._consumed_mah / cap))
    assert T.sys_status(st, T.Identity(1, 2)).current_battery == b.current_battery
    L.close()
