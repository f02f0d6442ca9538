"""A campaign's results folder: results.jsonl (append-only, one line per finished run, fsync'd;
the source of truth), exports to CSV (always) and Parquet (with pyarrow), and the run folders.

    <out>/campaign.yaml   the file as given        <out>/manifest.json  versions, host, counts
    <out>/results.jsonl   one row per finished run <out>/runs/<run_id>/a<N>/  logs of attempt N
A truncated last line (a driver killed mid-write) is ignored on reading.
"""
from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

AXIS_COLUMNS = ("run_id", "index", "airframe", "params_set", "wind_n", "wind_e", "wind_d",
                "fault", "seed", "draw")
OUTCOME_COLUMNS = ("status", "pass", "attempts", "script_rc", "sitl_rc", "error", "wall_s",
                   "cpu_s", "sim_s", "host", "instance", "started_utc", "t_start", "t_end", "log_dir",
                   "attempt_errors")
FINISHED = ("ok", "fail")


class Store:
    def __init__(self, out):
        self.out = Path(out)
        self.results = self.out / "results.jsonl"

    def prepare(self, campaign_text: str, manifest: dict) -> None:
        self.out.mkdir(parents=True, exist_ok=True)
        (self.out / "runs").mkdir(exist_ok=True)
        (self.out / "campaign.yaml").write_text(campaign_text)
        (self.out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))

    def append(self, row: dict) -> None:
        line = json.dumps(_clean(row), sort_keys=True, allow_nan=False) + "\n"
        with open(self.results, "a") as f:
            f.write(line)
            f.flush()
            os.fsync(f.fileno())

    def rows(self) -> list[dict]:
        """Every row in file order (complete lines only)."""
        if not self.results.exists():
            return []
        out = []
        with open(self.results) as f:
            for line in f:
                if not line.endswith("\n"):
                    break                            # cut short: the driver died writing it
                try:
                    out.append(json.loads(line))
                except ValueError:
                    continue
        return out

    def latest(self) -> dict[str, dict]:
        """The last row of each run_id."""
        return {r["run_id"]: r for r in self.rows()}

    def table(self) -> tuple[list[str], list[dict]]:
        """Columns and flat rows (figures as their own columns), in scenario order."""
        rows = sorted(self.latest().values(), key=lambda r: r.get("index", 0))
        figs: list[str] = []
        for r in rows:
            for k in r.get("figures", {}):
                if k not in figs:
                    figs.append(k)
        cols = list(AXIS_COLUMNS) + list(OUTCOME_COLUMNS) + figs
        flat = []
        for r in rows:
            d = {k: r.get(k) for k in AXIS_COLUMNS + OUTCOME_COLUMNS}
            if isinstance(d["fault"], list):
                d["fault"] = "+".join(d["fault"])
            if isinstance(d["attempt_errors"], list):
                d["attempt_errors"] = " | ".join(d["attempt_errors"])
            for k in figs:
                d[k] = r.get("figures", {}).get(k)
            flat.append(d)
        return cols, flat

    def export_csv(self, path=None) -> Path:
        path = Path(path or self.out / "results.csv")
        cols, rows = self.table()
        with open(path, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=cols)
            w.writeheader()
            for r in rows:
                w.writerow({k: ("" if v is None else v) for k, v in r.items()})
        return path

    def export_parquet(self, path=None) -> Path:
        import pyarrow as pa
        import pyarrow.parquet as pq
        path = Path(path or self.out / "results.parquet")
        cols, rows = self.table()
        pq.write_table(pa.Table.from_pylist(rows), path)
        return path


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if hasattr(v, "item") and callable(v.item):          # numpy scalars
        return _clean(v.item())
    return v


__all__ = ["FINISHED", "Store"]
