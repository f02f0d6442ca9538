"""A run's figures: values from the script's --json-out object and reductions of the flight log.

Flight-log functions (fields as in docs/logs.md; `when: {field: value}` keeps the frames where
each scalar field equals the value, e.g. `{sp_kind: 3}` position control, `{armed: true}`):
  max_norm a b / rms_norm a b / final_norm a b   |a - b| per frame: max, RMS, last
  mean / max / min / final field [index]         of a field (a vector field: its `index`)
  duration                                        simulated seconds covered by the kept frames
A figure that cannot be computed (no log, no frame kept, key missing) is None.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np


def _mask(r, when: dict | None):
    keep = np.ones(len(r), dtype=bool)
    for k, v in (when or {}).items():
        keep &= r[k] == v
    return keep


def flight_figure(r, spec: dict):
    """One figure from flight-log records `r` (a numpy structured array)."""
    r = r[_mask(r, spec.get("when"))]
    if not len(r):
        return None
    fn = spec["fn"]
    if fn == "duration":
        return float(r["time_s"][-1] - r["time_s"][0])
    if fn in ("max_norm", "rms_norm", "final_norm"):
        a, b = r[spec["a"]].astype(float), r[spec["b"]].astype(float)
        d = a - b
        d = d.reshape(len(r), -1)
        ok = np.isfinite(d).all(axis=1)
        if not ok.any():
            return None
        n = np.linalg.norm(d[ok], axis=1)
        if fn == "max_norm":
            return float(n.max())
        if fn == "rms_norm":
            return float(np.sqrt(np.mean(n * n)))
        return float(n[-1])
    x = r[spec["field"]]
    if x.ndim > 1:
        x = x[:, spec.get("index", 0)]
    x = x.astype(float)
    x = x[np.isfinite(x)]
    if not x.size:
        return None
    return float({"mean": np.mean, "max": np.max, "min": np.min,
                  "final": lambda v: v[-1]}[fn](x))


def newest_flight_log(state_dir: Path) -> Path | None:
    logs = sorted((Path(state_dir) / "logs").glob("*.flight"))
    return logs[-1] if logs else None


def compute_figures(specs: dict, script_json: dict | None, flight_log: Path | None) -> dict:
    """{name: value} for every figure spec; None where a value is not available."""
    out: dict = {}
    records = None
    if flight_log is not None and any(s["from"] == "flight" for s in specs.values()):
        from autopilot.logs.flight_log import read_flight_log
        try:
            _, records = read_flight_log(flight_log)
        except Exception:          # a log cut short by a kill: no flight figures, not a crash
            records = None
    for name, s in specs.items():
        if s["from"] == "script":
            v = (script_json or {}).get(s["key"])
            out[name] = None if isinstance(v, float) and not math.isfinite(v) else v
        else:
            out[name] = flight_figure(records, s) if records is not None else None
    return out


__all__ = ["compute_figures", "flight_figure", "newest_flight_log"]
