"""Flight logs: one numbered set of files per run in `<state_dir>/logs/`.

    NNN.tlog           every MAVLink packet sent and received (MAVProxy .tlog)
    NNN.flight         one binary record per autopilot frame (flight_log.py; docs/logs.md)
    NNN.sensors.jsonl  the physics' raw JSON state lines, for estimator replay (replay.py)
    LASTLOG.TXT        the last run number used

    logs = open_logs(state_dir, meta={...})      # never raises; disabled with a warning
    gcs = GcsService(..., tlog=logs.tlog)
    per frame:  logs.sensor_line(raw_bytes); logs.frame(frame, est, sp, wrench, out, ...)
    at exit:    logs.close()
"""
from __future__ import annotations

import sys
from pathlib import Path

from autopilot.logs.flight_log import (FIELDS, MAX_CHANNELS, NAN3, RECORD_DTYPE, FlightLog,
                                       SensorLog, export_csv, log_stem, next_log_number,
                                       read_flight_log)
from autopilot.logs.replay import iter_sensor_frames, replay_estimator
from autopilot.logs.tlog import TlogWriter, read_tlog

__all__ = ["FIELDS", "MAX_CHANNELS", "NAN3", "RECORD_DTYPE", "FlightLog", "LogSession",
           "SensorLog", "TlogWriter", "export_csv", "iter_sensor_frames", "log_stem",
           "next_log_number", "open_logs", "read_flight_log", "read_tlog", "replay_estimator"]


class _Null:
    """Stands in for a disabled writer: every call is a no-op."""
    enabled = False
    warnings: list = []

    def tap(self, *_a, **_k):
        pass

    def frame(self, *_a, **_k):
        pass

    def line(self, *_a, **_k):
        pass

    def flush(self, *_a, **_k):
        pass

    def close(self):
        pass


class LogSession:
    """The three logs of one run. Every method is safe to call whatever failed before."""

    def __init__(self, logdir: Path | None, number: int | None, tlog, flight, sensors,
                 warnings: list[str]):
        self.dir = logdir
        self.number = number
        self.tlog = tlog if tlog is not None else None      # hand to GcsService(tlog=...)
        self.flight = flight or _Null()
        self.sensors = sensors or _Null()
        self._warnings = warnings
        self.frame = self.flight.frame            # bound methods: one attribute lookup per call
        self.sensor_line = self.sensors.line

    @property
    def enabled(self) -> bool:
        return self.number is not None

    @property
    def warnings(self) -> list[str]:
        out = list(self._warnings)
        for w in (self.tlog, self.flight, self.sensors):
            out.extend(getattr(w, "warnings", ()) or ())
        return out

    def paths(self) -> dict[str, Path]:
        if not self.enabled:
            return {}
        stem = self.dir / log_stem(self.number)
        return {"tlog": stem.with_suffix(".tlog"), "flight": stem.with_suffix(".flight"),
                "sensors": Path(str(stem) + ".sensors.jsonl")}

    def flush(self) -> None:
        for w in (self.tlog, self.flight, self.sensors):
            if w is not None:
                w.flush()

    def close(self) -> None:
        for w in (self.tlog, self.flight, self.sensors):
            if w is not None:
                try:
                    w.close()
                except Exception:
                    pass


def open_logs(state_dir, meta: dict | None = None, tlog: bool = True, flight: bool = True,
              sensors: bool = True) -> LogSession:
    """Allocate the next run number in `<state_dir>/logs` and open the logs.

    Never raises: an unwritable directory gives a disabled session whose `warnings` say why
    (the caller may forward them, e.g. `commander.say(4, ...)`)."""
    warnings: list[str] = []
    if state_dir is None:
        return LogSession(None, None, None, None, None, warnings)
    logdir = Path(state_dir) / "logs"
    try:
        logdir.mkdir(parents=True, exist_ok=True)
        number = next_log_number(logdir)
    except Exception as exc:
        text = f"logging disabled: cannot use {logdir}: {exc}"
        print(f"autopilot: {text}", file=sys.stderr)
        warnings.append(text)
        return LogSession(logdir, None, None, None, None, warnings)
    stem = logdir / log_stem(number)
    meta = dict(meta or {}, log_number=number)
    tw = TlogWriter(stem.with_suffix(".tlog")) if tlog else None
    fl = FlightLog(stem.with_suffix(".flight"), meta=meta) if flight else None
    sl = SensorLog(Path(str(stem) + ".sensors.jsonl")) if sensors else None
    if tw is not None and not tw.enabled:
        tw = None
    return LogSession(logdir, number, tw, fl if fl is None or fl.enabled else None,
                      sl if sl is None or sl.enabled else None,
                      warnings + [w for x in (tw, fl, sl) if x is not None for w in x.warnings])
