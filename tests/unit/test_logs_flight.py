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
