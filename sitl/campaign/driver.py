"""The campaign loop: what is left to run, attempts on an executor, retries of infrastructure
errors, one results row per finished run, progress.

Resume: runs whose last row is `ok` or `fail` are skipped (`rerun_failed` re-queues `fail`);
`error` and `timeout` rows and runs with no row are run again. Retries: an attempt that raised
InfraError is submitted again while attempts <= retries; its reason is kept in
`attempt_errors`. A vehicle failure is never retried.
"""
from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
import time
from pathlib import Path

from sitl.campaign.spec import Campaign, describe
from sitl.campaign.store import FINISHED, Store
from sitl.testing import REPO


def _versions() -> dict:
    v = {"python": platform.python_version()}
    for mod in ("numpy", "mujoco", "pymavlink", "ray"):
        try:
            v[mod] = __import__(mod).__version__
        except Exception:
            pass
    try:
        from importlib.metadata import version
        v["pysitl"] = version("pysitl")
    except Exception:
        pass
    try:
        v["git"] = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"],
                                  capture_output=True, text=True, timeout=5).stdout.strip()
    except Exception:
        pass
    return v


class Progress:
    """A tqdm bar on a terminal when tqdm is installed, else one line per finished run."""

    def __init__(self, total: int, already: int, stream=None):
        self.stream = stream or sys.stderr
        self.total, self.n = total, already
        self.counts: dict[str, int] = {}
        self.bar = None
        if self.stream.isatty():
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, initial=already, unit="run", file=self.stream)
            except ImportError:
                pass

    def retry(self, scn: dict, why: str) -> None:
        self.counts["retried"] = self.counts.get("retried", 0) + 1
        self._line(f"retry {scn['run_id']} {describe(scn)}: {why}")

    def done(self, row: dict, scn: dict) -> None:
        self.n += 1
        self.counts[row["status"]] = self.counts.get(row["status"], 0) + 1
        figs = "  ".join(f"{k}={_fmt(v)}" for k, v in list(row.get("figures", {}).items())[:4])
        line = (f"[{self.n:>{len(str(self.total))}}/{self.total}] {row['status']:<7} "
                f"{scn['run_id']} {describe(scn)}  {figs}  {row.get('wall_s') or 0:.1f}s")
        if row.get("attempts", 1) > 1:
            line += f" (attempt {row['attempts']})"
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(self.counts)
        else:
            self._line(line)

    def _line(self, text: str) -> None:
        if self.bar is not None:
            self.bar.write(text)
        else:
            print(text, file=self.stream, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _fmt(v) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)


def plan(camp: Campaign, store: Store, rerun_failed: bool = False) -> tuple[list, list]:
    """(all scenarios, those still to run)."""
    scns = camp.scenarios()
    done = store.latest()
    keep = ("ok",) if rerun_failed else FINISHED
    todo = [s for s in scns if done.get(s["run_id"], {}).get("status") not in keep]
    return scns, todo


def _row(scn: dict, res: dict, attempts: int, errors: list[str], out: Path, adir: Path) -> dict:
    base = {"run_id": scn["run_id"], "index": scn["index"], "airframe": scn["airframe"],
            "params_set": scn["params_set"], "params": scn["params"],
            "wind_n": scn["wind"][0], "wind_e": scn["wind"][1], "wind_d": scn["wind"][2],
            "fault": scn["fault"], "seed": scn["seed"], "draw": scn.get("draw"),
            "attempts": attempts, "attempt_errors": errors,
            "log_dir": os.path.relpath(adir, out) if adir.exists() else None}
    if "row" in res:
        r = dict(res["row"])
        r.pop("attempt", None)
        return {**r, **base}
    why = res.get("infra") or res.get("crash", "?")
    return {**base, "status": "error", "pass": False, "error": why.strip().splitlines()[-1],
            "figures": {}, "wall_s": None, "cpu_s": None, "sim_s": None, "host": None,
            "instance": None, "script_rc": None, "sitl_rc": None}


def run_campaign(camp: Campaign, campaign_text: str, out, *, backend: str = "ray",
                 workers: int | None = None, address: str | None = None, fresh: bool = False,
                 rerun_failed: bool = False, limit: int | None = None, retries: int | None = None,
                 timeout_s: float | None = None, keep_logs: str | None = None,
                 fail_on_fail: bool = False, stream=None) -> int:
    """Run what is left of `camp` into `out`; the exit code (0, 1 fail-on-fail, 3 errors)."""
    from sitl.campaign.executors import make_executor
    out = Path(out)
    if fresh and out.exists():
        shutil.rmtree(out)
    if retries is not None:
        camp.retries = retries
    if timeout_s is not None:
        camp.timeout_s = timeout_s
    if keep_logs is not None:
        camp.keep_logs = keep_logs
    store = Store(out)
    scns, todo = plan(camp, store, rerun_failed)
    already = len(scns) - len(todo)
    if limit is not None:
        todo = todo[:limit]
    stream = stream or sys.stderr
    ex = make_executor(backend, workers, camp.cpus_per_run, address)
    manifest = {"name": camp.name, "runner": camp.runner, "backend": ex.name,
                "workers": ex.capacity, "hosts": ex.hosts, "scenarios": len(scns),
                "started_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                "versions": _versions()}
    store.prepare(campaign_text, manifest)
    print(f"sitl-campaign: {camp.name}: {len(scns)} runs, {already} already "
          f"finished, {len(todo)} to run on {ex.name} ({ex.capacity} at a time) -> {out}",
          file=stream, flush=True)
    prog = Progress(already + len(todo), already, stream)
    queue = list(todo)
    attempts: dict[str, int] = {}
    errors: dict[str, list[str]] = {}
    by_id = {s["run_id"]: s for s in todo}
    t0 = time.monotonic()

    def submit(scn):
        k = scn["run_id"]
        attempts[k] = attempts.get(k, 0) + 1
        adir = out / "runs" / k / f"a{attempts[k]}"
        ex.submit(k, camp, scn, adir, attempts[k])

    try:
        while queue or ex.pending():
            while queue and ex.pending() < ex.capacity:
                submit(queue.pop(0))
            k, res = ex.wait_one()
            scn = by_id[k]
            if "infra" in res and attempts[k] <= camp.retries:
                errors.setdefault(k, []).append(f"a{attempts[k]}: {res['infra']}")
                prog.retry(scn, res["infra"])
                submit(scn)
                continue
            if "infra" in res or "crash" in res:
                errors.setdefault(k, []).append(f"a{attempts[k]}: "
                                                f"{(res.get('infra') or res['crash']).strip()}")
            adir = out / "runs" / k / f"a{attempts[k]}"
            row = _row(scn, res, attempts[k], errors.get(k, []), out, adir)
            store.append(row)
            prog.done(row, scn)
    except KeyboardInterrupt:
        prog.close()
        ex.close()
        print("sitl-campaign: interrupted; `run` again resumes", file=stream, flush=True)
        return 130
    finally:
        prog.close()
    ex.close()
    wall = time.monotonic() - t0
    latest = store.latest()
    rows = [latest[s["run_id"]] for s in scns if s["run_id"] in latest]
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    summary = ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
    rate = len(todo) / wall * 3600 if wall > 0 and todo else 0.0
    print(f"sitl-campaign: {len(rows)}/{len(scns)} runs have results ({summary}); this "
          f"session ran {len(todo)} in {wall:.1f} s ({rate:.0f} runs/h)", file=stream, flush=True)
    manifest.update(finished_utc=time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                    counts=counts, session_wall_s=wall, session_runs=len(todo))
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True))
    if any(r["status"] in ("error", "timeout") for r in rows):
        return 3
    if fail_on_fail and any(not r.get("pass") for r in rows):
        return 1
    return 0


__all__ = ["Progress", "plan", "run_campaign"]
