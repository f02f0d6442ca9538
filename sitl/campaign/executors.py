"""Where attempts run: `InlineExecutor` (this process, one at a time; no Ray, for debugging and
determinism) and `RayExecutor` (Ray Core tasks: a local Ray started with N workers, or a
cluster at `address`). Both run `sitl.campaign.runners.run_attempt` through `attempt_task`,
which turns the runner's InfraError into a value, so a retry is the driver's decision (Ray's own
retries are off: `max_retries=0`), and a lost worker comes back as an infrastructure error too.
"""
from __future__ import annotations

import os
import traceback
from collections import deque


def attempt_task(camp, scn, attempt_dir, attempt) -> dict:
    """run_attempt with failures as values: {"infra": why} / {"crash": traceback} / the row."""
    import signal
    from sitl.campaign.runners import InfraError, run_attempt
    if signal.getsignal(signal.SIGCHLD) == signal.SIG_IGN:      # Ray's subreaper mode sets it
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
    try:
        return {"row": run_attempt(camp, scn, attempt_dir, attempt)}
    except InfraError as exc:
        return {"infra": str(exc)}
    except Exception:
        return {"crash": traceback.format_exc(limit=8)}


class InlineExecutor:
    name = "inline"

    def __init__(self):
        self.capacity = 1
        self._queue: deque = deque()
        self.hosts = [os.uname().nodename]

    def submit(self, key, camp, scn, attempt_dir, attempt) -> None:
        self._queue.append((key, (camp, scn, attempt_dir, attempt)))

    def pending(self) -> int:
        return len(self._queue)

    def wait_one(self):
        key, args = self._queue.popleft()
        return key, attempt_task(*args)

    def close(self) -> None:
        self._queue.clear()


class RayExecutor:
    name = "ray"

    def __init__(self, workers: int | None, cpus_per_run: float, address: str | None = None):
        import ray
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        # Ray starts workers at nice 15 by default; a SITL pair in lockstep starved by every
        # other process on the host runs several times slower (seen: 6x on a loaded 2-core
        # machine). A cluster started with `ray start` needs RAY_worker_niceness=0 set there.
        os.environ.setdefault("RAY_worker_niceness", "0")
        self.ray = ray
        self._started = not ray.is_initialized()
        if self._started:
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                n = workers or max(1, int((os.cpu_count() or 1) // max(cpus_per_run, 1)))
                ray.init(num_cpus=n * cpus_per_run, include_dashboard=False,
                         log_to_driver=False)
        total = ray.cluster_resources().get("CPU", 1)
        self.capacity = max(1, int(total // cpus_per_run)) if workers is None or address \
            else int(workers)
        self.hosts = sorted({n["NodeManagerHostname"] for n in ray.nodes() if n.get("Alive")})
        self._task = ray.remote(num_cpus=cpus_per_run, max_retries=0)(attempt_task)
        self._refs: dict = {}

    def submit(self, key, camp, scn, attempt_dir, attempt) -> None:
        self._refs[self._task.remote(camp, scn, str(attempt_dir), attempt)] = key

    def pending(self) -> int:
        return len(self._refs)

    def wait_one(self):
        ray = self.ray
        (ref,), _ = ray.wait(list(self._refs), num_returns=1)
        key = self._refs.pop(ref)
        try:
            return key, ray.get(ref)
        except (ray.exceptions.WorkerCrashedError, ray.exceptions.NodeDiedError,
                ray.exceptions.RaySystemError, ray.exceptions.ObjectLostError) as exc:
            return key, {"infra": f"worker lost: {type(exc).__name__}: {str(exc)[:200]}"}
        except ray.exceptions.RayTaskError as exc:
            return key, {"crash": str(exc)[:2000]}

    def close(self) -> None:
        for ref in list(self._refs):
            self.ray.cancel(ref, force=True)
        self._refs.clear()
        if self._started:
            self.ray.shutdown()


def make_executor(backend: str, workers: int | None, cpus_per_run: float, address: str | None):
    if backend == "inline":
        return InlineExecutor()
    try:
        import ray  # noqa: F401
    except ImportError:
        raise SystemExit("sitl-campaign: Ray is not installed (pip install 'pysitl[campaign]'), "
                         "or use --backend inline") from None
    return RayExecutor(workers, cpus_per_run, address)


__all__ = ["InlineExecutor", "RayExecutor", "attempt_task", "make_executor"]
