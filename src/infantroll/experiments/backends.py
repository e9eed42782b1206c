"""Where jobs run: a local process pool, a Ray cluster, or inline (for debugging).

Every backend runs the same :func:`infantroll.experiments.jobs.run_job`. A backend
hands out at most :meth:`slots` jobs at a time and reports finished ones as
:class:`~infantroll.experiments.jobs.JobResult`; a worker that dies (killed, out of
memory, segfault) comes back as a failed result too, so the runner never loses a job.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
from collections import deque
from collections.abc import Hashable, Iterator
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import dataclass, replace
from typing import Any, Protocol

from infantroll.experiments.jobs import Job, JobResult, read_state, run_job
from infantroll.machine import exit_with_parent, limit_native_threads, usable_cores

BACKENDS: tuple[str, ...] = ("local", "ray", "inline")


class Backend(Protocol):
    """What the runner needs from a backend."""

    def slots(self) -> int:
        """How many jobs may be in flight at once."""

    def submit(self, job: Job, attempt: int) -> Hashable:
        """Start ``job``; returns a handle."""

    def wait(self, timeout: float) -> list[tuple[Hashable, JobResult]]:
        """Finished jobs (possibly none after ``timeout`` seconds)."""

    def running(self) -> int:
        """Jobs that are running now (best estimate)."""

    def close(self) -> None:
        """Stop workers and release resources."""


def _crashed(job: Job, attempt: int, err: BaseException) -> JobResult:
    return JobResult(job.job_id, ok=False, attempt=attempt,
                     error=f"worker lost: {type(err).__name__}: {err}")


@dataclass(frozen=True)
class ResourcePlan:
    """How a local run uses this machine: parallel jobs and threads per job."""

    cores: int
    workers: int
    blas_threads: int

    def describe(self) -> str:
        """One line saying what was chosen and why."""
        over = " (more workers than cores: they will share)" if self.workers > self.cores \
            else ""
        return (f"{self.workers} worker(s) on {self.cores} usable core(s){over}; per job "
                f"{self.blas_threads} BLAS/OpenMP thread(s) and torch threads from "
                "ppo.torch_threads (1 by default: a 64x64 policy trains no faster on more, "
                "and the thread count can change floating-point results)")


def plan_resources(n_jobs: int, workers: int | None = None,
                   cores: int | None = None) -> ResourcePlan:
    """Workers = ``workers`` or one per usable core, never more than the jobs to run.

    Training is one process per job (a job's physics, policy and update run in one
    thread), so one job per core is what uses the machine; cores left over when there
    are fewer jobs than cores go to the jobs' BLAS/OpenMP threads.
    """
    cores = cores or usable_cores()
    chosen = workers or max(1, min(cores, n_jobs))
    return ResourcePlan(cores=cores, workers=chosen, blas_threads=max(1, cores // chosen))


def _init_worker(blas_threads: int = 1) -> None:
    # Before torch starts its thread pools in the fresh process; a worker whose runner
    # was killed stops instead of writing on into run folders the next runner resumes.
    limit_native_threads(blas_threads)
    exit_with_parent(os.getppid())


class LocalBackend:
    """A process pool on this machine (spawned processes: safe with torch).

    Parameters
    ----------
    workers : int or None
        Parallel jobs; None uses every core.
    """

    def __init__(self, workers: int | None = None, blas_threads: int = 1) -> None:
        self._workers = workers or usable_cores()
        self._blas_threads = blas_threads
        self._pool: ProcessPoolExecutor | None = None
        self._futures: dict[Future[JobResult], tuple[Job, int]] = {}

    def slots(self) -> int:
        """The pool size."""
        return self._workers

    def _executor(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self._workers,
                                             mp_context=multiprocessing.get_context("spawn"),
                                             initializer=_init_worker,
                                             initargs=(self._blas_threads,))
        return self._pool

    def submit(self, job: Job, attempt: int) -> Hashable:
        """Queue ``job`` in the pool."""
        future = self._executor().submit(run_job, job, attempt)
        self._futures[future] = (job, attempt)
        return future

    def wait(self, timeout: float) -> list[tuple[Hashable, JobResult]]:
        """Collect finished futures; a broken pool fails its jobs and is rebuilt."""
        if not self._futures:
            return []
        done, _ = wait_futures(list(self._futures), timeout=timeout,
                               return_when=FIRST_COMPLETED)
        out: list[tuple[Hashable, JobResult]] = []
        lost: list[tuple[Future[JobResult], Job, int, BaseException]] = []
        for future in done:
            job, attempt = self._futures.pop(future)
            try:
                out.append((future, future.result()))
            except BrokenProcessPool as err:
                lost.append((future, job, attempt, err))
            except Exception as err:  # e.g. a job description that cannot be pickled
                out.append((future, _crashed(job, attempt, err)))
        if lost and self._pool is not None:
            out += self._lost_with_pool(lost)
        return out

    def _lost_with_pool(self, lost: list[tuple[Future[JobResult], Job, int, BaseException]]
                        ) -> list[tuple[Hashable, JobResult]]:
        """Results of the jobs a broken pool failed; the ones it only took down are marked.

        When one worker dies the pool terminates (SIGTERM) every other worker and fails
        their jobs too. Those jobs did nothing wrong: they are ``collateral`` and the
        runner retries them without spending one of their retries.
        """
        assert self._pool is not None
        processes = dict(getattr(self._pool, "_processes", None) or {})
        self._pool.shutdown(wait=True, cancel_futures=True)  # joins them: exit codes known
        self._pool = None
        out: list[tuple[Hashable, JobResult]] = []
        for future, job, attempt, err in lost:
            state = read_state(job)
            proc = processes.get(state.get("pid")) if state.get("attempt") == attempt else None
            taken_down = proc is None or proc.exitcode == -signal.SIGTERM
            result = _crashed(job, attempt, err)
            out.append((future, replace(result, collateral=True) if taken_down else result))
        return out

    def running(self) -> int:
        """Jobs in flight, capped by the pool size."""
        return min(len(self._futures), self._workers)

    def close(self) -> None:
        """Shut the pool down (queued jobs are cancelled)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None
        self._futures.clear()


class InlineBackend:
    """Runs each job in the calling process, one at a time (debugging, tests)."""

    def __init__(self) -> None:
        self._queue: deque[tuple[int, Job, int]] = deque()
        self._next = 0

    def slots(self) -> int:
        """One job at a time."""
        return 1

    def submit(self, job: Job, attempt: int) -> Hashable:
        """Queue ``job``; it runs in :meth:`wait`."""
        self._next += 1
        self._queue.append((self._next, job, attempt))
        return self._next

    def wait(self, timeout: float) -> list[tuple[Hashable, JobResult]]:
        """Run the oldest queued job to the end."""
        if not self._queue:
            return []
        handle, job, attempt = self._queue.popleft()
        return [(handle, run_job(job, attempt))]

    def running(self) -> int:
        """The job being run, if any."""
        return min(len(self._queue), 1)

    def close(self) -> None:
        """Drop queued jobs."""
        self._queue.clear()


#: Loopback address every service of a Ray instance started here binds to.
LOOPBACK = "127.0.0.1"
#: Ray reads this at import (every Ray process: driver, GCS, raylet, agents, workers):
#: "0" makes its node address the loopback one instead of the machine's external address.
_RAY_CLUSTER_ENV = "RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"


@contextmanager
def _loopback_only(ray: Any) -> Iterator[None]:
    """While a local instance starts: every Ray service binds to 127.0.0.1 only.

    ``ray.init(address="local")`` otherwise binds its GCS, raylet and dashboard-agent
    services to every interface (or the external address), so anyone who can reach this
    machine could submit tasks. Ray's own switch for a loopback-only node is the
    environment variable above; the processes it starts inherit it, and the driver's
    copy of the constant (read when ``ray`` was imported) is set for the duration.
    """
    from ray._private import ray_constants

    old_env = os.environ.get(_RAY_CLUSTER_ENV)
    old_flag = ray_constants.ENABLE_RAY_CLUSTER
    os.environ[_RAY_CLUSTER_ENV] = "0"
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        yield
    finally:
        ray_constants.ENABLE_RAY_CLUSTER = old_flag
        if old_env is None:
            os.environ.pop(_RAY_CLUSTER_ENV, None)
        else:
            os.environ[_RAY_CLUSTER_ENV] = old_env


def import_ray() -> Any:
    """The ``ray`` module, or a ValueError that says how to install it."""
    try:
        import ray
    except ImportError:
        raise ValueError("the ray backend needs Ray: pip install -e '.[cluster]' (or pip "
                         "install 'ray[default]'), or use --backend local") from None
    return ray


class RayBackend:
    """Ray tasks, one CPU each, on an existing cluster or a new local instance.

    Parameters
    ----------
    address : str or None
        Cluster address (``ray start --head`` prints it; ``"auto"`` finds a local
        one). None starts a new local instance, private to this machine (every service
        on 127.0.0.1, no dashboard), shut down again by :meth:`close`.
    workers : int or None
        Most jobs in flight; None uses every CPU of the cluster (re-read as nodes
        join). On a multi-node cluster the experiment folder must be on a filesystem
        every node sees at the same path, and ``infantroll`` must be installed there.
    """

    def __init__(self, address: str | None = None, workers: int | None = None) -> None:
        ray = import_ray()
        self._ray = ray
        self._workers = workers
        self._owns = False
        if not ray.is_initialized():
            if address is None:
                with _loopback_only(ray):
                    ray.init(address="local", num_cpus=workers, include_dashboard=False,
                             dashboard_host=LOOPBACK, _node_ip_address=LOOPBACK,
                             log_to_driver=False)
            else:
                ray.init(address=address, log_to_driver=False)
            self._owns = True
        # max_retries=0: retries are the runner's, so both backends count them alike.
        self._task = ray.remote(num_cpus=1, max_retries=0)(run_job)
        self._refs: dict[Any, tuple[Job, int]] = {}

    def _cluster_cpus(self) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1)))

    def slots(self) -> int:
        """``workers``, or the cluster's CPUs."""
        return self._workers or self._cluster_cpus()

    def submit(self, job: Job, attempt: int) -> Hashable:
        """Submit ``job`` as a Ray task."""
        ref = self._task.remote(job, attempt)
        self._refs[ref] = (job, attempt)
        return ref

    def wait(self, timeout: float) -> list[tuple[Hashable, JobResult]]:
        """Collect finished tasks; a lost worker or node fails its job."""
        if not self._refs:
            return []
        ready, _ = self._ray.wait(list(self._refs), num_returns=1, timeout=timeout)
        out = []
        for ref in ready:
            job, attempt = self._refs.pop(ref)
            try:
                out.append((ref, self._ray.get(ref)))
            except Exception as err:  # RayError subclasses: worker crash, OOM, node died
                out.append((ref, _crashed(job, attempt, err)))
        return out

    def running(self) -> int:
        """Tasks in flight, capped by the cluster's CPUs."""
        return min(len(self._refs), self._cluster_cpus()) if self._refs else 0

    def close(self) -> None:
        """Cancel unfinished tasks; shut down a local instance this backend started."""
        for ref in list(self._refs):
            self._ray.cancel(ref, force=True)
        self._refs.clear()
        if self._owns:
            self._ray.shutdown()


def check_backend(name: str, *, address: str | None = None,
                  workers: int | None = None) -> None:
    """Check :func:`make_backend`'s arguments without starting a backend.

    Raises
    ------
    ValueError
        On an unknown name, ``workers < 1``, an address given to a backend other
        than ray, or if Ray is not installed (checked before anything is written).
    """
    if name not in BACKENDS:
        raise ValueError(f"backend={name!r} is not allowed; expected one of {list(BACKENDS)}")
    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers} is not allowed; expected an integer >= 1")
    if address is not None and name != "ray":
        raise ValueError(f"--address only applies to --backend ray (got backend={name!r})")
    if name == "ray":
        import_ray()


def make_backend(name: str, *, address: str | None = None, workers: int | None = None,
                 blas_threads: int = 1) -> Backend:
    """A backend by name (``local``, ``ray`` or ``inline``).

    Raises
    ------
    ValueError
        On an unknown name, ``workers < 1``, an address given to a backend other than
        ray, or if Ray is not installed.
    """
    check_backend(name, address=address, workers=workers)
    if name == "ray":
        return RayBackend(address, workers)
    if name == "inline":
        return InlineBackend()
    return LocalBackend(workers, blas_threads)
