"""A cohort's groups in processes of their own: one pinned process per group.

Everything but MuJoCo's ``mj_step`` holds the GIL, so a cohort's groups in threads of
one process share one core's worth of Python; in processes of their own, each pinned to
a core (:func:`infantroll.machine.pin_to_core`) with one physics and one torch thread,
they use every core, as the experiment runner's workers do. A member's numbers depend on
which models share its stacked tensors (its group), not on the process that trains them,
so a group trains in a process exactly as in a thread.

Each process takes its group's writer locks (the writer holds the lock), pins itself,
trains the group and reports its run folders, or one line saying what failed, through a
pipe. The parent waits for all; when one fails or dies (``kill -9``), it stops the
others and raises :class:`~.support.CohortError`. A process whose parent is gone stops
within a second (:func:`infantroll.machine.exit_with_parent`), so none is orphaned.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from collections.abc import Sequence
from multiprocessing.connection import Connection, wait
from multiprocessing.process import BaseProcess
from pathlib import Path
from typing import Any, cast

from infantroll.machine import exit_with_parent, limit_native_threads, pin_to_core
from infantroll.torchutil import distribution_checks_off
from infantroll.train.cohort.support import CohortError
from infantroll.train.cohort.trainer import CohortTrainer
from infantroll.train.config import TrainConfig
from infantroll.train.lock import run_lock


def train_in_processes(parts: Sequence[tuple[list[TrainConfig], list[Path], dict[str, Any]]],
                       cores: Sequence[int], *, progress: bool, trust: bool) -> list[Path]:
    """Train each ``(configs, run_dirs, cohort_record)`` group in a process of its own.

    Group ``g`` runs pinned to ``cores[g % len(cores)]``; only the first shows a progress
    bar. Returns every group's run folders, in order.

    Raises
    ------
    CohortError
        If a group's process fails (its error in one line) or dies; the others are
        stopped, and every member resumes from its last checkpoint.
    """
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: safe with torch
    procs: list[BaseProcess] = []
    pipes: list[Connection] = []
    try:
        for g, (configs, dirs, record) in enumerate(parts):
            receive, send = context.Pipe(duplex=False)
            proc = context.Process(target=_train_group, daemon=True, name=f"cohort-group{g}",
                                   args=(send, cores[g % len(cores)], os.getpid(), configs,
                                         dirs, record, trust, progress and g == 0))
            proc.start()
            send.close()  # the child's end; ours would keep the pipe open after it died
            procs.append(proc)
            pipes.append(receive)
        done = _wait(procs, pipes, [[c.seed for c in p[0]] for p in parts])
    finally:
        for child in procs:
            if child.is_alive():
                child.terminate()
        for child in procs:
            child.join()
    return [d for part in done for d in part]


def _wait(procs: list[BaseProcess], pipes: list[Connection], seeds: list[list[int]]
          ) -> list[list[Path]]:
    """Each process's run folders, as they end; the first failure raises."""
    done: dict[int, list[Path]] = {}
    while len(done) < len(procs):
        pending = {procs[g].sentinel: g for g in range(len(procs)) if g not in done}
        for ready in wait(list(pending)):
            g = pending[cast(int, ready)]  # a sentinel: wait() returns what it was given
            procs[g].join()
            report = _report(pipes[g])
            if report is not None and report[0] == "ok":
                done[g] = [Path(d) for d in report[1]]
                continue
            what = report[1] if report is not None else _death(procs[g].exitcode)
            raise CohortError(f"the process training seeds {_span(seeds[g])} {what}; the "
                              "other groups were stopped, and every member resumes from its "
                              "last checkpoint (`infantroll train --cohort K --resume DIR`)")
    return [done[g] for g in range(len(procs))]


def _report(pipe: Connection) -> Any:
    """What a process that ended sent: ``("ok", dirs)``, ``("error", line)`` or None."""
    try:
        return pipe.recv() if pipe.poll() else None
    except EOFError:  # it died before sending (poll() is true at the end of the pipe too)
        return None


def _death(code: int | None) -> str:
    """How a process that reported nothing ended."""
    if code is not None and code < 0:
        with contextlib.suppress(ValueError):
            return f"was killed ({signal.Signals(-code).name})"
    return f"ended without a result (exit status {code})"


def _span(seeds: list[int]) -> str:
    return f"{seeds[0]}-{seeds[-1]}" if len(seeds) > 1 else str(seeds[0])


def _train_group(pipe: Connection, core: int, parent: int, configs: list[TrainConfig],
                 dirs: list[Path], record: dict[str, Any], trust: bool,
                 progress: bool) -> None:
    """A group's process: pin, lock its folders, train, report through ``pipe``."""
    pin_to_core(core)
    limit_native_threads(1)
    exit_with_parent(parent)
    try:
        with contextlib.ExitStack() as locks, distribution_checks_off():
            for d in dirs:
                locks.enter_context(run_lock(d))
            trainer = CohortTrainer(configs, dirs, trust=trust, progress=progress,
                                    threads=1, cohort=record)
            try:
                trained = trainer.learn()
            finally:
                trainer.close()
        pipe.send(("ok", [str(d) for d in trained]))
    except BaseException as err:  # Ctrl-C too: the parent reports it in one line
        pipe.send(("error", f"failed: {type(err).__name__}: {err}".splitlines()[0]))
        raise SystemExit(1) from None
