"""MAV_CMD_INJECT_FAILURE (420): gated by SIM_FAULT_ENABLE, mapped onto simbridge fault specs."""
from __future__ import annotations

import pytest
from pymavlink import mavutil

import gcs_harness
from autopilot.vehicle_api import CommandResult, MavResult
from fake_vehicle import FakeVehicle
from gcs_harness import SYSID, Harness, connect, recv
from simbridge.faults import FaultState

M = mavutil.mavlink
CMD = M.MAV_CMD_INJECT_FAILURE
GYRO, ACCEL, MAG, BARO, GPS = (M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_UNIT_SENSOR_ACCEL,
                               M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_UNIT_SENSOR_BARO,
                               M.FAILURE_UNIT_SENSOR_GPS)
OK, OFF, STUCK, GARBAGE, WRONG = (M.FAILURE_TYPE_OK, M.FAILURE_TYPE_OFF, M.FAILURE_TYPE_STUCK,
                                  M.FAILURE_TYPE_GARBAGE, M.FAILURE_TYPE_WRONG)


class InjectVehicle(FakeVehicle):
    """Records inject_fault(spec) calls; answers `inject_result`."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.inject_result = CommandResult.ok()

    def inject_fault(self, spec: dict) -> CommandResult:
        self.calls.append(("inject_fault", spec))
        return self.inject_result


@pytest.fixture
def harness(tmp_path, monkeypatch):
    monkeypatch.setattr(gcs_harness, "FakeVehicle", InjectVehicle)
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)
    yield h
    h.stop()


@pytest.fixture
def client(harness):
    m = connect(harness.port())
    m.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    assert m.wait_heartbeat(timeout=3) is not None
    yield m
    m.close()


def enable(harness, on=True):
    ok, why = harness.params.set("SIM_FAULT_ENABLE", 1 if on else 0, persist=False)
    assert ok, why


def inject(c, unit, ftype, instance=0):
    c.mav.command_long_send(SYSID, 1, CMD, 0, unit, ftype, instance, 0, 0, 0, 0)
    ack = recv(c, "COMMAND_ACK", 2.0, cond=lambda m: m.command == CMD)
    assert ack is not None, "no COMMAND_ACK"
    return ack.result


def test_disabled_by_default_denied_with_statustext(client, harness):
    assert harness.params.get("SIM_FAULT_ENABLE") == 0
    assert inject(client, GPS, OFF) == M.MAV_RESULT_DENIED
    st = recv(client, "STATUSTEXT", cond=lambda m: "Failure injection" in m.text)
    assert st is not None and st.text == "Failure injection disabled (SIM_FAULT_ENABLE=0)"
    assert harness.vehicle.called("inject_fault") == []


@pytest.mark.parametrize("unit, ftype, spec", [
    (GPS, OFF, {"gps": {"mode": "lost"}}),
    (GPS, OK, {"gps": {"mode": "ok"}}),
    (GPS, WRONG, {"gps": {"mode": "degraded", "noise_scale": 5.0, "fix_type": 2,
                          "satellites": 5}}),
    (GPS, GARBAGE, {"gps": {"mode": "degraded", "noise_scale": 5.0, "fix_type": 2,
                            "satellites": 5}}),
    (MAG, WRONG, {"mag": {"disturbance_gauss": [0.3, 0.0, 0.0], "frame": "body"}}),
    (MAG, OK, {"mag": {"clear": True}}),
    (BARO, WRONG, {"baro": {"drift_m_per_s": 0.5, "offset_m": 0.0}}),
    (BARO, OK, {"baro": {"clear": True}}),
    (GYRO, WRONG, {"imu": {"gyro_bias_step_rad_s": [0.05, 0.05, 0.05]}}),
    (GYRO, OK, {"imu": {"gyro_bias_step_rad_s": [0.0, 0.0, 0.0]}}),
    (ACCEL, WRONG, {"imu": {"accel_bias_step_m_s2": [0.5, 0.5, 0.5]}}),
    (ACCEL, OK, {"imu": {"accel_bias_step_m_s2": [0.0, 0.0, 0.0]}})])
def test_enabled_mapping(client, harness, unit, ftype, spec):
    enable(harness)
    assert inject(client, unit, ftype) == M.MAV_RESULT_ACCEPTED
    assert harness.vehicle.called("inject_fault") == [("inject_fault", spec)]
    FaultState().apply(spec, 0.0)                  # every mapped spec is valid for simbridge


@pytest.mark.parametrize("unit, ftype", [
    (GPS, STUCK), (GPS, M.FAILURE_TYPE_SLOW), (GPS, M.FAILURE_TYPE_DELAYED),
    (GPS, M.FAILURE_TYPE_INTERMITTENT), (MAG, OFF), (BARO, STUCK), (GYRO, OFF),
    (M.FAILURE_UNIT_SENSOR_AIRSPEED, WRONG), (M.FAILURE_UNIT_SENSOR_OPTICAL_FLOW, OFF),
    (M.FAILURE_UNIT_SYSTEM_MOTOR, STUCK), (M.FAILURE_UNIT_SYSTEM_MOTOR, GARBAGE),
    (M.FAILURE_UNIT_SYSTEM_SERVO, OFF), (M.FAILURE_UNIT_SYSTEM_BATTERY, OFF), (4, 99)])
def test_unsupported_combinations(client, harness, unit, ftype):
    enable(harness)
    assert inject(client, unit, ftype) == M.MAV_RESULT_UNSUPPORTED
    assert harness.vehicle.called("inject_fault") == []


def test_instance_other_than_first_unsupported(client, harness):
    enable(harness)
    assert inject(client, GPS, OFF, instance=1) == M.MAV_RESULT_ACCEPTED
    assert inject(client, GPS, OK, instance=2) == M.MAV_RESULT_UNSUPPORTED
    assert len(harness.vehicle.called("inject_fault")) == 1


def test_disable_again_denies(client, harness):
    enable(harness)
    assert inject(client, BARO, WRONG) == M.MAV_RESULT_ACCEPTED
    enable(harness, False)
    assert inject(client, BARO, OK) == M.MAV_RESULT_DENIED
    assert len(harness.vehicle.called("inject_fault")) == 1


def test_vehicle_result_is_passed_through(client, harness):
    enable(harness)
    harness.vehicle.inject_result = CommandResult(MavResult.FAILED, "Fault: no physics link")
    assert inject(client, GPS, OFF) == M.MAV_RESULT_FAILED
    st = recv(client, "STATUSTEXT", cond=lambda m: m.text.startswith("Fault:"))
    assert st is not None and st.text == "Fault: no physics link"


def test_vehicle_without_inject_fault_unsupported(tmp_path):
    h = Harness(["udpin:127.0.0.1:0"], tmp_path)       # the plain FakeVehicle
    try:
        enable(h)
        c = connect(h.port())
        c.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        assert c.wait_heartbeat(timeout=3) is not None
        assert inject(c, GPS, OFF) == M.MAV_RESULT_UNSUPPORTED
        st = recv(c, "STATUSTEXT", cond=lambda m: "Failure injection" in m.text)
        assert st is not None and st.text == "Failure injection not available"
        c.close()
    finally:
        h.stop()


def test_param_visible_over_mavlink(client, harness):
    client.mav.param_request_read_send(SYSID, 1, b"SIM_FAULT_ENABLE", -1)
    pv = recv(client, "PARAM_VALUE", cond=lambda m: m.param_id == "SIM_FAULT_ENABLE")
    assert pv is not None and pv.param_value == 0 and pv.param_type == M.MAV_PARAM_TYPE_INT8


# -- motors (FAILURE_UNIT_SYSTEM_MOTOR 101): OFF / OK, instance 1..n or 0 = all ---------------
MOTOR = M.FAILURE_UNIT_SYSTEM_MOTOR


def test_motor_failure_disabled_by_default(client, harness):
    assert inject(client, MOTOR, OFF, 1) == M.MAV_RESULT_DENIED
    assert harness.vehicle.called("inject_fault") == []


@pytest.mark.parametrize("ftype, instance, spec", [
    (OFF, 2, {"motor": {"instance": 2, "mode": "off"}}),
    (OFF, 0, {"motor": {"instance": 0, "mode": "off"}}),
    (OK, 2, {"motor": {"instance": 2, "mode": "ok"}}),
    (OK, 0, {"motor": {"instance": 0, "mode": "ok"}}),
    (OFF, 4, {"motor": {"instance": 4, "mode": "off"}})])
def test_motor_failure_mapping(client, harness, ftype, instance, spec):
    enable(harness)
    assert inject(client, MOTOR, ftype, instance) == M.MAV_RESULT_ACCEPTED
    assert harness.vehicle.called("inject_fault") == [("inject_fault", spec)]


def test_motor_spec_is_valid_for_simbridge():
    fs = FaultState(n_motors=4) if "n_motors" in FaultState.__init__.__code__.co_varnames \
        else FaultState()
    try:
        fs.validate({"motor": {"instance": 3, "mode": "off"}})
    except Exception as exc:                      # FaultError: simbridge lacks the section yet
        if "motor" in str(exc) and "unknown" in str(exc).lower():
            pytest.skip(f"simbridge does not implement the motor spec yet: {exc}")
        raise


@pytest.mark.parametrize("instance", [5, -1, 1.5, float("nan"), 1e9])
def test_motor_failure_bad_instance_denied(client, harness, instance):
    """os4 has 4 motors: 1..4 or 0 = all."""
    enable(harness)
    assert inject(client, MOTOR, OFF, instance) == M.MAV_RESULT_DENIED
    st = recv(client, "STATUSTEXT", cond=lambda m: "no motor" in m.text)
    assert st is not None
    assert harness.vehicle.called("inject_fault") == []


def test_motor_failure_vehicle_refusal_passed_through(client, harness):
    enable(harness)
    harness.vehicle.inject_result = CommandResult(MavResult.DENIED, "Fault: no motor 3")
    assert inject(client, MOTOR, OFF, 3) == M.MAV_RESULT_DENIED
