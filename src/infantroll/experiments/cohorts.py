"""Grouping an experiment's jobs into cohorts (``infantroll experiment run --cohort K``).

Jobs whose runs share every PPO setting and the budget (the preset, ``total_timesteps``,
``checkpoint_every``; body ages and seeds may differ) and that the cohort trainer
implements are grouped, in spec order, into cohorts of at most ``K``. A cohort is
scheduled as one job, its *leader* (the first member), whose training stage trains every
member's run folder together (:func:`infantroll.train.cohort.train_members`, or
:func:`~infantroll.train.cohort.resume_cohort` for interrupted ones) and which then
evaluates and analyses its own run; the other members are queued as soon as the leader
has ended (ahead of the next cohort), as ordinary jobs whose training stage finds their
runs finished. On every backend a cohort takes one
worker (on Ray, one task).
"""

from __future__ import annotations

import json
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, replace

from infantroll.experiments.jobs import Job


@dataclass(frozen=True)
class CohortPlan:
    """The jobs to schedule first (leaders and ungrouped jobs), those after, and why."""

    first: list[Job]
    later: list[Job]
    cohorts: list[tuple[str, ...]]
    alone: list[str]

    def describe(self) -> str:
        """One line on what was grouped."""
        sizes = [len(c) for c in self.cohorts]
        members = sum(sizes)
        return (f"cohort training: {members} jobs in {len(sizes)} cohorts (sizes "
                f"{sizes or '-'}), {len(self.alone)} trained alone")


def _key(job: Job) -> str:
    c = job.config
    return json.dumps({"preset": c.preset, "ppo": c.to_dict()["ppo"],
                       "total_timesteps": c.total_timesteps,
                       "checkpoint_every": c.checkpoint_every}, sort_keys=True, default=str)


def plan_cohorts(jobs: Sequence[Job], size: int) -> CohortPlan:
    """Group ``jobs`` (the ones still to run) into cohorts of at most ``size`` members.

    A job is left alone if the cohort trainer does not implement its settings, or if
    its run folder already holds a finished run or a run without a shared checkpoint
    state (it then resumes on its own, as without ``--cohort``).
    """
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train.cohort import cohort_support
    from infantroll.train.provenance import run_status

    if int(size) != size or size < 1:
        raise ValueError(f"--cohort {size!r} is not allowed; expected an integer >= 1")
    groups: dict[str, list[Job]] = {}
    alone: list[Job] = []
    for job in jobs:
        started = (job.run_dir / CONFIG_FILE).is_file()
        if cohort_support([job.config]) is not None or (started and (
                run_status(job.run_dir).finished or run_status(job.run_dir).timesteps)):
            alone.append(job)
        else:
            groups.setdefault(_key(job), []).append(job)
    first, later, cohorts = list(alone), [], []
    for members in groups.values():
        for start in range(0, len(members), int(size)):
            chunk = members[start: start + int(size)]
            if len(chunk) == 1:
                first.append(chunk[0])
                alone.append(chunk[0])
                continue
            first.append(replace(chunk[0], cohort=tuple(chunk[1:])))
            later.extend(chunk[1:])
            cohorts.append(tuple(j.job_id for j in chunk))
    order = {j.job_id: i for i, j in enumerate(jobs)}
    first.sort(key=lambda j: order[j.job_id])
    return CohortPlan(first, later, cohorts, sorted(j.job_id for j in alone))


def train_cohort_stage(job: Job) -> tuple[str, int]:
    """The training stage of a cohort's leader: train (or resume) every member together."""
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train.cohort import resume_cohort, train_members

    members = (job, *job.cohort)
    dirs = [m.run_dir for m in members]
    started = [(d / CONFIG_FILE).is_file() for d in dirs]
    steps = sum(m.config.total_timesteps for m in members)
    if not any(started):
        train_members([m.config for m in members], dirs, progress=False)
        return "trained-cohort", steps
    if all(started):
        resume_cohort(dirs, progress=False)
        return "resumed-cohort", steps
    warnings.warn(f"cohort of {job.job_id}: only some members' folders exist; each "
                  "trains on its own", stacklevel=2)
    from infantroll.experiments.jobs import _train_stage

    mode, total = "trained-alone", 0
    for m in members:
        total += _train_stage(replace(m, cohort=()))[1]
    return mode, total
