"""What a study costs: per-run costs measured from jobs, and wall time on N nodes.

A job costs ``overhead + timesteps * train + episodes * (evaluate + analyse)`` seconds
on one core. :func:`estimate_wall_time` packs a spec's jobs onto ``nodes x
cores_per_node`` slots, longest first (each free slot takes the next job, as both
backends do), and reports the makespan.
"""

from __future__ import annotations

import heapq
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from infantroll.experiments.spec import ExperimentSpec


@dataclass(frozen=True)
class RunCosts:
    """Seconds per unit of work on one core.

    Attributes
    ----------
    train_s_per_timestep, eval_s_per_episode, analysis_s_per_episode : float
        Marginal costs.
    overhead_s : float
        Fixed cost per job (process start, imports, model building).
    source : str
        Where the numbers come from.
    """

    train_s_per_timestep: float
    eval_s_per_episode: float
    analysis_s_per_episode: float
    overhead_s: float = 0.0
    source: str = ""

    def job_seconds(self, timesteps: int, episodes: int) -> float:
        """Cost of one job on one core."""
        return (self.overhead_s + timesteps * self.train_s_per_timestep
                + episodes * (self.eval_s_per_episode + self.analysis_s_per_episode))


#: From the project's performance anchors (2-core x86 machine, reference stack): one
#: 1e6-step paper run about 24 min on one core, evaluation about 40 s per 50 episodes.
ANCHOR_COSTS = RunCosts(train_s_per_timestep=24 * 60 / 1e6, eval_s_per_episode=0.8,
                        analysis_s_per_episode=0.05, overhead_s=10.0,
                        source="performance anchors of the reference stack "
                               "(24 min per 1e6 timesteps, 0.8 s per episode)")


def measured_costs(jobs: pd.DataFrame) -> RunCosts | None:
    """Per-unit costs from the ``jobs`` table of an experiment.

    Parameters
    ----------
    jobs : pandas.DataFrame
        Columns ``trained_steps``, ``evaluated_episodes``, ``train_s``, ``eval_s``,
        ``analysis_s``, ``total_s`` (sums over each job's attempts).

    Returns
    -------
    RunCosts or None
        None if no job trained anything.

    Notes
    -----
    Training cost is total training seconds over total trained timesteps; with several
    budgets in the table the fixed part is separated by a least-squares line, otherwise
    it is folded into the per-timestep cost, which overstates long runs when the
    measured runs were short.
    """
    trained = jobs[jobs["trained_steps"] > 0]
    if trained.empty:
        return None
    per_step, fixed = _line(trained["trained_steps"], trained["train_s"])
    evaluated = jobs[jobs["evaluated_episodes"] > 0]
    episodes = float(evaluated["evaluated_episodes"].sum())
    eval_s = float(evaluated["eval_s"].sum()) / episodes if episodes else 0.0
    analysis_s = float(evaluated["analysis_s"].sum()) / episodes if episodes else 0.0
    other = (jobs["total_s"] - jobs["train_s"] - jobs["eval_s"] - jobs["analysis_s"])
    overhead = fixed + max(0.0, float(other[jobs["total_s"] > 0].mean()))
    return RunCosts(per_step, eval_s, analysis_s, overhead,
                    source=f"measured over {len(trained)} training runs of this experiment")


def _line(steps: pd.Series, seconds: pd.Series) -> tuple[float, float]:
    """Slope and intercept (>= 0) of seconds against steps; ratio if one budget only."""
    x, y = steps.to_numpy(float), seconds.to_numpy(float)
    if len(set(x)) < 2:
        return float(y.sum() / x.sum()), 0.0
    slope = float(((x - x.mean()) * (y - y.mean())).sum() / ((x - x.mean()) ** 2).sum())
    intercept = float(y.mean() - slope * x.mean())
    if slope <= 0 or intercept < 0:
        return float(y.sum() / x.sum()), 0.0
    return slope, intercept


@dataclass(frozen=True)
class WallTimeEstimate:
    """Result of :func:`estimate_wall_time` (seconds)."""

    nodes: int
    cores_per_node: int
    jobs: int
    core_s: float
    wall_s: float
    longest_job_s: float
    source: str

    @property
    def core_hours(self) -> float:
        """Total compute in core-hours."""
        return self.core_s / 3600.0


def job_costs(spec: ExperimentSpec, costs: RunCosts) -> list[float]:
    """Estimated seconds of every job of ``spec``."""
    from infantroll.experiments.jobs import expand_jobs

    # Paths do not matter for costs; expand_jobs only builds them, it writes nothing.
    return [costs.job_seconds(j.config.total_timesteps, j.episodes)
            for j in expand_jobs(spec, Path("exp"))]


def estimate_wall_time(spec: ExperimentSpec, costs: RunCosts = ANCHOR_COSTS, *,
                       nodes: int = 1, cores_per_node: int = 1) -> WallTimeEstimate:
    """Wall time of ``spec`` on ``nodes`` machines running ``cores_per_node`` jobs each.

    Parameters
    ----------
    spec : ExperimentSpec
        E.g. ``preset("paper")``.
    costs : RunCosts
        Per-unit costs (:func:`measured_costs` or :data:`ANCHOR_COSTS`).
    nodes, cores_per_node : int
        Parallel slots = ``nodes * cores_per_node``, one job per slot. The authors ran
        one job per host.

    Returns
    -------
    WallTimeEstimate
        Makespan of longest-first list scheduling (within 4/3 of the optimum).

    Raises
    ------
    ValueError
        If ``nodes`` or ``cores_per_node`` is below 1.
    """
    if nodes < 1 or cores_per_node < 1:
        raise ValueError(f"nodes={nodes}, cores_per_node={cores_per_node}; both must be >= 1")
    durations = sorted(job_costs(spec, costs), reverse=True)
    slots = [0.0] * (nodes * cores_per_node)
    heapq.heapify(slots)
    for d in durations:
        heapq.heappush(slots, heapq.heappop(slots) + d)
    return WallTimeEstimate(nodes, cores_per_node, len(durations), float(sum(durations)),
                            float(max(slots)), float(durations[0]) if durations else 0.0,
                            costs.source)


def _makespan(durations: list[float], slots: int) -> float:
    """Longest-first list scheduling of ``durations`` on ``slots`` parallel slots."""
    heap = [0.0] * max(1, slots)
    for d in sorted(durations, reverse=True):
        heapq.heappush(heap, heapq.heappop(heap) + d)
    return float(max(heap))


@dataclass(frozen=True)
class StudyCost:
    """What a study's finished runs cost, and what all its planned runs will cost.

    Attributes
    ----------
    runs, planned : int
        Finished runs, and runs the spec plans.
    job_s : float
        Summed job wall time (train + evaluate + analyse, every attempt) of the
        finished runs: core-seconds, since each job runs on one core.
    train_wall_s, train_cpu_s : float
        Summed wall and CPU time of the finished runs' last training session
        (``meta.json``: ``wall_s_last_session``, ``cpu_s_last_session``); a cohort's
        session is shared by its members, so each counts its share (``trainer``
        ``cohort of K``: a K-th).
    job_seconds : tuple of float
        Job wall time of every planned run: measured where finished, else the mean of
        the finished runs of its condition (or of all finished runs).
    """

    runs: int
    planned: int
    job_s: float
    train_wall_s: float
    train_cpu_s: float
    job_seconds: tuple[float, ...]

    def projected_wall_s(self, cores: int) -> float:
        """Wall time of every planned run on ``cores`` slots (one job per core).

        The local backend runs one job per core; a Ray cluster of ``nodes`` machines
        with ``c`` cores each is ``cores = nodes * c``.
        """
        if cores < 1:
            raise ValueError(f"cores={cores}; must be >= 1")
        return _makespan(list(self.job_seconds), cores)

    def describe(self) -> str:
        """One paragraph in words."""
        util = self.train_cpu_s / self.train_wall_s if self.train_wall_s else float("nan")
        return (f"{self.runs} of {self.planned} planned runs finished, using "
                f"{self.job_s / 3600:.1f} core-hours of job time (training, evaluation and "
                f"analysis, every attempt); their last training sessions took "
                f"{self.train_wall_s / 3600:.1f} h wall and {self.train_cpu_s / 3600:.1f} h "
                f"CPU time ({util:.2f} CPU per wall second; a cohort's time divided among "
                f"its members). All {self.planned} planned "
                f"runs need about {sum(self.job_seconds) / 3600:.1f} core-hours (runs not "
                "yet finished at the mean of their condition); projected wall times below "
                "pack them longest first, one job per core (a Ray cluster of N machines "
                "with C cores each counts N x C).")


def study_cost(jobs: pd.DataFrame) -> StudyCost:
    """:class:`StudyCost` from a ``jobs`` table (compact results: with ``wall_s``, ``cpu_s``).

    Parameters
    ----------
    jobs : pandas.DataFrame
        One row per planned run: ``run``, ``condition``, ``status``, ``total_s`` and,
        where known, ``wall_s`` and ``cpu_s``.
    """
    done = jobs[jobs["status"] == "done"]
    mean_all = float(done["total_s"].mean()) if not done.empty else 0.0
    by_condition = done.groupby("condition")["total_s"].mean().to_dict()
    seconds = tuple(float(r.total_s) if r.status == "done"
                    else float(by_condition.get(r.condition, mean_all))
                    for r in jobs.itertuples())

    # Every member of a cohort records the cohort's session: each counts a K-th of it.
    trainer = done["trainer"] if "trainer" in done else pd.Series("", index=done.index)
    size = trainer.fillna("").astype(str).str.extract(r"cohort of (\d+)")[0]
    share = 1.0 / size.astype(float).fillna(1.0)

    def total(col: str, weight: Any = 1.0) -> float:
        return float((done[col].fillna(0) * weight).sum()) if col in done else 0.0

    return StudyCost(runs=len(done), planned=len(jobs), job_s=total("total_s"),
                     train_wall_s=total("wall_s", share), train_cpu_s=total("cpu_s", share),
                     job_seconds=seconds)
