"""sitl-campaign end to end, sized for 2 cores: short flights (3 m take-off, 2 s hover, 1 m,
land), the inline backend where Ray is not the point.

- a local Ray with 2 workers flies 4 runs, two at a time, on different slots (no port clash);
- an injected infrastructure error (a foreign process on the physics port) is retried: ok after
  2 attempts; a vehicle that misses its tolerance is a result: fail after 1;
- an interrupted campaign, resumed, runs only what is missing;
- the one-process runner's figures are bit-identical on rerun (and move with the seed);
- a timed-out run leaves no process behind and its ports bind again.
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from sitl.campaign.driver import run_campaign
from sitl.campaign.runners import INJECT_ENV
from sitl.campaign.spec import parse_campaign
from sitl.campaign.store import Store
from sitl.jsonlink import physics_port
from sitl.slots import is_claimed, udp_port_free
from sitl.testing import REPO

pytestmark = [pytest.mark.sitl, pytest.mark.campaign]

FLIGHT = """\
name: {name}
timeout_s: {timeout}
matrix:
  wind: [[-1, 0, 0]]
  seed: {seeds}
script:
  module: gcs_scripts.takeoff_land
  args: ["--alt", "3", "--hold", "{hold}", "--distance", "1", "--tolerance", "{tol}"]
figures:
  hover_err_m: {{from: script, key: hover_max_error_m}}
  landed: {{from: script, key: landed}}
  max_track_m: {{from: flight, fn: max_norm, a: sp_pos, b: true_pos, when: {{sp_kind: 3, armed: true}}}}
pass_if: "landed and hover_err_m < {tol}"
"""

OFFLINE = """\
name: offline-test
runner: offline
matrix:
  wind: [[0, 0, 0], [2, -1, 0]]
  seed: [1, 2]
exclude:
  - {wind: [2, -1, 0], seed: 2}
offline:
  duration_s: 18
  actions:
    - {t: 1.5, do: guided}
    - {t: 1.5, do: arm}
    - {t: 1.5, do: takeoff, alt: 3}
    - {t: 7, do: goto, pos: [2, 0, -3]}
    - {t: 10, do: land}
figures:
  landed: {from: script, key: landed}
  max_alt_m: {from: script, key: max_alt_m}
  max_track_m: {from: flight, fn: max_norm, a: sp_pos, b: true_pos, when: {sp_kind: 3, armed: true}}
  rms_est_pos_m: {from: flight, fn: rms_norm, a: est_pos, b: true_pos}
pass_if: "landed and max_alt_m > 2.5"
"""


def flight(name="t", seeds="[1]", hold=2, tol=0.5, timeout=150):
    return FLIGHT.format(name=name, seeds=seeds, hold=hold, tol=tol, timeout=timeout)


def run(text, out, **kw):
    return run_campaign(parse_campaign(text, "c.yaml"), text, out, **kw)


def rows(out) -> list[dict]:
    return Store(out).rows()


def processes_mentioning(text: str) -> list[int]:
    found = []
    for pid in os.listdir("/proc"):
        if pid.isdigit() and int(pid) != os.getpid():
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if text.encode() in cmd:
                found.append(int(pid))
    return found


def test_local_ray_two_workers_four_flights_concurrently(tmp_path):
    pytest.importorskip("ray")
    (tmp_path / "c.yaml").write_text(flight(name="ray4", seeds="[1, 2, 3, 4]"))
    out = tmp_path / "out"
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0",
               PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    r = subprocess.run([sys.executable, "-m", "sitl.campaign.cli", "run", str(tmp_path / "c.yaml"),
                        "--workers", "2", "--out", str(out)], capture_output=True, text=True,
                       timeout=400, env=env, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    rs = rows(out)
    assert len(rs) == 4 and all(x["status"] == "ok" and x["attempts"] == 1 for x in rs), rs
    assert json.loads((out / "manifest.json").read_text())["backend"] == "ray"
    # two at a time: some pair of runs overlapped in time, and overlapping runs had their own slot
    overlapping = [(a, b) for i, a in enumerate(rs) for b in rs[i + 1:]
                   if a["t_start"] < b["t_end"] and b["t_start"] < a["t_end"]]
    assert overlapping, [(x["t_start"], x["t_end"]) for x in rs]
    assert all(a["instance"] != b["instance"] for a, b in overlapping)
    assert not processes_mentioning(str(out))


def test_infra_error_is_retried_and_a_vehicle_failure_is_a_result(tmp_path, monkeypatch):
    monkeypatch.setenv(INJECT_ENV, "port_clash@1")       # attempt 1 finds its physics port taken
    assert run(flight(name="retry"), tmp_path / "a", backend="inline") == 0
    (r,) = rows(tmp_path / "a")
    assert r["status"] == "ok" and r["attempts"] == 2, r
    err = r["attempt_errors"][0]
    assert "port clash" in err and ("cannot bind" in err or "is in use" in err), err
    monkeypatch.delenv(INJECT_ENV)
    # 1 mm hover tolerance: the flight completes but misses it, the script exits 1
    assert run(flight(name="miss", tol=0.001), tmp_path / "b", backend="inline",
               fail_on_fail=True) == 1
    (r,) = rows(tmp_path / "b")
    assert r["status"] == "fail" and r["attempts"] == 1 and r["script_rc"] == 1, r
    assert r["figures"]["landed"] is True and r["figures"]["hover_err_m"] > 0.001
    assert (tmp_path / "b" / r["log_dir"]).glob("state-*/logs/*.flight")   # kept: it failed


def _as_from_a_shell() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _signal_state(pid: int | str = "self") -> str:
    try:
        lines = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return "signal state unknown"
    return ", ".join(x.replace("\t", " ") for x in lines if x.startswith(("SigBlk", "SigIgn")))


def test_interrupted_campaign_resumes_only_what_is_missing(tmp_path):
    (tmp_path / "c.yaml").write_text(OFFLINE)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "sitl.campaign.cli", "run", str(tmp_path / "c.yaml"),
           "--backend", "inline", "--out", str(out)]
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    # started as from a shell, where Ctrl-C reaches it: SIGINT at its default and unblocked
    # (a disposition or mask the test worker carries would be inherited across exec, and
    # Python installs no KeyboardInterrupt handler over an inherited SIG_IGN)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                         env=env, preexec_fn=_as_from_a_shell)
    t0 = time.monotonic()
    while len(rows(out)) < 1 and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    sig = _signal_state(p.pid)
    p.send_signal(signal.SIGINT)
    first_out = p.communicate(timeout=60)[0]
    assert p.returncode == 130, f"{first_out}\n(the driver's {sig}; worker's {_signal_state()})"
    before = rows(out)
    assert 1 <= len(before) < 3, first_out
    r = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert f"{len(before)} already finished, {3 - len(before)} to run" in r.stderr, r.stderr
    after = rows(out)
    assert len(after) == 3 and len({x["run_id"] for x in after}) == 3
    assert after[:len(before)] == before                  # the finished ones were not run again


def test_offline_runner_is_bit_identical_on_rerun(tmp_path):
    assert run(OFFLINE, tmp_path / "a", backend="inline") == 0
    assert run(OFFLINE, tmp_path / "b", backend="inline") == 0
    a, b = rows(tmp_path / "a"), rows(tmp_path / "b")
    assert [x["run_id"] for x in a] == [x["run_id"] for x in b]
    assert [x["figures"] for x in a] == [x["figures"] for x in b]          # exact floats
    assert all(x["status"] == "ok" for x in a), a
    by = {(x["seed"], x["wind_n"]): x["figures"] for x in a}
    assert by[(1, 0.0)]["rms_est_pos_m"] != by[(2, 0.0)]["rms_est_pos_m"]  # noise follows the seed
    assert by[(1, 0.0)]["max_track_m"] != by[(1, 2.0)]["max_track_m"]      # so does the wind


def test_timed_out_run_leaves_no_process_and_frees_its_ports(tmp_path):
    out = tmp_path / "out"
    assert run(flight(name="slow", hold=120, timeout=8), out, backend="inline") == 3
    (r,) = rows(out)
    assert r["status"] == "timeout" and r["attempts"] == 1, r
    time.sleep(0.5)              # orphans SIGTERMed by PDEATHSIG / SIGKILLed: reaped by init
    assert not processes_mentioning(str(out)), processes_mentioning(str(out))
    n = r["instance"]
    assert not is_claimed(n)
    assert all(udp_port_free(p) for p in range(physics_port(n), physics_port(n) + 10))
