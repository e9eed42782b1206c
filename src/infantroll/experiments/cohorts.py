"""Grouping an experiment's jobs into cohorts (``infantroll experiment run --cohort K``).

Jobs whose runs share every PPO setting and the budget (the preset, ``total_timesteps``,
``checkpoint_every``; body ages and seeds may differ) and that the cohort trainer
implements are grouped, in spec order, into cohorts of at most ``K``. A cohort is
scheduled as one job, its *leader* (the first member), whose training stage
(:mod:`infantroll.experiments.jobs`) trains every member's run folder together
(:func:`infantroll.train.cohort.train_members`, or
:func:`~infantroll.train.cohort.resume_cohort` for interrupted ones) and which then
evaluates and analyses its own run; the other members are queued as soon as the leader
has ended (ahead of the next cohort), as ordinary jobs whose training stage finds their
runs finished. On every backend a cohort takes one
worker (on Ray, one task).
"""

from __future__ import annotations

import json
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

    Fresh jobs are grouped in spec order. An interrupted cohort (its members' folders hold
    checkpoints and a ``cohort`` record in ``meta.json``) is grouped again as it was, to
    resume together from its shared checkpoint, whatever ``size`` is now. A job is left
    alone if the cohort trainer does not implement its settings, if its run is finished,
    or if it was started without a cohort (or its cohort cannot be formed again): it
    then resumes on its own, as without ``--cohort``.
    """
    from infantroll.train.cohort import cohort_support

    if int(size) != size or size < 1:
        raise ValueError(f"--cohort {size!r} is not allowed; expected an integer >= 1")
    groups: dict[str, list[Job]] = {}
    interrupted: list[Job] = []
    alone: list[Job] = []
    for job in jobs:
        state = _started(job)
        if cohort_support([job.config]) is not None or state == "alone":
            alone.append(job)
        elif state == "cohort":
            interrupted.append(job)
        else:
            groups.setdefault(_key(job), []).append(job)
    resumed, left = _interrupted_cohorts(interrupted)
    alone.extend(left)
    chunks = list(resumed)
    for members in groups.values():
        chunks.extend(members[start: start + int(size)]
                      for start in range(0, len(members), int(size)))
    first, later, cohorts = list(alone), [], []
    for chunk in chunks:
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


def _started(job: Job) -> str:
    """How far ``job``'s run got: ``"fresh"``, ``"cohort"`` or ``"alone"``.

    Fresh: nothing trained yet. Cohort: an interrupted cohort member. Alone: finished,
    or trained so far without a cohort.
    """
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train.provenance import read_meta, run_status

    if not (job.run_dir / CONFIG_FILE).is_file():
        return "fresh"
    status = run_status(job.run_dir)
    if status.finished:
        return "alone"
    if not status.timesteps:
        return "fresh"
    return "cohort" if read_meta(job.run_dir).get("cohort") else "alone"


def _interrupted_cohorts(jobs: Sequence[Job]) -> tuple[list[list[Job]], list[Job]]:
    """The interrupted cohorts among ``jobs``, formed again, and the jobs left over.

    A member's ``meta.json`` names its cohort's run folders (``members``). Cohorts
    recorded before that field existed are formed again the way :func:`plan_cohorts`
    formed them, in spec order by their saved size, and kept only where each chunk's
    seeds are the saved ones.
    """
    from infantroll.train.provenance import read_meta

    saved = {j.job_id: read_meta(j.run_dir)["cohort"] for j in jobs}
    by_name = {(j.run_dir.parent, j.run_dir.name): j for j in jobs}
    cohorts: list[list[Job]] = []
    taken: set[str] = set()
    legacy: dict[str, list[Job]] = {}
    for job in jobs:
        record = saved[job.job_id]
        if job.job_id in taken:
            continue
        if "members" not in record:
            sig = {k: record.get(k) for k in ("seeds", "size", "groups")}
            legacy.setdefault(_key(job) + json.dumps(sig, sort_keys=True), []).append(job)
            continue
        found = [by_name.get((job.run_dir.parent, name)) for name in record["members"]]
        chunk = [m for m in found if m is not None]
        if len(chunk) == len(found) and all(
                saved[m.job_id].get("members") == record["members"] for m in chunk):
            cohorts.append(chunk)
            taken.update(m.job_id for m in chunk)
    for members in legacy.values():
        n = int(saved[members[0].job_id]["size"])
        for start in range(0, len(members), n):
            chunk = members[start: start + n]
            seeds = [saved[m.job_id]["seeds"] for m in chunk]
            places = {(saved[m.job_id].get("group"), saved[m.job_id].get("index_in_group"))
                      for m in chunk}
            if (len(chunk) == n and len(places) == n and all(s == seeds[0] for s in seeds)
                    and sorted(m.config.seed for m in chunk) == sorted(seeds[0])):
                cohorts.append(chunk)
                taken.update(m.job_id for m in chunk)
    return cohorts, [j for j in jobs if j.job_id not in taken]
