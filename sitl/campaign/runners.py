"""One attempt of one scenario: the two-process SITL runner and the one-process offline runner.

`run_attempt(camp, scn, attempt_dir, attempt)` returns the attempt's row (status ok / fail /
timeout, figures, times) or raises `InfraError` for what is the machine's fault, not the
vehicle's (no free slot, a port clash, sitl dying before a heartbeat, no heartbeat): only those
are retried. A vehicle that crashes or misses its pass condition is a result (`fail`).

sitl runner: claims a host-wide slot (`sitl.slots`), writes the scenario's parameters into a
fresh state dir, starts `sitl` (simbridge + autopilot) and the script with `--connect
udpin:127.0.0.1:<slot port>` and `--json-out <dir>/script.json` (added when the args do not
name them), under one wall-clock limit (`timeout_s`). Every process is started so that it dies
with its parent (PR_SET_PDEATHSIG), and a timed-out attempt's whole tree is killed from a
snapshot taken first, so nothing of a run outlives it and its ports bind again.

offline runner: `autopilot.app.offline.OfflineLoop` in this process, `offline.actions` applied
at their simulated times, no sockets and no wall clock: its figures are bit-identical on rerun.
"""
from __future__ import annotations

import json
import os
import resource
import shutil
import socket
import subprocess
import sys
import time
from datetime import datetime, timezone
from pathlib import Path

from sitl.campaign.figures import compute_figures, newest_flight_log
from sitl.campaign.spec import Campaign, evaluate
from sitl.slots import claim_instance, die_with_parent, kill_tree

CAMPAIGN_FIRST, CAMPAIGN_LAST = 100, 200       # instances: above the tests' usual start
ENV_ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
#: test hook: "port_clash@1" makes attempt 1 of every run find its physics port taken
INJECT_ENV = "SITL_CAMPAIGN_INJECT"


class InfraError(RuntimeError):
    """The attempt could not be run (machine, ports, processes): retry it elsewhere/later."""


class SetupError(RuntimeError):
    """The scenario cannot run as written (sitl rejected its arguments): an error, not retried."""


def _cpu_children() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _injected(attempt: int) -> str | None:
    spec = os.environ.get(INJECT_ENV, "")
    kind, _, at = spec.partition("@")
    return kind if kind and at and int(at) == attempt else None


def run_attempt(camp: Campaign, scn: dict, attempt_dir: Path, attempt: int) -> dict:
    attempt_dir = Path(attempt_dir)
    if attempt_dir.exists():
        shutil.rmtree(attempt_dir)
    attempt_dir.mkdir(parents=True)
    for k, v in ENV_ONE_THREAD.items():
        os.environ.setdefault(k, v)
    base = {"host": socket.gethostname(), "attempt": attempt, "t_start": time.time(),
            "started_utc": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    if camp.runner == "offline":
        row = _run_offline(camp, scn, attempt_dir)
    else:
        row = _run_sitl(camp, scn, attempt_dir, attempt)
    row = {**base, **row, "t_end": time.time()}
    _judge(camp, scn, row)
    _prune_logs(camp, row, attempt_dir)
    return row


def _judge(camp: Campaign, scn: dict, row: dict) -> None:
    if row["status"] == "timeout":
        row["pass"] = False
        return
    values = dict(row["figures"], airframe=scn["airframe"], params_set=scn["params_set"],
                  seed=scn["seed"], wind_n=scn["wind"][0], wind_e=scn["wind"][1],
                  wind_d=scn["wind"][2], script_rc=row.get("script_rc"))
    ok_rc = row.get("script_rc") in (0, None)
    passed = ok_rc and (evaluate(camp.pass_if, values) if camp.pass_if else True)
    row["pass"] = bool(passed)
    row["status"] = "ok" if passed else "fail"


def _prune_logs(camp: Campaign, row: dict, attempt_dir: Path) -> None:
    keep = camp.keep_logs == "all" or (camp.keep_logs == "failed" and row["status"] != "ok")
    if not keep:
        for logs in attempt_dir.glob("state*/logs"):
            shutil.rmtree(logs)


# -- two processes + a MAVLink script ---------------------------------------------------------------
def _script_cmd(camp: Campaign, subst: dict) -> list[str]:
    s = camp.script
    args = [a.format(**subst) for a in s["args"]]
    if "--connect" not in args:
        args = ["--connect", subst["gcs_url"]] + args
    if "--json-out" not in args:
        args += ["--json-out", str(Path(subst["run_dir"]) / "script.json")]
    if s["module"]:
        return [sys.executable, "-m", s["module"]] + args
    path = Path(s["path"])
    if not path.is_absolute():
        here = camp.path.parent if camp.path else Path.cwd()
        from sitl.testing import REPO
        cands = [here / path, Path.cwd() / path, REPO / path]
        path = next((p for p in cands if p.exists()), cands[0])
    return [sys.executable, str(path)] + args


def _run_sitl(camp: Campaign, scn: dict, adir: Path, attempt: int) -> dict:
    from sitl.testing import SitlProcess
    try:
        slot = claim_instance(CAMPAIGN_FIRST, CAMPAIGN_LAST)
    except RuntimeError as exc:
        raise InfraError(str(exc)) from None
    clash = None
    if _injected(attempt) == "port_clash":       # a foreign process on our physics port
        clash = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        clash.bind(("127.0.0.1", slot.physics_port))
    cpu0, t0 = _cpu_children(), time.monotonic()
    sitl = script = None
    row: dict = {"instance": slot.instance, "script_rc": None, "sitl_rc": None, "error": None}
    try:
        sitl = SitlProcess(adir, airframe=scn["airframe"], speedup=camp.speedup, slot=slot,
                           params=scn["params"] or None, faults=scn["fault"], seed=scn["seed"],
                           wind=scn["wind"] if any(scn["wind"]) else None)
        subst = {"run_dir": str(adir), "gcs_url": sitl.url(), "instance": slot.instance,
                 "seed": scn["seed"]}
        cmd = _script_cmd(camp, subst)
        log = open(adir / "script.log", "w")
        env = dict(os.environ, **ENV_ONE_THREAD)
        script = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                                  start_new_session=True, preexec_fn=die_with_parent)
        log.close()
        deadline = t0 + camp.timeout_s
        while True:
            if script.poll() is not None:
                break
            if not sitl.running():
                try:
                    script.wait(2.0)
                except subprocess.TimeoutExpired:
                    kill_tree(script.pid)
                    script.wait(5)
                out = sitl.output()
                connected = "vehicle sysid" in (adir / "script.log").read_text()
                # simbridge's bind error, or the launcher's own check of the slot's ports
                busy = next((k for k in ("cannot bind", "is in use", "Address already in use")
                             if k in out), None)
                if busy is not None:
                    raise InfraError(f"port clash on instance {slot.instance}: "
                                     f"{_last_line(out, busy)}")
                if sitl.proc.returncode == 2:            # usage / airframe / argument error
                    raise SetupError(f"sitl refused the scenario: {_last_line(out, 'error')}")
                if not connected:
                    raise InfraError(f"sitl exited ({sitl.proc.returncode}) before a heartbeat: "
                                     f"{_last_line(out)}")
                row["error"] = f"sitl exited with code {sitl.proc.returncode} during the flight"
                break
            if time.monotonic() > deadline:
                kill_tree(script.pid)
                kill_tree(sitl.proc.pid)
                script.wait(5)
                sitl.stop(timeout=5)
                row.update(status="timeout", error=f"no result within timeout_s={camp.timeout_s:g}")
                break
            time.sleep(0.1)
        row["script_rc"] = script.returncode
        sj = _read_json(adir / "script.json")
        if row.get("status") != "timeout" and sj and sj.get("error_kind") == "NoHeartbeat":
            raise InfraError(f"no heartbeat: {sj.get('error')}")
        row.setdefault("status", "done")
        if row["error"] is None and sj and sj.get("error"):
            row["error"] = str(sj["error"])
        log_path = newest_flight_log(sitl.state_dir)
        row["figures"] = compute_figures(camp.figures, sj, log_path)
        row["sim_s"] = _sim_seconds(log_path)
    finally:
        if script is not None and script.poll() is None:
            kill_tree(script.pid)
            script.wait(5)
        if sitl is not None:
            if sitl.running():
                try:
                    sitl.stop(timeout=10)
                except AssertionError:
                    kill_tree(sitl.proc.pid)
            row["sitl_rc"] = sitl.proc.returncode
            sitl._release()
        else:
            slot.release()
        if clash is not None:
            clash.close()
    row["wall_s"] = time.monotonic() - t0
    row["cpu_s"] = _cpu_children() - cpu0
    return row


def _last_line(text: str, having: str = "") -> str:
    lines = [ln for ln in text.strip().splitlines() if having in ln]
    return lines[-1].strip() if lines else ""


def _read_json(p: Path) -> dict | None:
    try:
        return json.loads(p.read_text())
    except (OSError, ValueError):
        return None


def _sim_seconds(log_path: Path | None) -> float | None:
    if log_path is None:
        return None
    from autopilot.logs.flight_log import read_flight_log
    try:
        _, r = read_flight_log(log_path)
    except Exception:
        return None
    return float(r["time_s"][-1]) if len(r) else None


# -- one process, actions at simulated times -----------------------------------------------------------
def _run_offline(camp: Campaign, scn: dict, adir: Path) -> dict:
    from autopilot.app.offline import OfflineLoop
    from simbridge.environment.wind import WindConfig
    from sitl.airframe import load_airframe
    t0, cpu0 = time.monotonic(), time.process_time()
    state = adir / "state"
    state.mkdir()
    loop = OfflineLoop(load_airframe(scn["airframe"]), seed=scn["seed"],
                       params=scn["params"], wind=WindConfig(tuple(scn["wind"])),
                       faults=scn["fault"], state_dir=state)
    c = loop.commander
    refused: list[str] = []
    max_alt = 0.0

    def track(f, _loop):
        nonlocal max_alt
        max_alt = max(max_alt, -f.pos_ned_m[2])
    try:
        for a in camp.offline["actions"]:
            now = loop.frame.time_s if loop.frame else 0.0
            if a["t"] > now:
                loop.run_for(a["t"] - now, track)
            r = _do(c, a)
            if r is not None and r.result != 0:
                refused.append(f"{a['do']}@{a['t']:g}: {r.reason or r.result}")
        now = loop.frame.time_s if loop.frame else 0.0
        if camp.offline["duration_s"] > now:
            loop.run_for(camp.offline["duration_s"] - now, track)
        f = loop.frame
        result = {"landed": bool(c.landed and not c.armed), "armed": bool(c.armed),
                  "refused": len(refused), "refusals": refused, "max_alt_m": max_alt,
                  "final_n_m": f.pos_ned_m[0], "final_e_m": f.pos_ned_m[1],
                  "final_d_m": f.pos_ned_m[2], "t_end_s": f.time_s}
    finally:
        loop.close()
    (adir / "script.json").write_text(json.dumps(result, indent=1, sort_keys=True) + "\n")
    log_path = newest_flight_log(state)
    return {"status": "done", "script_rc": None, "sitl_rc": None, "instance": None,
            "error": "; ".join(refused) or None,
            "figures": compute_figures(camp.figures, result, log_path),
            "sim_s": result["t_end_s"], "wall_s": time.monotonic() - t0,
            "cpu_s": time.process_time() - cpu0}


def _do(c, a: dict):
    roles = c.modes.roles
    do = a["do"]
    if do == "guided":
        return c.set_mode(roles.guided)
    if do == "arm":
        return c.arm()
    if do == "disarm":
        return c.disarm()
    if do == "takeoff":
        return c.takeoff(float(a["alt"]))
    if do == "land":
        return c.land()
    if do == "goto":
        return c.set_guided_target(tuple(float(x) for x in a["pos"]), None, None, None, None)
    if do == "mode":
        by_name = {e.name: e.number for e in c.modes.entries}
        if a["name"].upper() not in by_name:
            raise ValueError(f"mode {a['name']!r} not in this vehicle's table")
        return c.set_mode(by_name[a["name"].upper()])
    raise ValueError(do)


__all__ = ["InfraError", "SetupError", "run_attempt"]
