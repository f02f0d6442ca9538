"""Host-wide slots: two processes never hold the same instance, a dead holder's slot is free at
once, a foreign process on a slot's ports makes the claim skip it; kill_tree reaches children
in their own sessions."""
from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest

from sitl import slots
from sitl.jsonlink import physics_port

HOLD = """
import sys, time
from sitl.slots import claim_instance
s = claim_instance({a}, {b})
print(s.instance, flush=True)
time.sleep(60)
"""


@pytest.fixture(autouse=True)
def own_slot_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(slots, "SLOT_DIR", tmp_path / "slots")


def _holder(tmp_path, a, b):
    env = {"SITL_SLOT_DIR": str(tmp_path / "slots"), "PYTHONPATH": ":".join(sys.path)}
    p = subprocess.Popen([sys.executable, "-c", HOLD.format(a=a, b=b)], stdout=subprocess.PIPE,
                         text=True, env=env)
    return p, int(p.stdout.readline())


def test_another_process_holds_a_slot_until_it_dies(tmp_path):
    p, n = _holder(tmp_path, 150, 151)
    try:
        with slots.claim_instance(150, 151) as mine:
            assert mine.instance != n
            with pytest.raises(RuntimeError, match="no free sitl instance"):
                slots.claim_instance(150, 151)
    finally:
        p.kill()
        p.wait()
    with slots.claim_instance(n, n) as again:                   # freed by the kernel at death
        assert again.instance == n


def test_a_foreign_port_holder_is_skipped(tmp_path):
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", physics_port(160) + 1))         # a port of the block, not +0
        with slots.claim_instance(160, 161) as s:
            assert s.instance == 161 and s.gcs_port(0) == physics_port(161) + 1


def test_kill_tree_reaches_a_grandchild_in_its_own_session():
    code = ("import subprocess, sys, time; subprocess.Popen([sys.executable, '-c', "
            "'import time; time.sleep(60)'], start_new_session=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code])
    for _ in range(100):
        kids = slots.descendants(p.pid)
        if kids:
            break
        time.sleep(0.05)
    assert len(kids) == 1
    slots.kill_tree(p.pid)
    p.wait(5)
    for _ in range(100):
        if not slots.pids_alive(kids):
            break
        time.sleep(0.05)
    assert not slots.pids_alive(kids)


def test_die_with_parent_ends_an_orphan(tmp_path):
    """A child started with die_with_parent gets SIGTERM when its parent is SIGKILLed."""
    code = ("import subprocess, sys, time\nfrom sitl.slots import die_with_parent\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], "
            "preexec_fn=die_with_parent, start_new_session=True)\n"
            "print(c.pid, flush=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                         env={"PYTHONPATH": ":".join(sys.path)})
    child = int(p.stdout.readline())
    p.kill()
    p.wait()
    for _ in range(100):
        if not slots.pids_alive([child]):
            break
        time.sleep(0.05)
    assert not slots.pids_alive([child])
