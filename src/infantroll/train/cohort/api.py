"""The cohort trainer's entry points: train a cohort, train given folders, resume.

Where a cohort runs (its placement): split into stacked groups of contiguous seeds,
either all in this process, each group in its own thread, or each group in a process of
its own pinned to a core (:mod:`.processes`). The Python API trains in this process
unless asked (:data:`DEFAULT_PROCESSES`); ``infantroll train --cohort K`` uses one process
per usable core. The placement is recorded in each member's ``meta.json`` and reused on
resume.

Configs the cohort does not implement (:func:`~.support.cohort_support`) are trained one
after the other by :func:`infantroll.train.run.train`, with a warning saying why (a Warp
cohort refuses instead: the one-model trainer has no Warp worlds).
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from infantroll.machine import usable_core_ids
from infantroll.runfolder import CONFIG_FILE
from infantroll.torchutil import distribution_checks_off
from infantroll.train import provenance, run
from infantroll.train.cohort.members import member_dirs
from infantroll.train.cohort.processes import train_in_processes
from infantroll.train.cohort.support import CohortError, check_ready, cohort_support
from infantroll.train.cohort.trainer import CohortTrainer
from infantroll.train.config import TrainConfig, load_config
from infantroll.train.lock import run_lock

#: Stacked groups a cohort trained in one process is split into, each advanced by its own
#: thread (see ``_run``).
DEFAULT_GROUPS = 1
#: Processes the Python API trains a cohort in: 1, this one (the experiment runner's
#: workers train one cohort each). ``processes=None`` asks for one per usable core, at
#: most K, each training one group: what ``infantroll train --cohort K`` does.
DEFAULT_PROCESSES: int | None = 1


def cohort_configs(config: TrainConfig, k: int) -> list[TrainConfig]:
    """``config`` with seeds ``config.seed`` .. ``config.seed + k - 1``."""
    if int(k) != k or k < 1:
        raise CohortError(f"--cohort {k!r} is not allowed; expected an integer >= 1")
    return [replace(config, seed=config.seed + j) for j in range(int(k))]


def train_cohort(configs: Sequence[TrainConfig], out: Path | str, *, overwrite: bool = False,
                 progress: bool = True, groups: int | None = None,
                 processes: int | None = DEFAULT_PROCESSES) -> list[Path]:
    """Train ``configs`` as one cohort into ``out/seed<N>``; returns the run folders.

    ``processes``: how many processes train it (default :data:`DEFAULT_PROCESSES`, 1:
    this one, its ``groups`` in threads); ``None``: one per usable core, at most K. With
    more than one, each process trains one group of contiguous seeds, pinned to a core of
    its own, so ``groups`` is the number of processes (or left out). A Warp cohort is one
    process and one group. Configs the cohort does not implement (:func:`cohort_support`)
    are trained one after the other by :func:`infantroll.train.run.train`, with a
    warning saying why.
    """
    configs = list(configs)
    seeds = [c.seed for c in configs]
    if len(set(seeds)) != len(seeds):
        raise CohortError(f"seeds {seeds} repeat; each member needs its own seed<N> folder")
    return train_members(configs, member_dirs(Path(out), configs), overwrite=overwrite,
                         progress=progress, groups=groups, processes=processes)


def train_members(configs: Sequence[TrainConfig], run_dirs: Sequence[Path | str], *,
                  overwrite: bool = False, progress: bool = True, groups: int | None = None,
                  processes: int | None = DEFAULT_PROCESSES) -> list[Path]:
    """Train fresh run folders ``run_dirs`` (one per config) as one cohort.

    ``groups`` and ``processes`` place it as in :func:`train_cohort`. Each folder's
    writer lock is held for the whole training, by the process that trains it.
    Unsupported configs (:func:`cohort_support`) are trained one after the other by
    :func:`infantroll.train.run.train`, with a warning saying why.
    """
    configs, dirs = list(configs), [Path(d) for d in run_dirs]
    check_ready(configs)  # before any folder or lock file is made
    reason = cohort_support(configs)
    if reason and any(c.ppo.backend == "warp" for c in configs):
        # No fallback: the one-model trainer has no Warp worlds.
        raise CohortError(f"ppo.backend='warp' needs cohort training, which cannot train "
                          f"these configs: {reason}")
    if reason:
        warnings.warn(f"cohort training: {reason}; training each model on its own "
                      "(same results, slower)", stacklevel=2)
        return [run.train(c, d, overwrite=overwrite, progress=progress)
                for c, d in zip(configs, dirs, strict=True)]
    placement = _placement(configs, groups, processes)  # before any folder is made
    with contextlib.ExitStack() as locks:
        for d in dirs:
            locks.enter_context(run_lock(d))
        for c, d in zip(configs, dirs, strict=True):
            run.prepare_run(c, d, overwrite=overwrite)
        return _run(configs, dirs, locks, progress=progress, trust=True, placement=placement)


def resume_cohort(run_dirs: Sequence[Path | str], *, progress: bool = True,
                  trust: bool = False) -> list[Path]:
    """Continue an interrupted cohort from the newest checkpoint all members share, exactly."""
    dirs = [Path(d) for d in run_dirs]
    for d in dirs:
        if not (d / CONFIG_FILE).is_file():
            raise CohortError(f"{d} is not a run folder (no {CONFIG_FILE})")
    check_ready([load_config(d / CONFIG_FILE) for d in dirs])  # before the locks are taken
    with contextlib.ExitStack() as locks:
        for d in dirs:
            locks.enter_context(run_lock(d))
        configs = [load_config(d / CONFIG_FILE) for d in dirs]
        if all(provenance.run_status(d).finished for d in dirs):
            raise CohortError(f"every member of {dirs[0].parent} is already finished")
        reason = cohort_support(configs)
        if reason:
            raise CohortError(f"{reason}; resume each with `infantroll train --resume DIR`")
        saved = provenance.read_meta(dirs[0]).get("cohort", {})
        # Records from before processes were recorded: one process.
        placement = _placement(configs, int(saved.get("groups", DEFAULT_GROUPS)),
                               int(saved.get("processes", 1)))
        return _run(configs, dirs, locks, progress=progress, trust=trust,
                    placement=placement)


def _placement(configs: Sequence[TrainConfig], groups: int | None,
               processes: int | None) -> tuple[int, int]:
    """``(groups, processes)`` for ``configs``: at most K of each, checked.

    A Warp cohort is one group in one process (all its worlds in one batched device
    call). Several processes train one group each.
    """
    k = len(configs)
    for name, value in (("groups", groups), ("processes", processes)):
        if value is not None and (int(value) != value or value < 1):
            raise CohortError(f"{name}={value!r} is not allowed; expected an integer >= 1")
    if configs and configs[0].ppo.backend == "warp":
        for name, value in (("groups", groups), ("processes", processes)):
            if value not in (None, 1):
                raise CohortError(f"{name}={value!r}: ppo.backend='warp' trains a cohort "
                                  "as one group in one process (all its worlds in one "
                                  "batched device call)")
        return 1, 1
    count = min(len(usable_core_ids()) if processes is None else int(processes), k)
    if count == 1:
        return min(DEFAULT_GROUPS if groups is None else int(groups), k), 1
    if groups is not None and min(int(groups), k) != count:
        raise CohortError(f"groups={groups} with processes={count}: each process trains "
                          "one group; leave groups out, or train in one process")
    return count, count


def _run(configs: list[TrainConfig], dirs: list[Path], locks: contextlib.ExitStack, *,
         progress: bool, trust: bool, placement: tuple[int, int]) -> list[Path]:
    """Train the cohort as ``placement = (groups, processes)`` says; ``locks``: its locks.

    A model's numbers depend (in the last bits) on how many models share its stacked
    tensors, never on the others' values, so the grouping is part of the run: recorded
    in ``meta.json`` and reused on resume, whatever the machine. In one process the
    groups' threads overlap where MuJoCo's ``mj_step`` and torch's kernels release the
    GIL; in several (:mod:`.processes`), each group has a core, and takes its members'
    locks from ``locks`` (released here: the writer holds the lock).
    """
    count, processes = placement
    bounds = np.linspace(0, len(configs), count + 1).round().astype(int)
    parts = [slice(bounds[g], bounds[g + 1]) for g in range(count)]
    # The members' folder names let an interrupted experiment form the cohort again.
    info: dict[str, Any] = {"seeds": [c.seed for c in configs], "groups": count,
                            "processes": processes, "members": [d.name for d in dirs]}
    if processes > 1:
        locks.close()
        cores = usable_core_ids()
        return train_in_processes([(configs[p], dirs[p], {**info, "group": g})
                                   for g, p in enumerate(parts)], cores,
                                  progress=progress, trust=trust)
    trainers: list[CohortTrainer] = []
    with distribution_checks_off():
        try:
            # Built one after the other: make_agent seeds torch's and numpy's global RNGs.
            for g, part in enumerate(parts):
                # One group: its physics alone is threaded; several: one thread per group.
                trainers.append(CohortTrainer(configs[part], dirs[part], trust=trust,
                                              progress=progress and g == 0,
                                              threads=None if count == 1 else 1,
                                              cohort={**info, "group": g}))
            if count == 1:
                return trainers[0].learn()
            with ThreadPoolExecutor(count) as pool:
                done = list(pool.map(CohortTrainer.learn, trainers))
            return [d for part in done for d in part]
        finally:
            for trainer in trainers:
                trainer.close()
