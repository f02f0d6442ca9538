"""Host-wide SITL slots and process hygiene for many vehicles on one machine (tests, campaigns).

A slot is a `sitl --instance N`. Its UDP block is 9002+10N .. 9011+10N (ArduPilot's stride of
ten): physics at +0 (`sitl.jsonlink.physics_port`), ground-station links at +1, +2, ... These
ports lie below Linux's ephemeral range, so a port the OS hands out never lands on them.

`claim_instance` holds an exclusive `fcntl.flock` on `<tmp>/pysitl-slots/N.lock` for as long as
the returned `Slot` is open: every process on the host that claims through here (pytest workers,
Ray workers, several campaign drivers) gets a different N, and the kernel drops the lock when the
holder dies, so a crash leaks no slot. A locked slot is then bind-probed: ports held by a
foreign process (a `sitl` started by hand, a leftover) make the claim skip the slot.

`die_with_parent` (a `preexec_fn`) makes a child get SIGTERM when its parent dies, even by
SIGKILL (Linux prctl PR_SET_PDEATHSIG); `descendants`/`kill_tree` end a whole process tree.
"""
from __future__ import annotations

import ctypes
import errno
import fcntl
import os
import signal
import socket
import sys
import tempfile
import threading
from pathlib import Path

from sitl.jsonlink import physics_port

BLOCK = 10                                   # UDP ports per instance, from physics_port(N)
SLOT_DIR = Path(os.environ.get("SITL_SLOT_DIR", Path(tempfile.gettempdir()) / "pysitl-slots"))
_PR_SET_PDEATHSIG = 1
_local = threading.Lock()


def udp_port_free(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


class Slot:
    """A claimed instance: `instance`, `ports` (its UDP block), open until `release()`."""

    def __init__(self, instance: int, fd: int):
        self.instance, self._fd = instance, fd
        base = physics_port(instance)
        self.physics_port = base
        self.ports = list(range(base, base + BLOCK))

    def gcs_port(self, k: int = 0) -> int:
        """The k-th ground-station port of the block (k = 0..BLOCK-2)."""
        if not 0 <= k < BLOCK - 1:
            raise ValueError(f"a slot has {BLOCK - 1} ground-station ports")
        return self.physics_port + 1 + k

    @property
    def held(self) -> bool:
        return self._fd is not None

    def release(self) -> None:
        if self._fd is not None:
            os.close(self._fd)               # closing the descriptor drops the flock
            self._fd = None

    def __enter__(self) -> Slot:
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def __repr__(self) -> str:
        return f"Slot(instance={self.instance}, held={self.held})"


def _try_lock(n: int) -> int | None:
    SLOT_DIR.mkdir(parents=True, exist_ok=True)
    fd = os.open(SLOT_DIR / f"{n}.lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EACCES):
            return None
        raise
    os.ftruncate(fd, 0)
    os.write(fd, f"{os.getpid()}\n".encode())
    return fd


def is_claimed(n: int) -> bool:
    """Whether a live process holds slot n's lock now."""
    fd = _try_lock(n)
    if fd is None:
        return True
    os.close(fd)
    return False


def claim_instance(first: int, last: int, start: int | None = None, ports: int = BLOCK) -> Slot:
    """Lock and return the first instance in first..last (round robin from `start`) that no
    other claimant holds and whose first `ports` UDP ports are free. Raises RuntimeError if none."""
    n_range = last - first + 1
    start = first if start is None else first + (start - first) % n_range
    with _local:                             # flock is per open file, threads need this too
        for i in range(n_range):
            n = first + (start - first + i) % n_range
            fd = _try_lock(n)
            if fd is None:
                continue
            base = physics_port(n)
            if all(udp_port_free(p) for p in range(base, base + ports)):
                return Slot(n, fd)
            os.close(fd)
    raise RuntimeError(f"no free sitl instance in {first}..{last} (all locked or ports busy)")


def claim_instances(first: int, last: int, count: int, start: int | None = None,
                    ports: int = BLOCK) -> list[Slot]:
    """Lock `count` consecutive instances n..n+count-1 within first..last (for `sitl --count`),
    each as `claim_instance` would; the first such block round robin from `start`. Raises
    RuntimeError if there is none."""
    n_range = last - first + 1 - (count - 1)
    if count < 1 or n_range < 1:
        raise ValueError(f"no block of {count} instances in {first}..{last}")
    start = first if start is None else first + (start - first) % n_range
    with _local:
        for i in range(n_range):
            n = first + (start - first + i) % n_range
            held: list[Slot] = []
            for m in range(n, n + count):
                fd = _try_lock(m)
                if fd is None:
                    break
                held.append(Slot(m, fd))
                base = physics_port(m)
                if not all(udp_port_free(q) for q in range(base, base + ports)):
                    break
            else:
                return held
            for sl in held:
                sl.release()
    raise RuntimeError(f"no {count} free consecutive sitl instances in {first}..{last}")


# -- process hygiene ------------------------------------------------------------------------------
def die_with_parent(sig: int = signal.SIGTERM) -> None:
    """preexec_fn: deliver `sig` to this child when the thread that forked it ends (Linux; a
    no-op elsewhere). Call it from a thread that lives as long as the child should."""
    if not sys.platform.startswith("linux"):
        return
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    if os.getppid() == 1:                    # the parent died before prctl took effect
        os.kill(os.getpid(), sig)


def _children_map() -> dict[int, list[int]]:
    kids: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                stat = f.read()
        except OSError:
            continue
        ppid = int(stat[stat.rindex(b")") + 2:].split()[1])
        kids.setdefault(ppid, []).append(int(entry))
    return kids


def descendants(pid: int) -> list[int]:
    """Every live descendant of `pid` (from /proc), parents before children."""
    kids, out, todo = _children_map(), [], [pid]
    while todo:
        for c in kids.get(todo.pop(0), []):
            out.append(c)
            todo.append(c)
    return out


def kill_tree(pid: int, sig: int = signal.SIGKILL) -> list[int]:
    """Send `sig` to `pid` and all its descendants (snapshot taken first: children that set up
    their own sessions are reached too); returns the pids signalled."""
    pids = [pid] + descendants(pid)
    for p in pids:
        try:
            os.kill(p, sig)
        except ProcessLookupError:
            pass
    return pids


def pids_alive(pids) -> list[int]:
    """The pids of `pids` that still exist and are not zombies."""
    alive = []
    for p in pids:
        try:
            with open(f"/proc/{p}/stat", "rb") as f:
                stat = f.read()
        except OSError:
            continue
        if stat[stat.rindex(b")") + 2:][:1] != b"Z":
            alive.append(p)
    return alive


__all__ = ["BLOCK", "SLOT_DIR", "Slot", "claim_instance", "descendants", "die_with_parent", "is_claimed",
           "kill_tree", "pids_alive", "udp_port_free"]
