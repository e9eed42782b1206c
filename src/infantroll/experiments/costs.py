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

    Costs are counted per *training unit*: a plain run, or a cohort (its members share
    one training session on one core). A unit's core-seconds are its training's wall
    time (every session, from ``progress.csv``; see
    :func:`infantroll.train.progress.training_wall_s`) plus its members' evaluation,
    analysis and job overhead.

    Attributes
    ----------
    runs, planned : int
        Finished runs, and runs the spec plans.
    job_s : float
        Core-seconds of the finished runs' units.
    train_wall_s, train_cpu_s : float
        Training wall time of the finished runs' units (every session), and CPU time
        (the last session's CPU per wall second applied to every session).
    resumed : int
        Finished runs trained in more than one session.
    job_seconds : tuple of float
        What the projection packs onto cores: each unit's training with its longest
        member job (evaluation, analysis), each other member's job, then each run not yet
        finished at the mean per-run cost of its condition (or of all runs).
    """

    runs: int
    planned: int
    job_s: float
    train_wall_s: float
    train_cpu_s: float
    job_seconds: tuple[float, ...]
    resumed: int = 0

    def projected_wall_s(self, cores: int) -> float:
        """Wall time of every planned run on ``cores`` slots (:attr:`job_seconds`).

        The local backend runs one job (a cohort's training is one job) per core; a Ray
        cluster of ``nodes`` machines with ``c`` cores each is ``cores = nodes * c``.
        """
        if cores < 1:
            raise ValueError(f"cores={cores}; must be >= 1")
        return _makespan(list(self.job_seconds), cores)

    def describe(self) -> str:
        """One paragraph in words."""
        util = self.train_cpu_s / self.train_wall_s if self.train_wall_s else float("nan")
        resumed = (f"; {self.resumed} of the runs were trained in more than one session, "
                   "counted up to the checkpoint each resume started from"
                   if self.resumed else "")
        return (f"{self.runs} of {self.planned} planned runs finished, using "
                f"{self.job_s / 3600:.1f} core-hours (training, evaluation and analysis; a "
                f"cohort's training counted once). Training took {self.train_wall_s / 3600:.1f}"
                f" h wall and about {self.train_cpu_s / 3600:.1f} h CPU time ({util:.2f} CPU"
                f" per wall second in the last sessions){resumed}. All {self.planned} "
                f"planned runs need about {sum(self.job_seconds) / 3600:.1f} core-hours "
                "(runs not yet finished at the mean of their condition); projected wall "
                "times below pack each training (a plain run, or a cohort on one core) "
                "with its longest evaluation, and the other evaluations, longest first "
                "onto the cores (a Ray cluster of N machines with C cores each counts "
                "N x C).")


#: Members of one cohort finish their last session within this many seconds of each
#: other (each saves its model after the others'); separate cohorts rarely do.
SAME_SESSION_S = 5.0


def _units(done: pd.DataFrame) -> list[pd.DataFrame]:
    """Finished runs grouped into training units: one per plain run, one per cohort.

    A cohort is named by its members (``cohort``, recorded since 2026-12-17). Runs of
    earlier cohorts are grouped by their shared training session instead: sorted by its
    wall time (``wall_s``), a new unit starts where consecutive runs differ by more than
    :data:`SAME_SESSION_S` or the unit already has its ``cohort of K`` members.
    """
    trainer = (done["trainer"].fillna("plain").astype(str) if "trainer" in done
               else pd.Series("plain", index=done.index))
    named = done["cohort"].notna() if "cohort" in done else pd.Series(False, index=done.index)
    in_cohort = trainer.str.startswith("cohort")
    units = [done.loc[[i]] for i in done.index[~in_cohort]]
    if named.any():
        units += [g for _, g in done[in_cohort & named].groupby("cohort", sort=False)]
    # The sizes of the legacy rows only: a column assigned to an empty frame would bring
    # its whole index (every run) with it.
    legacy_rows = in_cohort & ~named
    legacy = done[legacy_rows].assign(
        _size=trainer[legacy_rows].str.extract(r"(\d+)")[0])
    for _, same in legacy.groupby("_size", sort=False):
        size = int(same["_size"].iloc[0])
        rows: list[int] = []
        last = float("nan")
        for i, wall in same["wall_s"].astype(float).sort_values().items():
            if rows and (len(rows) >= size or not abs(wall - last) <= SAME_SESSION_S):
                units.append(done.loc[rows])
                rows = []
            rows.append(i)
            last = wall
        if rows:
            units.append(done.loc[rows])
    return units


def _cpu_per_wall_s(wall: pd.Series, cpu: pd.Series, shared_by: pd.Series) -> float:
    """CPU seconds per wall second of one unit's last training session.

    A cohort process records its CPU time in each of its members' ``cpu_s``, with
    ``cpu_shared_by`` its number of members, so one process is counted once: the largest
    ratio (what units recorded without ``cpu_shared_by`` count: plain runs, cohorts
    trained before it was recorded), or, where larger, the members' shares summed (a
    cohort trained as several processes, each counted once when all its members are in).
    """
    one_process = float((cpu / wall).fillna(1.0).max())
    if not (shared_by.notna().all() and cpu.notna().any() and wall.max() > 0):
        return one_process
    return max(one_process, float((cpu / shared_by).sum() / wall.max()))


def study_cost(jobs: pd.DataFrame) -> StudyCost:
    """:class:`StudyCost` from a ``jobs`` table (compact results).

    Parameters
    ----------
    jobs : pandas.DataFrame
        One row per planned run: ``run``, ``condition``, ``status``, ``total_s`` and,
        where known, ``train_s`` (training inside the job), ``wall_s`` and ``cpu_s`` (the
        last training session), ``cpu_shared_by`` (the members whose process's CPU time
        ``cpu_s`` is), ``train_wall_s`` (every session) and ``trainer``.
    """
    done = jobs[jobs["status"] == "done"]

    def col(frame: pd.DataFrame, name: str) -> pd.Series:
        return frame[name].astype(float) if name in frame else pd.Series(
            float("nan"), index=frame.index)

    pieces: list[float] = []  # what the projection packs onto cores
    per_run: dict[str, float] = {}
    walls, cpus, resumed = 0.0, 0.0, 0
    for unit in _units(done):
        last_wall, last_cpu = col(unit, "wall_s"), col(unit, "cpu_s")
        every = col(unit, "train_wall_s").fillna(last_wall).fillna(0.0)
        wall = float(every.max())
        cpu = wall * _cpu_per_wall_s(last_wall, last_cpu, col(unit, "cpu_shared_by"))
        resumed += int((every > last_wall.fillna(0.0) + 1.0).sum())
        # Each member's job besides training: evaluation, analysis, overhead.
        other = (col(unit, "total_s").fillna(0.0) - col(unit, "train_s").fillna(0.0)
                 ).clip(lower=0.0).sort_values(ascending=False).tolist()
        seconds = wall + sum(other)
        # Packed as the training plus the longest member job (one after the other on
        # one core), the other members' jobs on any core.
        pieces.append(wall + other[0])
        pieces.extend(other[1:])
        walls, cpus = walls + wall, cpus + cpu
        per_run.update({r: seconds / len(unit) for r in unit["run"]})
    share = pd.Series(per_run, dtype=float)
    by_condition = share.groupby(done.set_index("run")["condition"]).mean().to_dict()
    mean_all = float(share.mean()) if len(share) else 0.0
    pending = [float(by_condition.get(r.condition, mean_all))
               for r in jobs.itertuples() if r.status != "done"]
    return StudyCost(runs=len(done), planned=len(jobs), job_s=float(sum(pieces)),
                     train_wall_s=walls, train_cpu_s=cpus,
                     job_seconds=tuple(pieces + pending), resumed=resumed)
