"""Run a whole experiment: expand the spec, run the jobs, retry, aggregate, report failures.

Re-running the same command is safe and cheap: finished jobs are skipped, partial ones
resume from their checkpoints, failed ones get a fresh set of retries, and the tables
are rebuilt from every finished run. Failures never vanish: each is listed at the end
with its error, kept in ``jobs/<job>.json`` (with the traceback), ``status.json`` and
the ``runs``/``jobs`` tables, and makes :func:`run_experiment` raise
:class:`ExperimentFailed` after the tables are written.
"""

from __future__ import annotations

import json
import os
import socket
from collections import deque
from collections.abc import Callable, Hashable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table
from rich.text import Text

from infantroll.atomic import atomic_write_text
from infantroll.experiments.backends import (
    Backend,
    check_backend,
    make_backend,
    plan_resources,
)
from infantroll.experiments.jobs import (
    Job,
    JobResult,
    expand_jobs,
    is_done,
    read_state,
    write_state,
)
from infantroll.experiments.presets import load_spec
from infantroll.experiments.progress import ProgressView
from infantroll.experiments.results import (
    ResultsMismatch,
    check_results,
    claim_results,
    export_run,
    in_results,
    link_results,
    results_dir_for,
    spec_differences,
    sync_results,
    union_spec,
    update_results,
)
from infantroll.experiments.spec import ExperimentSpec, read_spec_file, save_spec
from infantroll.experiments.tables import aggregate
from infantroll.runfolder import (
    JOBS_DIR,
    RUNNER_HOLDER_FILE,
    RUNNER_LOCK_FILE,
    SPEC_FILE,
    STATUS_FILE,
    RunError,
)

_POLL_S = 1.0


class ExperimentFailed(RunError):
    """Some jobs failed after every retry; the rest finished and the tables are written.

    Attributes
    ----------
    exp_dir : pathlib.Path
        The experiment folder.
    failures : dict of str to str
        Error message per failed job id.
    """

    def __init__(self, exp_dir: Path, failures: dict[str, str]) -> None:
        self.exp_dir = exp_dir
        self.failures = dict(failures)
        listing = "; ".join(f"{k}: {v}" for k, v in sorted(failures.items()))
        super().__init__(f"{len(failures)} job(s) of {exp_dir} failed ({listing}); details "
                         f"in {exp_dir / STATUS_FILE} and {exp_dir / JOBS_DIR}/. Re-run the "
                         "same command to retry them")


@dataclass(frozen=True)
class Outcome:
    """What one call of the scheduler did."""

    results: dict[str, JobResult]
    attempts: dict[str, int]


# -- the experiment folder -------------------------------------------------------------
def _differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    return sorted(k for k in set(a) | set(b) if a.get(k) != b.get(k))


def claim_folder(exp_dir: Path, spec: ExperimentSpec) -> ExperimentSpec:
    """Save the resolved spec as ``experiment.toml``, or check it matches the saved one.

    A spec that differs from the saved one only in its seeds extends the study: the
    folder's spec becomes the union of both seed lists (finished runs are kept).

    Returns
    -------
    ExperimentSpec
        The spec the folder now holds.

    Raises
    ------
    ValueError
        If the folder holds a different experiment.
    """
    path = exp_dir / SPEC_FILE
    if not path.is_file():
        exp_dir.mkdir(parents=True, exist_ok=True)
        save_spec(path, spec)
        return spec
    saved = read_spec_file(path)
    if saved.to_dict() == spec.to_dict():
        return saved
    if saved.name == spec.name and not spec_differences(saved, spec) and (
            {c.preset for c in saved.all_conditions()}
            == {c.preset for c in spec.all_conditions()}):
        merged = union_spec(saved, spec)
        save_spec(path, merged)
        return merged
    diff = _differences(saved.to_dict(), spec.to_dict())
    raise ValueError(f"{exp_dir} holds another experiment ({saved.name!r}; the specs "
                     f"differ in {diff}); choose another --out, or continue that one "
                     f"with `infantroll experiment run {path} --out {exp_dir}`")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _runner_holder(path: Path) -> str:
    """``host H, pid P, since T`` of the runner that holds an experiment folder."""
    try:
        info = json.loads(path.read_text())
        return f"pid {info['pid']} on {info['host']}, since {info['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "holder unknown: it is still starting"


@contextmanager
def runner_lock(exp_dir: Path) -> Iterator[None]:
    """Keep two runners out of one experiment folder (creating it).

    An OS lock (``flock``) on ``.runner.lock``: taken before the runner writes anything,
    and dropped by the OS however its holder ends, so a runner killed with ``kill -9``
    never blocks the next one. ``.runner.lock.json`` names the holder for the message.

    Raises
    ------
    RunError
        At once, without waiting, if another runner holds the folder (one line naming it).
    """
    from filelock import FileLock, Timeout

    exp_dir.mkdir(parents=True, exist_ok=True)
    holder = exp_dir / RUNNER_HOLDER_FILE
    lock = FileLock(str(exp_dir / RUNNER_LOCK_FILE), timeout=0)
    try:
        lock.acquire()
    except Timeout:
        raise RunError(f"another runner ({_runner_holder(holder)}) works on {exp_dir}; wait "
                       "for it to finish, or stop it, then run the same command again") from None
    try:
        atomic_write_text(holder, json.dumps({
            "pid": os.getpid(), "host": socket.gethostname(),
            "started": datetime.now(UTC).isoformat(timespec="seconds")}))
        yield
    finally:
        holder.unlink(missing_ok=True)
        lock.release()


def _python_alive(pid: int) -> bool:
    """True if ``pid`` runs a Python process on this host (a live worker, not a reuse)."""
    try:
        return b"python" in Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return _pid_alive(pid) and not Path("/proc").is_dir()


def check_no_orphans(jobs: Sequence[Job]) -> None:
    """Refuse to start a job that a process of a killed runner is still running.

    Raises
    ------
    RunError
        Naming the job and the process.
    """
    host = socket.gethostname()
    busy = []
    for job in jobs:
        state = read_state(job)
        pid = state.get("pid")
        if (state.get("status") == "running" and state.get("host") == host and pid
                and pid != os.getpid() and _python_alive(int(pid))):
            busy.append(f"{job.job_id} (pid {pid})")
    if busy:
        raise RunError(f"still running from an earlier runner: {', '.join(busy)}; wait for "
                       "those processes to end (or stop them), then run again")


# -- scheduling ------------------------------------------------------------------------
def schedule(jobs: Sequence[Job], backend: Backend, *, retries: int,
             view: ProgressView, on_done: Callable[[Job], None] | None = None) -> Outcome:
    """Run ``jobs`` on ``backend``; a failed job runs again up to ``retries`` times.

    ``on_done`` is called in this process with every job that finished. The members of
    a cohort (``job.cohort``) are queued first once their leader has ended, so that a
    cohort's evaluations finish, and its compact results land, before the next cohort
    trains (a leader that gave up leaves its members to train alone).

    Returns
    -------
    Outcome
        The last result and the number of attempts of every job.
    """
    queue = deque(jobs)
    attempts: dict[str, int] = {}
    results: dict[str, JobResult] = {}
    in_flight: dict[Hashable, Job] = {}
    while queue or in_flight:
        while queue and len(in_flight) < backend.slots():
            job = queue.popleft()
            attempts[job.job_id] = attempts.get(job.job_id, 0) + 1
            in_flight[backend.submit(job, attempts[job.job_id])] = job
        for handle, result in backend.wait(_POLL_S):
            job = in_flight.pop(handle)
            n = attempts[job.job_id]
            if result.ok:
                results[job.job_id] = result
                write_state(job, attempts=n)
                view.finished(job, result)
                if on_done is not None:
                    on_done(job)
            elif n <= retries or result.collateral:
                if result.collateral:
                    attempts[job.job_id] = n - 1  # taken down with another worker
                view.retrying(job, result, n)
                queue.append(job)
                continue
            else:
                results[job.job_id] = result
                _record_failure(job, result, n)
                view.gave_up(job, result)
            queue.extendleft(reversed(job.cohort))
        view.refresh(backend.running(), backend.slots())
    return Outcome(results, attempts)


def training_first(jobs: Sequence[Job]) -> list[Job]:
    """``jobs`` with those whose training is finished (evaluation and analysis left) last.

    Training is the long part, so it starts first and the short jobs fill the other
    workers around it; each part keeps its order (the spec's).
    """
    from infantroll.train.provenance import run_status

    return sorted(jobs, key=lambda job: run_status(job.run_dir).finished)


def _record_failure(job: Job, result: JobResult, attempts: int) -> None:
    # A worker that died could not write its own state; the runner does it for it.
    tb = result.traceback or read_state(job).get("traceback")
    write_state(job, status="failed", attempts=attempts, error=result.error, traceback=tb)


# -- reporting -------------------------------------------------------------------------
def _failures(jobs: Sequence[Job]) -> dict[str, str]:
    out = {}
    for job in jobs:
        state = read_state(job)
        if state.get("status") == "failed":
            out[job.job_id] = str(state.get("error"))
    return out


def write_status(exp_dir: Path, spec: ExperimentSpec, jobs: Sequence[Job],
                 results: Path | None = None, kept: Sequence[str] = ()) -> dict[str, Any]:
    """Write ``status.json``: counts and every failure with its error.

    ``kept`` are jobs done only in the results folder (their run folders are elsewhere).
    """
    done = [j.job_id for j in jobs if is_done(j)]
    failures = _failures(jobs)
    status = {
        "name": spec.name, "jobs": len(jobs), "done": len(done), "failed": len(failures),
        "in_results_only": sorted(kept),
        "not_done": sorted({j.job_id for j in jobs} - set(done) - set(failures) - set(kept)),
        "failures": [{"job": k, "error": v, "state": f"{JOBS_DIR}/{k}.json"}
                     for k, v in sorted(failures.items())],
        "tables": "tables/",
        "results": str(results) if results is not None else None,
    }
    atomic_write_text(exp_dir / STATUS_FILE, json.dumps(status, indent=2))
    return status


def _print_failures(console: Console, failures: dict[str, str], exp_dir: Path) -> None:
    table = Table(title=f"failed jobs ({len(failures)}); tracebacks in {exp_dir / 'jobs'}/")
    table.add_column("job")
    table.add_column("error", overflow="fold")
    for name, error in sorted(failures.items()):
        table.add_row(Text(name), Text(error))  # Text: no markup parsing of "[Errno 2]"
    console.print(table)


def _results_hook(spec: ExperimentSpec, results: Path,
                  console: Console) -> Callable[[Job], None]:
    """Export a finished job into the results folder and refresh its summaries."""
    def hook(job: Job) -> None:
        try:
            export_run(spec, job, results)
            update_results(results)
        except (OSError, ValueError, KeyError, ResultsMismatch) as err:
            # The run itself is fine; the final sync_results tries again (and raises).
            console.print(f"results of {job.job_id} not yet in {results}: {err}",
                          highlight=False, markup=False, soft_wrap=True)
    return hook


# -- entry point -----------------------------------------------------------------------
def run_experiment(spec: str | Path | ExperimentSpec, out: str | Path, *,
                   backend: str = "local", address: str | None = None,
                   workers: int | None = None, console: Console | None = None,
                   live: bool | None = None, raise_on_failure: bool = True,
                   cohort: int = 0, results: str | Path | None = None) -> Path:
    """Run every job of an experiment, then aggregate its tables.

    Parameters
    ----------
    spec : str, pathlib.Path or ExperimentSpec
        A spec file, a preset name (``quick``, ``paper``) or a spec.
    out : str or pathlib.Path
        Experiment folder (created; must hold no other experiment).
    backend : {"local", "ray", "inline"}
        ``local``: process pool on this machine. ``ray``: Ray tasks (one CPU each) on
        the cluster at ``address``, or on a new local instance if ``address`` is None.
        ``inline``: in this process, one job at a time (debugging).
    address : str or None
        Ray cluster address (``ray`` backend only).
    workers : int or None
        Jobs in parallel; None = one per usable core but no more than the jobs to run
        (local; the choice is printed, see
        :func:`~infantroll.experiments.backends.plan_resources`) or every cluster CPU
        (ray).
    console : rich.console.Console or None
        Where progress goes (default stdout).
    live : bool or None
        Live progress bar on/off; None = only on a terminal.
    raise_on_failure : bool
        Raise :class:`ExperimentFailed` (after aggregating) if any job failed.
    cohort : int
        Train jobs that share preset and budget in cohorts of up to this many models,
        one cohort per worker (:mod:`infantroll.experiments.cohorts`); 0: off.
    results : str, pathlib.Path or None
        Compact results folder (:mod:`infantroll.experiments.results`), kept up to date
        as jobs finish; None: the one used before, else ``<out>/results``. It may hold
        runs of other sittings of the same study (other seeds), which stay.

    Returns
    -------
    pathlib.Path
        The experiment folder (tables in ``tables/``).

    Raises
    ------
    ValueError
        Invalid spec or backend settings, or a folder holding another experiment, or a
        results folder holding another study or other package versions.
    ExperimentFailed
        If jobs failed after their retries (the others finished; tables are written).
    """
    check_backend(backend, address=address, workers=workers)
    spec = spec if isinstance(spec, ExperimentSpec) else load_spec(spec)
    exp_dir = Path(out).resolve()
    console = console or Console()
    # Nothing is written before these two: a results folder it may not write into is
    # refused first (the lock would make the experiment folder), then a second runner.
    check_results(Path(results) if results is not None else results_dir_for(exp_dir), spec)
    with runner_lock(exp_dir):
        spec = claim_folder(exp_dir, spec)
        results_dir = link_results(exp_dir, results)
        claim_results(results_dir, spec)
        jobs = expand_jobs(spec, exp_dir)
        # A job is done here, or in the results folder (from another machine or sitting).
        pending = [j for j in jobs if not is_done(j)]
        kept = {j.job_id for j in pending if in_results(j, results_dir)}
        todo = [j for j in pending if j.job_id not in kept]
        check_no_orphans(todo)
        console.print(f"experiment {spec.name!r}: {len(jobs)} jobs, {len(jobs) - len(todo)} "
                      f"already done ({len(kept)} of them only in {results_dir}), "
                      f"{len(todo)} to run ({backend} backend) -> {exp_dir}",
                      highlight=False, markup=False, soft_wrap=True)
        if todo:
            _run_todo(spec, jobs, todo, results_dir, _Launch(backend, address, workers,
                                                             cohort, live), console)
        aggregate(spec, exp_dir, jobs)
        sync_results(spec, jobs, results_dir, [j.job_id for j in jobs if is_done(j)])
        status = write_status(exp_dir, spec, jobs, results_dir, sorted(kept))
    failures = {f["job"]: f["error"] for f in status["failures"]}
    if failures:
        _print_failures(console, failures, exp_dir)
        if raise_on_failure:
            raise ExperimentFailed(exp_dir, failures)
    return exp_dir


@dataclass(frozen=True)
class _Launch:
    """How :func:`run_experiment` was asked to run its jobs."""

    backend: str
    address: str | None
    workers: int | None
    cohort: int
    live: bool | None


def _run_todo(spec: ExperimentSpec, jobs: Sequence[Job], todo: Sequence[Job], results: Path,
              launch: _Launch, console: Console) -> None:
    """Run the jobs ``todo`` of ``jobs`` on a backend made for them, then close it."""
    plan = plan_resources(len(todo), launch.workers)
    workers = launch.workers
    if launch.backend == "local":
        console.print(f"local backend: {plan.describe()}", highlight=False, markup=False,
                      soft_wrap=True)
        workers = plan.workers
    runner = make_backend(launch.backend, address=launch.address, workers=workers,
                          blas_threads=plan.blas_threads)
    queue = list(todo)
    if launch.cohort:
        from infantroll.experiments.cohorts import plan_cohorts

        grouped = plan_cohorts(todo, launch.cohort)
        console.print(grouped.describe(), highlight=False, markup=False, soft_wrap=True)
        queue = grouped.first  # members are queued when their leader ends
    queue = training_first(queue)
    try:
        with ProgressView(len(jobs), len(jobs) - len(todo), console=console,
                          live=launch.live) as view:
            hook = _results_hook(spec, results, console)
            schedule(queue, runner, retries=spec.retries, view=view, on_done=hook)
    finally:
        runner.close()
