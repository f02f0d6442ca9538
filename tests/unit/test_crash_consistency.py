"""SIGKILL during parameter and mission saves (issue #15 item 2, storage part).

A child process runs the autopilot's own storage code (ParamStore.set -> save, MissionStore.replace)
in a tight loop of new versions and is killed with SIGKILL at a random moment, many times over, on
the same state dir. After each kill the files are loaded as the autopilot loads them at start-up:
they must load without a warning and be one complete version (old or new, never a mix, never
truncated), and no temp file may survive the next start.

Version k of the parameters sets P_1..P_n to base_i + k one after the other (each set() is one
save): a loaded state is complete when it is "P_1..P_j at k, P_j+1..P_n at k-1". Version k of the
mission is 200 items all at altitude k.
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

from autopilot.mission.store import MissionStore
from autopilot.params.store import ParamStore, load_schema

REPO = Path(__file__).resolve().parents[2]
KILLS = 30
N_ITEMS = 200
# float parameters with a wide range: base + k stays valid for many thousands of versions
PARAMS = ("WPNAV_SPEED", "WPNAV_SPEED_UP", "WPNAV_SPEED_DN", "WPNAV_RADIUS", "RTL_ALT")

CHILD = r"""
import sys
from pathlib import Path
from autopilot.mission.items import MissionItem
from autopilot.mission.store import MissionStore
from autopilot.params.store import ParamStore, load_schema
d = Path(sys.argv[1]); names = sys.argv[2].split(","); k = int(sys.argv[3])
p = ParamStore(load_schema(), storage_path=d / "params.parm")
ms = MissionStore(d)
base = {n: p.meta(n).min for n in names}
print("ready", flush=True)
k -= 1                          # version k may be half written (the last kill): write it again
while True:
    k += 1
    for n in names:
        p.set(n, base[n] + k)
    ms.replace(0, [MissionItem(i, 6, 16, 0, 1, 0.0, 0.0, 0.0, 0.0, -353632620 + i, 1491652370,
                               float(k), 0) for i in range(%d)])
    print(k, flush=True)
""" % N_ITEMS


def _check(state: Path, names, base):
    """Load as the autopilot does; return the parameter version loaded (the newest of P_1)."""
    p = ParamStore(load_schema(), storage_path=state / "params.parm")
    assert p.load_warnings == [], p.load_warnings
    ks = [round(p.get(n) - base[n]) for n in names]
    # each P_i is either the newest version or one behind, and the newer ones form a prefix
    assert all(ks[i] in (ks[0], ks[0] - 1) for i in range(len(ks))), ks
    assert ks == sorted(ks, reverse=True), ks
    ms = MissionStore(state)
    assert ms.load_warnings == [], ms.load_warnings
    items = ms.items(0)
    if items:
        assert len(items) == N_ITEMS and len({it.z for it in items}) == 1, len(items)
    assert not list(state.glob(".*.*")), list(state.glob(".*"))     # temps removed on load
    return ks[0], (items[0].z if items else None)


def test_sigkill_during_saves_leaves_old_or_new_complete(tmp_path):
    state = tmp_path / "state"
    state.mkdir()
    metas = load_schema()
    base = {n: metas[n].min for n in PARAMS}
    p0 = ParamStore(metas, storage_path=state / "params.parm")          # version 0
    for n in PARAMS:
        assert p0.set(n, base[n]) == (True, "")
    env = dict(os.environ, PYTHONPATH=f"{REPO}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    rng = random.Random(2)
    k, versions, mid_write = 0, [], 0
    t0 = time.monotonic()
    for _ in range(KILLS):
        child = subprocess.Popen([sys.executable, "-c", CHILD, str(state), ",".join(PARAMS),
                                  str(k)], stdout=subprocess.PIPE, text=True, env=env, cwd=REPO)
        try:
            assert child.stdout.readline().strip() == "ready"
            time.sleep(rng.uniform(0.0, 0.15))
            os.kill(child.pid, signal.SIGKILL)
            out = child.communicate(timeout=10)[0]
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
        last_done = max([int(x) for x in out.split()] or [k])
        temps = list(state.glob(".*.*"))
        mid_write += bool(temps)
        kp, zm = _check(state, PARAMS, base)
        # what was loaded is the last complete version or the one being written when killed
        assert last_done <= kp <= last_done + 1 or kp == k, (k, last_done, kp)
        if zm is not None:
            assert last_done - 1 <= zm <= last_done + 1, (last_done, zm)
        versions.append(kp)
        k = kp
    dt = time.monotonic() - t0
    print(f"\n{KILLS} SIGKILLs in {dt:.1f} s, versions reached {versions[-1]}, "
          f"{mid_write} kills left a temp file (killed mid-write); every load complete")
    assert versions[-1] >= KILLS // 2 and mid_write > 0      # it really was writing
