"""Flight log: schema, write/read round trip, per-frame cost, robustness."""
from __future__ import annotations

import json
import math
import os
import stat
import time

import numpy as np
import pytest

from autopilot.logs import FIELDS, RECORD_DTYPE, FlightLog, SensorLog, open_logs, read_flight_log
from autopilot.logs.flight_log import STRUCT_FORMAT, export_csv
from autopilot.types import (ActuatorCommand, AllocatorStatus, Estimate, SensorFrame, Setpoint,
                             SetpointKind, Wrench)


def _objs(i: int = 0, n_rotors: int = 4):
    t = i / 250
    fr = SensorFrame(time_s=t, frame_count=i, gyro_true_frd_rad_s=(0.1, 0.2, 0.3),
                     accel_true_frd_m_s2=(0, 0, -9.8), pos_ned_m=(1.0 + t, 2.0, -3.0),
                     vel_ned_m_s=(0.5, 0.0, -0.1), q_ned_frd=(1.0, 0.0, 0.0, 0.0),
                     gyro_frd_rad_s=(0.1, 0.2, 0.3), accel_frd_m_s2=(0, 0, -9.8))
    est = Estimate(t, (1.1 + t, 2.1, -3.1), (0.4, 0.1, -0.2), (0.9, 0.1, 0.0, 0.0),
                   (0.11, 0.21, 0.31), (0.0, 0.0, 0.5), True, False)
    sp = Setpoint(t, SetpointKind.POSITION, pos_ned_m=(1.0, 2.0, -3.0), yaw_rad=0.5,
                  use_position_z=False)
    w = Wrench(t, (0.0, 0.0, -14.7), (0.01, -0.02, 0.003))
    out = ActuatorCommand(t, tuple(400.0 + k for k in range(n_rotors)),
                          tuple(1600.0 + k for k in range(n_rotors)))
    st = AllocatorStatus(t, saturated=bool(i % 2), wrench_achieved=(1, 1, 0.9, 1, 1, 0.5))
    return fr, est, sp, w, out, st


class _Sigma:
    def report(self):
        return {"sigma": {"pos": (0.1, 0.2, 0.3), "vel": (0.01, 0.02, 0.03),
                          "att": (0.001, 0.002, 0.003)}}


def test_schema_matches_struct_and_dtype():
    assert RECORD_DTYPE.itemsize == __import__("struct").calcsize(STRUCT_FORMAT)
    assert [f[0] for f in FIELDS] == list(RECORD_DTYPE.names)
    for name, dt, n, unit, frame, comp, desc in FIELDS:
        assert desc and (n == 1 or len(comp) == n), name


def test_write_read_round_trip(tmp_path):
    p = tmp_path / "001.flight"
    log = FlightLog(p, capacity=7, meta={"airframe": "os4"})    # several chunks
    for i in range(20):
        log.frame(*_objs(i), mode=4, armed=True, att_target=(0.1, -0.1, 0.5),
                  estimator=_Sigma() if i >= 10 else None)
    log.frame(*_objs(20, n_rotors=20), mode=5, armed=False)      # > 16 channels: truncated
    log.close()
    h, r = read_flight_log(p)
    first = p.read_bytes().split(b"\n", 1)[0]
    assert json.loads(first) == h
    assert h["format"] == "pysitl-flight-log" and h["meta"]["airframe"] == "os4"
    assert h["record_size"] == RECORD_DTYPE.itemsize
    assert {f["name"]: f["unit"] for f in h["fields"]}["true_pos"] == "m"
    assert len(r) == 21
    assert r["time_s"][5] == 5 / 250 and r["frame_count"][5] == 5
    fr, est, sp, w, out, st = _objs(5)
    assert tuple(r["true_pos"][5]) == fr.pos_ned_m
    assert tuple(r["true_omega"][5]) == fr.gyro_true_frd_rad_s
    assert tuple(r["est_pos"][5]) == est.pos_ned_m and tuple(r["est_q"][5]) == est.q_ned_frd
    assert tuple(r["est_omega"][5]) == est.omega_frd_rad_s
    assert r["est_valid_att"][5] and not r["est_valid_pos"][5]
    assert np.isnan(r["sigma_pos"][5]).all()
    assert r["sigma_pos"][15] == pytest.approx([0.1, 0.2, 0.3])
    assert r["sigma_att"][15] == pytest.approx([0.001, 0.002, 0.003])
    assert r["sp_kind"][5] == 3 and r["sp_yaw"][5] == 0.5
    assert r["sp_use_pos_xy"][5] and not r["sp_use_pos_z"][5]
    assert tuple(r["att_target"][5]) == (0.1, -0.1, 0.5)
    assert tuple(r["torque"][5]) == w.torque_frd_nm
    assert list(r["rotor_speed"][5][:4]) == [400, 401, 402, 403]
    assert np.isnan(r["rotor_speed"][5][4:]).all() and np.isnan(r["pwm"][5][4:]).all()
    assert list(r["pwm"][20]) == [1600 + k for k in range(16)]
    assert r["saturated"].tolist()[:3] == [False, True, False]
    assert r["wrench_achieved"][5][5] == 0.5
    assert r["mode"][5] == 4 and r["armed"][5] and not r["armed"][20]
    # readable with numpy alone from the header's description
    data = p.read_bytes()
    off = data.index(b"\n") + 1
    hdr = json.loads(data[:off])
    dt = np.dtype([(f["name"], f["dtype"], tuple(f["shape"])) for f in hdr["fields"]])
    assert np.frombuffer(data, dt, offset=off)["est_pos"].tolist() == r["est_pos"].tolist()
    # CSV
    c = export_csv(p, tmp_path / "x.csv")
    rows = c.read_text().splitlines()
    assert len(rows) == 22 and rows[0].startswith("time_s,wall_time_s,frame_count,true_pos_n")
    assert float(rows[6].split(",")[rows[0].split(",").index("est_pos_e")]) == 2.1


def test_truncated_last_record_is_ignored(tmp_path):
    p = tmp_path / "t.flight"
    log = FlightLog(p)
    for i in range(3):
        log.frame(*_objs(i))
    log.close()
    with open(p, "ab") as f:
        f.write(b"\0" * 100)
    assert len(read_flight_log(p)[1]) == 3


def test_flush_about_every_second(tmp_path):
    now = [1000.0]
    p = tmp_path / "f.flight"
    log = FlightLog(p, capacity=10000, clock=lambda: now[0])
    size0 = p.stat().st_size
    log.frame(*_objs(0))
    assert p.stat().st_size == size0            # buffered
    now[0] += 1.01
    log.frame(*_objs(1))
    assert p.stat().st_size == size0 + 2 * RECORD_DTYPE.itemsize
    log.close()


def test_per_frame_cost(tmp_path):
    """Printed for the record; asserted loosely (regressions only). Budget ~8 us / frame."""
    from sitl.jsonlink import encode_state
    logs = open_logs(tmp_path)
    fr, est, sp, w, out, st = _objs(1)
    raw = encode_state({"timestamp": 1.0, "imu": {"gyro": [0.1] * 3, "accel_body": [0.2] * 3},
                        "position": [1.0, 2.0, 3.0], "velocity": [0.1] * 3,
                        "quaternion": [1.0, 0.0, 0.0, 0.0], "frame_count": 1,
                        "sensors": {"imu": {"gyro": [0.123456789] * 3,
                                            "accel": [0.987654321] * 3},
                                    "baro": {"alt_m": 12.345678, "pressure_pa": 101234.5678,
                                             "temperature_c": 15.0}, "mag": [0.2, 0.01, 0.4]},
                        "rpm": [400.123456] * 4, "battery": {"voltage": 16.8, "current": 10.0}})
    raw = raw + b" " * max(0, 700 - len(raw))      # the real lines are ~700 bytes
    raw = raw[:-1].rstrip() + b"\n"

    class Est:      # the estimator base class' report(): a dict with sigma None
        def report(self):
            return {"flags": 1, "sigma": None}
    e = Est()
    frame, line = logs.frame, logs.sensor_line
    n = 20000
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            line(raw)
            frame(fr, est, sp, w, out, st, 4, True, (0.0, 0.0, 0.0), e)
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    logs.close()
    print(f"\nper-frame logging cost (flight record + sensor line): {best:.2f} us")
    assert best < 50.0
    assert len(read_flight_log(logs.paths()["flight"])[1]) == 5 * n


def test_unusable_dir_disables_logging_with_a_warning(tmp_path, capsys):
    (tmp_path / "logs").write_text("a file where the log directory should be")
    logs = open_logs(tmp_path)
    assert not logs.enabled and logs.tlog is None and logs.paths() == {}
    assert logs.warnings and "logging disabled" in logs.warnings[0]
    logs.frame(*_objs(0))                       # all no-ops, no exception
    logs.sensor_line(b"\n{}\n")
    logs.close()
    assert "logging disabled" in capsys.readouterr().err


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permissions")
def test_unwritable_dir_disables_logging_with_a_warning(tmp_path, capsys):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        logs = open_logs(ro)
        assert not logs.enabled and logs.tlog is None
        assert logs.warnings and "logging disabled" in logs.warnings[0]
        logs.frame(*_objs(0))                   # all no-ops, no exception
        logs.sensor_line(b"\n{}\n")
        logs.flush()
        logs.close()
        assert "logging disabled" in capsys.readouterr().err
    finally:
        ro.chmod(stat.S_IRWXU)


def test_write_errors_disable_each_log_without_raising(tmp_path):
    logs = open_logs(tmp_path)
    logs.flight._f.close()                      # simulate a dead disk / closed descriptor
    logs.sensors._f.close()
    logs.tlog._f.close()
    for i in range(600):
        logs.frame(*_objs(i))
        logs.sensor_line(b"\n{\"a\": 1}\n")
        logs.tlog.tap(b"\xfd" + b"\0" * 20, True)
    logs.flight.flush()
    logs.close()
    w = " ".join(logs.warnings)
    assert "flight log disabled" in w and "sensor log disabled" in w and "tlog disabled" in w


def test_bad_objects_skip_the_record_not_the_loop(tmp_path):
    log = FlightLog(tmp_path / "b.flight")
    log.frame(None, None, None, None, None)
    log.frame(*_objs(1))
    log.close()
    assert len(read_flight_log(tmp_path / "b.flight")[1]) == 1
    assert any("bad record" in w for w in log.warnings)


def test_sensor_log_one_line_per_state(tmp_path):
    s = SensorLog(tmp_path / "s.jsonl")
    s.line(b"\n{\"a\": 1}\n")
    s.line(b"junk\n{\"b\": 2}\n")
    s.line(b"{\"c\": 3}")
    s.close()
    assert (tmp_path / "s.jsonl").read_bytes() == b'{"a": 1}\n{"b": 2}\n{"c": 3}\n'


def test_version_4_airspeed_power_and_surfaces_round_trip(tmp_path):
    """Version 4's fields: the airspeed stage's estimate (Estimate.airspeed: the pitot when used
    and healthy, else |v - wind|) and whether the pitot gave it, NaN / False without the stage;
    the battery's voltage, current and their product; the measured control-surface deflections
    (NaN padded past the airframe's count, 16 at most)."""
    from dataclasses import replace

    from autopilot.estimation.airspeed import AirspeedStage
    from autopilot.types import AirspeedSample
    p = tmp_path / "v4.flight"
    log = FlightLog(p, capacity=3)
    base = _objs(0)
    stage = AirspeedStage({"ARSPD_USE": 1, "ARSPD_WIND_TAU": 5.0})
    samples = {2: AirspeedSample(1.5, 1.2, 15.0, healthy=False),
               5: AirspeedSample(13.75, 94.8, 15.0, healthy=True)}
    for i in range(8):
        fr, est, sp, w, out, st = _objs(i)
        fr = replace(fr, airspeed=samples.get(i), battery_voltage_v=16.5 - 0.01 * i,
                     battery_current_a=5.0 + i, surface_angle_rad=(0.1 * i, -0.1 * i, 0.02, -0.3))
        if i >= 2:                                    # frames 0, 1: no airspeed stage
            est = stage.update(replace(est, q_ned_frd=(1.0, 0.0, 0.0, 0.0)), fr)
        log.frame(fr, est, sp, w, out, st)
    fr = replace(base[0], surface_angle_rad=tuple(range(20)))
    log.frame(fr, *base[1:])                          # > 16 surfaces: truncated
    log.close()
    h, r = read_flight_log(p)
    assert h["version"] == 4
    units = {f["name"]: f["unit"] for f in h["fields"]}
    assert h["record_size"] == 977
    assert [units[k] for k in ("airspeed", "battery_voltage", "battery_current", "battery_power",
                               "surface_angle")] == ["m/s", "V", "A", "W", "rad"]
    assert np.isnan(r["airspeed"][:2]).all() and not r["airspeed_from_sensor"][:2].any()
    synthetic = math.hypot(0.4, 0.1, -0.2)            # unhealthy pitot: |v - w|, no wind learnt
    assert r["airspeed"][2:5] == pytest.approx([synthetic] * 3, rel=1e-6)
    assert not r["airspeed_from_sensor"][2:5].any()
    assert r["airspeed"][5:8].tolist() == [13.75] * 3 and r["airspeed_from_sensor"][5:8].all()
    assert np.isnan(r["airspeed"][8]) and not r["airspeed_from_sensor"][8]
    assert r["battery_voltage"][3] == pytest.approx(16.47)
    assert r["battery_current"][3] == 8.0
    assert r["battery_power"][3] == pytest.approx(16.47 * 8.0, rel=1e-6)
    assert r["battery_power"][8] == 0.0                 # the frame's defaults: 0 V, 0 A
    assert r["surface_angle"][4][:4] == pytest.approx([0.4, -0.4, 0.02, -0.3])
    assert np.isnan(r["surface_angle"][4][4:]).all()
    assert r["surface_angle"][8].tolist() == list(range(16))
    rows = export_csv(p, tmp_path / "v4.csv").read_text().splitlines()
    cols = rows[0].split(",")
    assert "battery_power" in cols and "surface_angle_16" in cols and len(rows) == 10
    assert float(rows[4].split(",")[cols.index("battery_power")]) == pytest.approx(131.76, rel=1e-6)


def test_older_versions_still_read(tmp_path):
    """A log as versions 1-3 wrote it (the same header layout, fewer fields: each version only
    appended; record sizes 640, 832 and 896 bytes, docs/logs.md) reads with the same reader,
    its records at the offsets its header gives."""
    p = tmp_path / "new.flight"
    log = FlightLog(p)
    for i in range(5):
        log.frame(*_objs(i))
    log.close()
    h, rec = read_flight_log(p)
    last_of = {1: "armed", 2: "rotor_speed_meas", 3: "joint_angle"}
    names = [f["name"] for f in h["fields"]]
    for version, last in last_of.items():
        keep = h["fields"][:names.index(last) + 1]
        kn = [f["name"] for f in keep]
        dt = np.dtype([(n, rec.dtype.fields[n][0]) for n in kn])
        assert dt.itemsize == {1: 640, 2: 832, 3: 896}[version]    # what those versions wrote
        q = tmp_path / f"v{version}.flight"
        old = {k: v for k, v in h.items() if k != "struct"}      # the reader does not use it
        q.write_bytes(json.dumps(dict(old, version=version, fields=keep,
                                      record_size=dt.itemsize)).encode() + b"\n"
                      + rec[kn].astype(dt).tobytes())
        h2, r2 = read_flight_log(q)
        assert h2["version"] == version and list(r2.dtype.names) == kn and len(r2) == 5
        assert r2["true_pos"].tolist() == rec["true_pos"].tolist()
        np.testing.assert_array_equal(r2[last], rec[last])
        assert "surface_angle" not in r2.dtype.names and "battery_power" not in r2.dtype.names
        assert len(export_csv(q, tmp_path / f"v{version}.csv").read_text().splitlines()) == 6


def test_state_line_to_log_carries_surfaces_airspeed_and_battery(tmp_path):
    """A tiltrotor state line from the physics, as the autopilot parses it (jsonlink, then
    parse_state) and its airspeed stage estimates from it (as AutopilotLoop: the stage after
    the estimator): the "surfaces" (4 control surfaces), the stage's airspeed and the battery
    reach the log; an airframe without wings or pitot logs NaN; a malformed "surfaces" is
    refused like any bad state field."""
    from autopilot.app.sensor_frame import StateLineError, parse_state
    from autopilot.estimation.airspeed import make_airspeed_stage
    from simbridge.simulator import Simulator
    from sitl.airframe import load_airframe
    from sitl.jsonlink import decode_state, encode_state

    af = load_airframe("tiltrotor")
    sim = Simulator(af)
    stage = make_airspeed_stage(af, {"ARSPD_USE": 1, "ARSPD_WIND_TAU": 5.0})
    assert stage is not None and stage.has_sensor and make_airspeed_stage(
        load_airframe("os4"), {"ARSPD_USE": 1, "ARSPD_WIND_TAU": 5.0}) is None
    pwm = [1900.0, 1500.0, 0.0, 1500.0] + [1000.0] * 4 + [1000.0] * 4 + [0.0] * 4
    log = FlightLog(tmp_path / "s.flight")
    frames, speeds = [], []
    for fc in range(1, 51):
        f = parse_state(decode_state(encode_state(sim.step_frame(pwm, 250))), fc)
        est = stage.update(Estimate(f.time_s, f.pos_ned_m, f.vel_ned_m_s, f.q_ned_frd,
                                    f.gyro_true_frd_rad_s), f)
        frames.append(f)
        speeds.append(est.airspeed)
        log.frame(f, est, *_objs(fc)[2:])
    log.frame(frames[-1], *_objs(51)[1:])             # no stage (Estimate.airspeed None)
    log.close()
    _, r = read_flight_log(tmp_path / "s.flight")
    last = frames[-1]
    assert len(last.surface_angle_rad) == 4 and last.surface_angle_rad[0] > 0.2   # aileron
    assert r["surface_angle"][-2][:4].tolist() == pytest.approx(last.surface_angle_rad)
    got = [f.airspeed for f in frames if f.airspeed is not None]
    assert 2 <= len(got) <= 5                                   # 20 Hz over 0.2 s
    assert not any(g.healthy for g in got)                      # at rest: below the usable speed
    assert r["airspeed"][:-1].tolist() == pytest.approx([a.airspeed_m_s for a in speeds], rel=1e-6)
    assert not r["airspeed_from_sensor"].any()                  # so the synthetic |v - w|
    assert r["airspeed"][-2] == pytest.approx(math.sqrt(sum(v * v for v in last.vel_ned_m_s)),
                                              rel=1e-6, abs=1e-9)
    assert np.isnan(r["airspeed"][-1])
    assert r["battery_voltage"][-2] == pytest.approx(last.battery_voltage_v)
    assert r["battery_current"][-2] == pytest.approx(last.battery_current_a)   # avionics only
    good = sim.step_frame(pwm, 250)
    for bad in ("x", ["a"], [[1.0]]):
        with pytest.raises(StateLineError, match="surfaces"):
            parse_state(dict(good, surfaces=bad), 99)
    assert parse_state({k: v for k, v in good.items() if k != "surfaces"}, 99).surface_angle_rad == ()
