"""A `sitl` launcher as a subprocess, for end-to-end tests and scripts: free ports, start, wait,
stop, state dir and output.

    with SitlProcess(tmp_path, airframe="os4", speedup=0, links=1) as s:
        run_my_client(f"udpin:127.0.0.1:{s.gcs_port}")

Each process claims an `--instance` slot (`sitl.slots.claim_instance`): a lock file per slot
held while the process runs, so concurrent test runs and campaign workers on one host never get
the same instance, and a bind probe of the slot's UDP block (9002 + 10 N ..), so a `sitl` left
over from an interrupted run or started by hand is skipped too. The search starts at a
pid-dependent offset. Ground-station links are `udpout` to the slot's own ports 9003 + 10 N, ...
(the client listens with `udpin:`). `params` are written into the state dir's `params.parm`
before start (the autopilot loads them as stored parameters). The launcher gets SIGTERM if the
process that started it dies (`sitl.slots.die_with_parent`), so a killed test run leaves no sitl.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

from sitl.jsonlink import physics_port
from sitl.ports import sysid_for
from sitl.slots import (Slot, claim_instance, claim_instances, die_with_parent, is_claimed,
                        udp_port_free)

REPO = Path(__file__).resolve().parents[1]
FIRST_INSTANCE, LAST_INSTANCE = 11, 200           # 0..10 are left to people running `sitl` by hand

_lock = threading.Lock()
_next = FIRST_INSTANCE + os.getpid() % (LAST_INSTANCE - FIRST_INSTANCE)


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port nobody holds now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def next_instance() -> int:
    """The next instance number in FIRST..LAST (round robin) whose physics port is free and
    whose slot nobody has claimed now (not held: prefer `claim()` when starting a process)."""
    global _next
    n_range = LAST_INSTANCE - FIRST_INSTANCE + 1
    with _lock:
        for _ in range(n_range):
            n = _next
            _next = FIRST_INSTANCE + (n + 1 - FIRST_INSTANCE) % n_range
            if udp_port_free(physics_port(n)) and not is_claimed(n):
                return n
    raise RuntimeError(f"no free sitl instance in {FIRST_INSTANCE}..{LAST_INSTANCE}")


def claim() -> Slot:
    """Claim (lock) the next free instance slot in FIRST..LAST, round robin; release() it when
    its process has ended."""
    global _next
    n_range = LAST_INSTANCE - FIRST_INSTANCE + 1
    with _lock:
        slot = claim_instance(FIRST_INSTANCE, LAST_INSTANCE, start=_next)
        _next = FIRST_INSTANCE + (slot.instance + 1 - FIRST_INSTANCE) % n_range
    return slot


def claim_block(count: int) -> list[Slot]:
    """Claim `count` consecutive instance slots in FIRST..LAST (a `sitl --count` launch)."""
    global _next
    n_range = LAST_INSTANCE - FIRST_INSTANCE + 1
    with _lock:
        slots = claim_instances(FIRST_INSTANCE, LAST_INSTANCE, count, start=_next)
        _next = FIRST_INSTANCE + (slots[-1].instance + 1 - FIRST_INSTANCE) % n_range
    return slots


class SitlProcess:
    """A running `sitl` launcher (simbridge + autopilot) on a free instance.

    workdir:  folder for the state dir (`state-N`) and the output log (`sitl-N.log`)
    links:    number of `udpout` ground-station links to fresh free ports, or a list of ports
    params:   {name: value} stored in the state dir before start
    faults:   `--fault` specs ("gps.mode=lost@30"); seed, wind: as the `sitl` flags
    extra:    further launcher arguments
    instance: a given instance number (not claimed); slot: a claimed `sitl.slots.Slot` to use
              (released by stop()); neither: a slot is claimed here
    Attributes: instance, slot, sysid, gcs_ports (gcs_port = the first), state_dir, out_path,
    proc, cmd.
    """

    def __init__(self, workdir: Path, *, airframe: str = "os4", speedup: float = 0,
                 links: int | list[int] = 1, params: dict[str, float] | None = None,
                 faults=(), seed: int | None = None, wind=None, extra=(),
                 instance: int | None = None, mavlink_urls=(), cwd: Path | None = None,
                 slot: Slot | None = None):
        workdir = Path(workdir)
        if slot is None and instance is None:
            slot = claim()
        self.slot: Slot | None = slot
        self.instance = self.slot.instance if self.slot else int(instance)
        self.sysid = sysid_for(self.instance)
        self.airframe = airframe
        if isinstance(links, int):
            self.gcs_ports = [self.slot.gcs_port(k) if self.slot and k < 9 else free_udp_port()
                              for k in range(links)]
        else:
            self.gcs_ports = [int(p) for p in links]
        self.gcs_port = self.gcs_ports[0] if self.gcs_ports else None
        self.state_dir = workdir / f"state-{self.instance}"
        if params:
            self.state_dir.mkdir(parents=True, exist_ok=True)
            with open(self.state_dir / "params.parm", "a") as f:
                for name, value in params.items():
                    f.write(f"{name} {value!r}\n")
        cmd = [sys.executable, "-m", "sitl.launcher", "--airframe", airframe,
               "--speedup", str(speedup), "--instance", str(self.instance),
               "--state-dir", str(self.state_dir)]
        for p in self.gcs_ports:
            cmd += ["--mavlink", f"udpout:127.0.0.1:{p}"]
        for url in mavlink_urls:
            cmd += ["--mavlink", url]
        if seed is not None:
            cmd += ["--seed", str(seed)]
        if wind is not None:
            cmd += ["--wind=" + ",".join(str(float(w)) for w in wind)]   # "=": a leading minus
        for f in faults:
            cmd += ["--fault", f]
        cmd += [str(a) for a in extra]
        self.cmd = cmd
        self.out_path = workdir / f"sitl-{self.instance}.log"
        workdir.mkdir(parents=True, exist_ok=True)
        self._out = open(self.out_path, "w")
        try:
            self.proc = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT,
                                         cwd=cwd or REPO, preexec_fn=die_with_parent)
        except BaseException:
            self._release()
            raise

    # -- state --------------------------------------------------------------------------------
    def running(self) -> bool:
        return self.proc.poll() is None

    def output(self) -> str:
        """Everything the launcher and its two children printed so far."""
        if not self._out.closed:
            self._out.flush()
        return self.out_path.read_text()

    def logs(self) -> list[Path]:
        """The autopilot's flight logs in the state dir, oldest first."""
        return sorted((self.state_dir / "logs").glob("*.flight"))

    def url(self, k: int = 0) -> str:
        """The pymavlink URL a client listens on for link k."""
        return f"udpin:127.0.0.1:{self.gcs_ports[k]}"

    def wait_ready(self, timeout: float = 60.0, text: str = "sitl:") -> None:
        """Until the launcher printed its banner (`text`); raise if it exited first."""
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            if text in self.output():
                return
            if not self.running():
                raise RuntimeError(f"sitl exited early ({self.proc.returncode}):\n"
                                   f"{self.output()[-2000:]}")
            time.sleep(0.05)
        raise TimeoutError(f"sitl printed no {text!r} within {timeout:g} s")

    # -- end ----------------------------------------------------------------------------------
    def stop(self, sig=signal.SIGTERM, timeout: float = 15.0) -> int:
        """Send `sig` (SIGTERM), wait, return the exit code; kill and raise if it hangs."""
        try:
            if self.proc.poll() is None:
                self.proc.send_signal(sig)
                try:
                    self.proc.wait(timeout)
                except subprocess.TimeoutExpired:
                    self.proc.kill()
                    self.proc.wait(5)
                    raise AssertionError("sitl did not stop within the timeout") from None
        finally:
            if not self._out.closed:
                self._out.close()
            if self.proc.poll() is not None:
                self._release()
        return self.proc.returncode

    def _release(self) -> None:
        if self.slot is not None:
            self.slot.release()

    def __enter__(self) -> SitlProcess:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()


__all__ = ["REPO", "SitlProcess", "claim", "claim_block", "free_udp_port", "next_instance",
           "udp_port_free"]
