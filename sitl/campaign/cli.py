"""`sitl-campaign`: many SITL flights from one YAML file (docs/campaigns.md).

    sitl-campaign run CAMPAIGN.yaml [--out DIR] [--workers N] [--address auto|HOST:PORT|ray://H:P]
                      [--backend ray|inline] [--fresh|--rerun-failed] [--limit K] [--dry-run]
                      [--retries R] [--timeout S] [--keep-logs failed|all|none] [--fail-on-fail]
    sitl-campaign status DIR
    sitl-campaign export DIR [--format csv|parquet]
    sitl-campaign plot DIR --y FIGURE [--x AXIS] [--by AXIS] [--out PNG]

Exit codes: 0 done (vehicle failures are data), 1 with --fail-on-fail when a run did not pass,
2 bad campaign file or usage, 3 runs left in error/timeout, 130 interrupted (run again resumes).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sitl.campaign.spec import CampaignError, describe, load_campaign

AXES = ("airframe", "params_set", "wind_n", "wind_e", "wind_d", "fault", "seed", "draw")


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="sitl-campaign", description=__doc__.split("\n")[0],
                                 epilog=__doc__.split("\n", 2)[2],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="run (or resume) a campaign")
    r.add_argument("campaign", type=Path)
    r.add_argument("--out", type=Path, default=None,
                   help="results folder (default campaigns/<name>)")
    r.add_argument("--backend", choices=("ray", "inline"), default="ray",
                   help="ray (default): Ray Core tasks; inline: one run at a time in this "
                        "process, no Ray (debugging)")
    r.add_argument("--workers", type=int, default=None,
                   help="concurrent runs (default: the machine's cores / cpus_per_run)")
    r.add_argument("--address", default=None,
                   help="an existing Ray cluster: auto, HOST:PORT or ray://HOST:10001 "
                        "(default: start a local Ray)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--fresh", action="store_true", help="delete earlier results first")
    g.add_argument("--rerun-failed", action="store_true", help="run `fail` rows again too")
    r.add_argument("--limit", type=int, default=None, help="run at most K of what is left")
    r.add_argument("--dry-run", action="store_true", help="print the runs, run nothing")
    r.add_argument("--retries", type=int, default=None, help="override the file's retries")
    r.add_argument("--timeout", type=float, default=None, help="override timeout_s")
    r.add_argument("--keep-logs", choices=("failed", "all", "none"), default=None)
    r.add_argument("--fail-on-fail", action="store_true",
                   help="exit 1 if any run did not pass (a CI gate)")
    s = sub.add_parser("status", help="counts by status, slowest runs, last errors")
    s.add_argument("dir", type=Path)
    e = sub.add_parser("export", help="results.csv (and results.parquet with pyarrow)")
    e.add_argument("dir", type=Path)
    e.add_argument("--format", choices=("csv", "parquet"), default="csv")
    e.add_argument("--out", type=Path, default=None)
    p = sub.add_parser("plot", help="a figure per group: box and points, failures marked")
    p.add_argument("dir", type=Path)
    p.add_argument("--y", required=True, help="figure to plot")
    p.add_argument("--x", default="wind_n", choices=AXES, help="axis along x (default wind_n)")
    p.add_argument("--by", default=None, choices=AXES, help="one colour per value of this axis")
    p.add_argument("--out", type=Path, default=None, help="PNG (default DIR/<y>_by_<x>.png)")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if args.cmd == "run":
        return _run(args)
    if args.cmd == "status":
        return _status(args.dir)
    if args.cmd == "export":
        return _export(args)
    return _plot(args)


def _run(args) -> int:
    try:
        camp = load_campaign(args.campaign)
        scns = camp.scenarios()
    except CampaignError as exc:
        print(f"sitl-campaign: {exc}", file=sys.stderr)
        return 2
    out = args.out or Path("campaigns") / camp.name
    if args.dry_run:
        from sitl.campaign.store import Store
        from sitl.campaign.driver import plan
        _, todo = plan(camp, Store(out), args.rerun_failed)
        print(f"{camp.name}: {len(scns)} runs ({len(todo)} left in {out}), runner {camp.runner}")
        for s in todo[: args.limit or len(todo)]:
            print(f"  {s['index']:>4} {s['run_id']} {describe(s)}")
        return 0
    from sitl.campaign.driver import run_campaign
    return run_campaign(camp, args.campaign.read_text(), out, backend=args.backend,
                        workers=args.workers, address=args.address, fresh=args.fresh,
                        rerun_failed=args.rerun_failed, limit=args.limit, retries=args.retries,
                        timeout_s=args.timeout, keep_logs=args.keep_logs,
                        fail_on_fail=args.fail_on_fail)


def _load(dir_: Path):
    from sitl.campaign.store import Store
    st = Store(dir_)
    if not st.results.exists():
        print(f"sitl-campaign: no results in {dir_}", file=sys.stderr)
        return None
    return st


def _status(dir_: Path) -> int:
    st = _load(dir_)
    if st is None:
        return 2
    latest = st.latest()
    total = None
    try:
        from sitl.campaign.spec import load_campaign as lc
        total = len(lc(dir_ / "campaign.yaml").scenarios())
    except (CampaignError, OSError):
        pass
    counts: dict[str, int] = {}
    for r in latest.values():
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    left = f", {total - len(latest)} not run" if total is not None else ""
    print(f"{dir_}: {len(latest)} runs with results{left}: "
          + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())))
    rows = list(latest.values())
    timed = [r for r in rows if r.get("wall_s")]
    if timed:
        wall = sum(r["wall_s"] for r in timed)
        sim = sum(r.get("sim_s") or 0 for r in timed)
        cpu = sum(r.get("cpu_s") or 0 for r in timed)
        print(f"  wall {wall:.0f} s in runs, {sim:.0f} simulated s"
              + (f", {cpu / sim:.3f} CPU s per simulated s" if sim else ""))
        for r in sorted(timed, key=lambda r: -r["wall_s"])[:3]:
            print(f"  slowest: {r['run_id']} {r['wall_s']:.1f} s {r['status']}")
    for r in [r for r in rows if r["status"] != "ok"][-5:]:
        print(f"  {r['status']:<7} {r['run_id']} {r.get('error') or ''} "
              f"(logs: {r.get('log_dir')})")
    return 0


def _export(args) -> int:
    st = _load(args.dir)
    if st is None:
        return 2
    if args.format == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            print("sitl-campaign: Parquet needs pyarrow (pip install pyarrow); CSV works "
                  "without", file=sys.stderr)
            return 2
        print(st.export_parquet(args.out))
    else:
        print(st.export_csv(args.out))
    return 0


def _plot(args) -> int:
    st = _load(args.dir)
    if st is None:
        return 2
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    _, rows = st.table()
    if not rows or args.y not in rows[0]:
        print(f"sitl-campaign: no figure {args.y!r}", file=sys.stderr)
        return 2
    xs = sorted({str(r[args.x]) for r in rows}, key=_num_key)
    groups = sorted({str(r[args.by]) for r in rows}, key=_num_key) if args.by else [None]
    fig, ax = plt.subplots(figsize=(max(6, 1.4 * len(xs) * len(groups)), 4.5))
    width = 0.8 / len(groups)
    for gi, g in enumerate(groups):
        sel = [r for r in rows if g is None or str(r[args.by]) == g]
        data, pos = [], []
        for xi, x in enumerate(xs):
            vals = [r[args.y] for r in sel if str(r[args.x]) == x and r[args.y] is not None]
            data.append([float(v) for v in vals])
            pos.append(xi + (gi - (len(groups) - 1) / 2) * width)
        color = f"C{gi}"
        ax.boxplot([d if d else [float("nan")] for d in data], positions=pos,
                   widths=width * 0.8, showfliers=False, medianprops={"color": color})
        for xi, x in enumerate(xs):
            for r in sel:
                if str(r[args.x]) == x and r[args.y] is not None:
                    bad = r["status"] != "ok"
                    ax.plot(pos[xi], float(r[args.y]), "x" if bad else "o", color="red" if bad
                            else color, alpha=0.8, ms=6 if bad else 4)
            n = len(data[xi])
            ax.annotate(f"n={n}", (pos[xi], 0), xycoords=("data", "axes fraction"),
                        ha="center", va="bottom", fontsize=7)
        if g is not None:
            ax.plot([], [], "o", color=color, label=f"{args.by}={g or '(none)'}")
    ax.plot([], [], "x", color="red", label="not ok")
    ax.set_xticks(range(len(xs)), xs)
    ax.set_xlabel(args.x)
    ax.set_ylabel(args.y)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ax.set_title(f"{args.dir.name}: {args.y} by {args.x}" + (f" and {args.by}" if args.by else ""))
    fig.tight_layout()
    out = args.out or args.dir / f"{args.y}_by_{args.x}.png"
    fig.savefig(out, dpi=110)
    print(out)
    return 0


def _num_key(s: str):
    try:
        return (0, float(s), s)
    except ValueError:
        return (1, 0.0, s)


if __name__ == "__main__":
    sys.exit(main())
