"""Flight logs: one numbered set of files per run in `<state_dir>/logs/`.

    NNN.tlog           every MAVLink packet sent and received (MAVProxy .tlog)
    NNN.flight         one binary record per autopilot frame (flight_log.py; docs/logs.md)
    NNN.sensors.jsonl  the physics' raw JSON state lines, for estimator replay (replay.py)
    LASTLOG.TXT        the last run number used

Growth (docs/logs.md): the two high-rate logs take ~1.1 GB per hour at 1x; each stops at
`max_mb` per run and only the last `keep` runs are kept (sitl --logs, --log-max-mb, --log-keep).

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

__all__ = ["DEFAULT_KEEP", "DEFAULT_MAX_MB", "LOG_MODES", "prune_logs", "FIELDS", "MAX_CHANNELS", "NAN3", "RECORD_DTYPE", "FlightLog", "LogSession",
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


LOG_MODES = ("full", "tlog", "none")     # what a run writes (sitl --logs)
DEFAULT_KEEP = 10                        # numbered runs kept (sitl --log-keep)
DEFAULT_MAX_MB = 256                     # cap of each high-rate file per run (sitl --log-max-mb)


def prune_logs(logdir: Path, keep: int) -> list[Path]:
    """Delete the oldest numbered runs' files so that at most `keep` runs remain; returns what
    was deleted (`keep` <= 0: keep everything)."""
    if keep <= 0:
        return []
    runs: dict[int, list[Path]] = {}
    for p in logdir.iterdir():
        head = p.name.split(".", 1)[0]
        if head.isdigit() and p.is_file() and "." in p.name:
            runs.setdefault(int(head), []).append(p)
    gone: list[Path] = []
    for n in sorted(runs)[:-keep] if len(runs) > keep else []:
        for p in runs[n]:
            try:
                p.unlink()
                gone.append(p)
            except OSError:
                pass
    return gone


def open_logs(state_dir, meta: dict | None = None, tlog: bool = True, flight: bool = True,
              sensors: bool = True, keep: int = 0, max_mb: float | None = None) -> LogSession:
    """Allocate the next run number in `<state_dir>/logs` and open the logs.

    `keep` > 0: first delete the oldest runs so that, with this one, at most `keep` remain.
    `max_mb`: the .flight and .sensors.jsonl each stop growing (with a warning) at this size.
    Never raises: an unwritable directory gives a disabled session whose `warnings` say why
    (the caller may forward them, e.g. `commander.say(4, ...)`)."""
    warnings: list[str] = []
    if state_dir is None:
        return LogSession(None, None, None, None, None, warnings)
    logdir = Path(state_dir) / "logs"
    try:
        logdir.mkdir(parents=True, exist_ok=True)
        number = next_log_number(logdir)
        if keep > 0:
            prune_logs(logdir, keep - 1)
    except Exception as exc:
        text = f"logging disabled: cannot use {logdir}: {exc}"
        print(f"autopilot: {text}", file=sys.stderr)
        warnings.append(text)
        return LogSession(logdir, None, None, None, None, warnings)
    stem = logdir / log_stem(number)
    meta = dict(meta or {}, log_number=number)
    tw = TlogWriter(stem.with_suffix(".tlog")) if tlog else None
    cap = None if max_mb is None or max_mb <= 0 else int(max_mb * 1e6)
    fl = FlightLog(stem.with_suffix(".flight"), meta=meta, max_bytes=cap) if flight else None
    sl = SensorLog(Path(str(stem) + ".sensors.jsonl"), max_bytes=cap) if sensors else None
    if tw is not None and not tw.enabled:
        tw = None
    return LogSession(logdir, number, tw, fl if fl is None or fl.enabled else None,
                      sl if sl is None or sl.enabled else None,
                      warnings + [w for x in (tw, fl, sl) if x is not None for w in x.warnings])
