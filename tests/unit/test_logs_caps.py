"""Log growth limits (issue #17 item 4): old runs pruned, high-rate logs capped per run, the
`--logs` modes."""
from __future__ import annotations

from autopilot.logs import RECORD_DTYPE, open_logs, prune_logs, read_flight_log
from tests.unit.test_logs_flight import _objs


def test_only_the_last_runs_are_kept(tmp_path):
    for _ in range(5):
        open_logs(tmp_path, keep=3).close()
    logs = tmp_path / "logs"
    (logs / "events.txt").write_text("kept\n")
    (logs / "002_position.png").write_bytes(b"x")            # plot_log output: not a run file
    assert sorted(p.name.split(".")[0] for p in logs.glob("*.flight")) == ["003", "004", "005"]
    s = open_logs(tmp_path, keep=3)
    s.close()
    assert s.number == 6
    assert sorted(p.name for p in logs.glob("*.tlog")) == ["004.tlog", "005.tlog", "006.tlog"]
    assert (logs / "events.txt").exists() and (logs / "002_position.png").exists()
    assert prune_logs(logs, 0) == []                         # 0: keep everything
    open_logs(tmp_path, keep=0).close()
    assert len(list(logs.glob("*.flight"))) == 4


def test_high_rate_logs_stop_at_their_cap_with_a_warning(tmp_path, capsys):
    s = open_logs(tmp_path, max_mb=0.5)
    raw = b'\n{"timestamp": 0.0, "pad": "' + b"x" * 980 + b'"}\n'   # ~1 kB lines
    for i in range(3000):                                    # 3000 frames x (640 B + 1 kB)
        fr, est, sp, w, out, st = _objs(i)
        s.sensor_line(raw, now=2e9 + i)                      # now: a flush every line
        s.frame(fr, est, sp, w, out, st)
        if i % 100 == 0:
            s.flight.flush()
    s.close()
    p = s.paths()
    assert 0.5e6 <= p["sensors"].stat().st_size < 0.5e6 + 2000
    _, rec = read_flight_log(p["flight"])
    assert 0.5e6 // RECORD_DTYPE.itemsize <= len(rec) < 0.5e6 // RECORD_DTYPE.itemsize + 101
    assert list(rec["frame_count"]) == list(range(len(rec)))  # the first frames, complete
    err = capsys.readouterr().err
    assert "sensor log stopped at its cap" in err and "flight log stopped at its cap" in err
    assert any("sitl --log-max-mb" in w for w in s.warnings)


def test_tlog_only_and_none(tmp_path):
    s = open_logs(tmp_path, flight=False, sensors=False)
    s.close()
    assert set(s.paths()) == {"tlog", "flight", "sensors"}
    assert s.paths()["tlog"].exists() and not s.paths()["flight"].exists()
    assert not s.paths()["sensors"].exists()
    n = open_logs(None)
    assert not n.enabled
