"""A `sitl` launcher as a subprocess, for end-to-end tests and scripts: free ports, start, wait,
stop, state dir and output.

    with SitlProcess(tmp_path, airframe="os4", speedup=0, links=1) as s:
        run_my_client(f"udpin:127.0.0.1:{s.gcs_port}")

Each process gets an `--instance` whose physics port (9002 + 10 N, `sitl.jsonlink`) is free at
start (a `sitl` left over from an interrupted run, or one started by hand, would otherwise make
simbridge exit with "cannot bind"); the search starts at a pid-dependent offset so that two
concurrent test runs are unlikely to collide, and skips every busy port. Ground-station links are
`udpout` to free local UDP ports (the client listens with `udpin:`). `params` are written into the
state dir's `params.parm` before start (the autopilot loads them as stored parameters).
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

REPO = Path(__file__).resolve().parents[1]
FIRST_INSTANCE, LAST_INSTANCE = 11, 200           # 0..10 are left to people running `sitl` by hand

_lock = threading.Lock()
_next = FIRST_INSTANCE + os.getpid() % (LAST_INSTANCE - FIRST_INSTANCE)


def udp_port_free(port: int, host: str = "127.0.0.1") -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind((host, port))
        except OSError:
            return False
    return True


def free_udp_port(host: str = "127.0.0.1") -> int:
    """A UDP port nobody holds now (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def next_instance() -> int:
    """The next instance number in FIRST..LAST (round robin) whose physics port is free now."""
    global _next
    n_range = LAST_INSTANCE - FIRST_INSTANCE + 1
    with _lock:
        for _ in range(n_range):
            n = _next
            _next = FIRST_INSTANCE + (n + 1 - FIRST_INSTANCE) % n_range
            if udp_port_free(physics_port(n)):
                return n
    raise RuntimeError(f"no free sitl instance in {FIRST_INSTANCE}..{LAST_INSTANCE}")


class SitlProcess:
    """A running `sitl` launcher (simbridge + autopilot) on a free instance.

    workdir:  folder for the state dir (`state-N`) and the output log (`sitl-N.log`)
    links:    number of `udpout` ground-station links to fresh free ports, or a list of ports
    params:   {name: value} stored in the state dir before start
    faults:   `--fault` specs ("gps.mode=lost@30"); seed, wind: as the `sitl` flags
    extra:    further launcher arguments
    Attributes: instance, sysid, gcs_ports (gcs_port = the first), state_dir, out_path, proc.
    """

    def __init__(self, workdir: Path, *, airframe: str = "os4", speedup: float = 0,
                 links: int | list[int] = 1, params: dict[str, float] | None = None,
                 faults=(), seed: int | None = None, wind=None, extra=(),
                 instance: int | None = None, mavlink_urls=(), cwd: Path | None = None):
        workdir = Path(workdir)
        self.instance = next_instance() if instance is None else int(instance)
        self.sysid = sysid_for(self.instance)
        self.airframe = airframe
        self.gcs_ports = ([free_udp_port() for _ in range(links)] if isinstance(links, int)
                          else [int(p) for p in links])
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
            cmd += ["--wind", ",".join(str(float(w)) for w in wind)]
        for f in faults:
            cmd += ["--fault", f]
        cmd += [str(a) for a in extra]
        self.cmd = cmd
        self.out_path = workdir / f"sitl-{self.instance}.log"
        workdir.mkdir(parents=True, exist_ok=True)
        self._out = open(self.out_path, "w")
        self.proc = subprocess.Popen(cmd, stdout=self._out, stderr=subprocess.STDOUT,
                                     cwd=cwd or REPO)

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
        return self.proc.returncode

    def __enter__(self) -> SitlProcess:
        return self

    def __exit__(self, *exc) -> None:
        if self.running():
            self.stop()


__all__ = ["REPO", "SitlProcess", "free_udp_port", "next_instance", "udp_port_free"]
