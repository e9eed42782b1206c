"""The cohort trainer's entry points: train a cohort, train given folders, resume.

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

from infantroll.runfolder import CONFIG_FILE
from infantroll.torchutil import distribution_checks_off
from infantroll.train import provenance, run
from infantroll.train.cohort.members import member_dirs
from infantroll.train.cohort.support import CohortError, check_ready, cohort_support
from infantroll.train.cohort.trainer import CohortTrainer
from infantroll.train.config import TrainConfig, load_config
from infantroll.train.lock import run_lock

#: Stacked groups a cohort is split into, each advanced by its own thread (see ``_run``).
DEFAULT_GROUPS = 1


def cohort_configs(config: TrainConfig, k: int) -> list[TrainConfig]:
    """``config`` with seeds ``config.seed`` .. ``config.seed + k - 1``."""
    if int(k) != k or k < 1:
        raise CohortError(f"--cohort {k!r} is not allowed; expected an integer >= 1")
    return [replace(config, seed=config.seed + j) for j in range(int(k))]


def train_cohort(configs: Sequence[TrainConfig], out: Path | str, *, overwrite: bool = False,
                 progress: bool = True, groups: int | None = None) -> list[Path]:
    """Train ``configs`` as one cohort into ``out/seed<N>``; returns the run folders.

    Configs the cohort does not implement (:func:`cohort_support`) are trained one after
    the other by :func:`infantroll.train.run.train`, with a warning saying why.
    """
    configs = list(configs)
    seeds = [c.seed for c in configs]
    if len(set(seeds)) != len(seeds):
        raise CohortError(f"seeds {seeds} repeat; each member needs its own seed<N> folder")
    return train_members(configs, member_dirs(Path(out), configs), overwrite=overwrite,
                         progress=progress, groups=groups)


def train_members(configs: Sequence[TrainConfig], run_dirs: Sequence[Path | str], *,
                  overwrite: bool = False, progress: bool = True,
                  groups: int | None = None) -> list[Path]:
    """Train fresh run folders ``run_dirs`` (one per config) as one cohort.

    Each folder's writer lock is held for the whole training. Unsupported configs
    (:func:`cohort_support`) are trained one after the other by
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
    groups = _warp_groups(configs, groups)
    with contextlib.ExitStack() as stack:
        for d in dirs:
            stack.enter_context(run_lock(d))
        for c, d in zip(configs, dirs, strict=True):
            run.prepare_run(c, d, overwrite=overwrite)
        return _run(configs, dirs, progress=progress, trust=True, groups=groups)


def resume_cohort(run_dirs: Sequence[Path | str], *, progress: bool = True,
                  trust: bool = False) -> list[Path]:
    """Continue an interrupted cohort from the newest checkpoint all members share, exactly."""
    dirs = [Path(d) for d in run_dirs]
    for d in dirs:
        if not (d / CONFIG_FILE).is_file():
            raise CohortError(f"{d} is not a run folder (no {CONFIG_FILE})")
    check_ready([load_config(d / CONFIG_FILE) for d in dirs])  # before the locks are taken
    with contextlib.ExitStack() as stack:
        for d in dirs:
            stack.enter_context(run_lock(d))
        configs = [load_config(d / CONFIG_FILE) for d in dirs]
        if all(provenance.run_status(d).finished for d in dirs):
            raise CohortError(f"every member of {dirs[0].parent} is already finished")
        reason = cohort_support(configs)
        if reason:
            raise CohortError(f"{reason}; resume each with `infantroll train --resume DIR`")
        saved = provenance.read_meta(dirs[0]).get("cohort", {})
        return _run(configs, dirs, progress=progress, trust=trust,
                    groups=int(saved.get("groups", DEFAULT_GROUPS)))


def _warp_groups(configs: Sequence[TrainConfig], groups: int | None) -> int | None:
    """``groups`` as asked; a Warp cohort is one group (all its worlds in one device call)."""
    if not configs or configs[0].ppo.backend != "warp":
        return groups
    if groups not in (None, 1):
        raise CohortError(f"groups={groups!r}: ppo.backend='warp' trains a cohort as one "
                          "group (all its worlds in one batched device call)")
    return 1


def _group_count(configs: list[TrainConfig], groups: int | None) -> int:
    """How many stacked groups: ``groups`` (default :data:`DEFAULT_GROUPS`), at most K."""
    groups = _warp_groups(configs, groups)
    groups = min(DEFAULT_GROUPS if groups is None else int(groups), len(configs))
    if groups < 1:
        raise CohortError(f"groups={groups!r} is not allowed; expected an integer >= 1")
    return groups


def _run(configs: list[TrainConfig], dirs: list[Path], *, progress: bool, trust: bool,
         groups: int | None) -> list[Path]:
    """Train the cohort as ``groups`` stacked groups, each in its own thread.

    A model's numbers depend (in the last bits) on how many models share its stacked
    tensors, never on the others' values, so the grouping is part of the run: fixed by
    ``groups`` (default :data:`DEFAULT_GROUPS`), recorded in ``meta.json`` and reused on
    resume, whatever the machine. The groups' threads overlap: MuJoCo's ``mj_step`` and
    torch's kernels release the GIL.
    """
    count = _group_count(configs, groups)
    bounds = np.linspace(0, len(configs), count + 1).round().astype(int)
    # The members' folder names let an interrupted experiment form the cohort again.
    info: dict[str, Any] = {"seeds": [c.seed for c in configs], "groups": count,
                            "members": [d.name for d in dirs]}
    trainers: list[CohortTrainer] = []
    with distribution_checks_off():
        try:
            # Built one after the other: make_agent seeds torch's and numpy's global RNGs.
            for g in range(count):
                part = slice(bounds[g], bounds[g + 1])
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
