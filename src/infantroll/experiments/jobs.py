"""Jobs: one training run, its evaluations and its analysis, as a plain function.

:func:`expand_jobs` turns a spec into :class:`Job` descriptions (picklable, so the same
:func:`run_job` runs in a local process pool or as a Ray task). A job is resumable at
every stage: a finished run is not retrained, an interrupted one continues from its
newest checkpoint, an evaluation that already holds its episodes is not repeated.

The experiment folder's files are named in :mod:`infantroll.runfolder`.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import time
import traceback
import warnings
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TypedDict

from infantroll.atomic import atomic_write_text
from infantroll.env.config import RollConfig
from infantroll.experiments.spec import Condition, EvaluationPlan, ExperimentSpec
from infantroll.rollouts.records import embodiment_name
from infantroll.runfolder import (
    ANALYSIS_DIR,
    CONFIG_FILE,
    EVAL_DIR,
    SENSITIVITY_FILE,
    SUMMARY_FILE,
    ExperimentFolder,
)
from infantroll.train.config import TrainConfig

STATUSES: tuple[str, ...] = ("pending", "running", "done", "failed")


#: env settings added after studies had stored results: a job's fingerprint leaves them
#: out while they are at their defaults, so that the jobs done before stay done.
LATER_ENV_FIELDS: tuple[str, ...] = ("task", "hold_s", "head_lift_deg")

@dataclass(frozen=True)
class Evaluation:
    """One embodiment a model is evaluated on, and how many episodes."""

    body_age: float
    actuation_age: float
    episodes: int
    actions: str = "deterministic"

    @property
    def embodiment(self) -> str:
        """Folder name, e.g. ``body9_act1`` (``body9_act9_sampled`` for sampled actions)."""
        return embodiment_name(self.body_age, self.actuation_age, self.actions)

    def key(self) -> tuple[Any, ...]:
        """What identifies the evaluation in a fingerprint (unchanged for deterministic)."""
        base = (self.body_age, self.actuation_age, self.episodes)
        return base if self.actions == "deterministic" else (*base, self.actions)


@dataclass(frozen=True)
class Job:
    """Everything a worker needs to train, evaluate and analyse one run.

    Attributes
    ----------
    job_id : str
        ``<condition>_seed<S>``; also the run folder's name.
    condition, role, seed
        Where the job comes from (``role`` is ``"main"`` or ``"sweep"``).
    run_dir, state_path : pathlib.Path
        Absolute paths (workers may run elsewhere on a shared filesystem).
    config : TrainConfig
        The run's training configuration.
    evaluations : tuple of Evaluation
        Embodiments to evaluate, the trained one first.
    sensitivity_of : str or None
        Embodiment whose pattern episodes are also re-analysed under every analysis
        variant (``analysis/sensitivity.csv``; spec ``evaluation.sensitivity``), or None.
    cohort : tuple of Job
        With ``--cohort``: the other members this job (their leader) trains together
        with its own run (:mod:`infantroll.experiments.cohorts`); empty otherwise.
    """

    job_id: str
    condition: str
    role: str
    seed: int
    run_dir: Path
    state_path: Path
    config: TrainConfig
    evaluations: tuple[Evaluation, ...]
    sensitivity_of: str | None = None
    cohort: tuple[Job, ...] = ()

    def fingerprint(self) -> str:
        """Hash of what the job computes (not where), to notice a changed spec."""
        config = self.config.to_dict()
        default = RollConfig()
        for name in LATER_ENV_FIELDS:  # absent at their defaults: earlier jobs stay done
            if config["env"][name] == getattr(default, name):
                del config["env"][name]
        payload: dict[str, Any] = {"config": config,
                                   "evaluations": [e.key() for e in self.evaluations]}
        if self.sensitivity_of is not None:  # absent when off: earlier jobs stay done
            payload["sensitivity_of"] = self.sensitivity_of
        blob = json.dumps(payload, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]

    @property
    def episodes(self) -> int:
        """Evaluation episodes over all embodiments."""
        return sum(e.episodes for e in self.evaluations)


@dataclass(frozen=True)
class JobResult:
    """What :func:`run_job` returns (also written to the job's state file).

    ``ok`` False means the job raised; ``error`` is the one-line message and
    ``traceback`` the full one. Timings are wall seconds of this attempt. ``collateral``:
    the job's worker was stopped because another one died (a broken process pool), so
    the attempt does not count against its retries.
    """

    job_id: str
    ok: bool
    attempt: int = 1
    error: str | None = None
    traceback: str | None = None
    host: str = ""
    train_mode: str = ""
    trained_steps: int = 0
    evaluated_episodes: int = 0
    analysed: bool = False
    train_s: float = 0.0
    eval_s: float = 0.0
    analysis_s: float = 0.0
    total_s: float = 0.0
    stages: tuple[str, ...] = field(default_factory=tuple)
    collateral: bool = False


def job_id(condition: str, seed: int) -> str:
    """Name of a job and of its run folder."""
    return f"{condition}_seed{seed}"


def _evaluations(spec: ExperimentSpec, condition: Condition, role: str,
                 seed: int) -> tuple[Evaluation, ...]:
    plan = spec.evaluation
    own = plan.analysed_episodes
    single = spec.single_model_run() == (condition.name, seed)
    if single:
        own = max(own, plan.single_model_episodes)
    # Sweep runs only answer "how often does it roll", so they skip pattern episodes;
    # so do main conditions outside evaluation.pattern_ages (the single model aside).
    patterns = role == "main" and (single or plan.has_patterns(condition.body_age))
    own = own if patterns else plan.episodes
    first: tuple[Evaluation, ...] = (Evaluation(condition.body_age, condition.actuation_age, own),)
    if patterns and plan.actions != "deterministic":
        # Success rates from the policy's mean, patterns from sampled actions ("both":
        # from the mean too, as many episodes).
        det = own if plan.actions == "both" else plan.episodes
        first = (Evaluation(condition.body_age, condition.actuation_age, det),
                 Evaluation(condition.body_age, condition.actuation_age, own, "sampled"))
    if role != "main" or plan.embodiments != "grid" or not condition.matched:
        return first
    others = tuple(Evaluation(b, a, plan.episodes) for a in plan.grid_ages
                   for b in plan.grid_ages
                   if (b, a) != (condition.body_age, condition.actuation_age))
    return (*first, *others)


def _sensitivity_of(plan: EvaluationPlan, role: str,
                    evaluations: tuple[Evaluation, ...]) -> str | None:
    if not plan.sensitivity or role != "main":
        return None  # sweep runs have no pattern episodes
    # The pattern episodes: the sampled evaluation where actions are sampled ("both"
    # too); none for a condition outside evaluation.pattern_ages that has no such one.
    chosen = [e for e in evaluations if e.actions == plan.pattern_actions]
    return chosen[0].embodiment if chosen else None


def expand_jobs(spec: ExperimentSpec, exp_dir: Path) -> list[Job]:
    """One job per (condition, seed), main conditions first.

    Parameters
    ----------
    spec : ExperimentSpec
        The experiment.
    exp_dir : pathlib.Path
        Experiment folder; made absolute.

    Returns
    -------
    list of Job
        In spec order: conditions, then seeds.
    """
    exp_dir = Path(exp_dir).resolve()
    plan = spec.evaluation
    jobs = []
    for condition in spec.all_conditions():
        role = spec.role(condition.name)
        for seed in condition.seeds:
            name = job_id(condition.name, seed)
            evaluations = _evaluations(spec, condition, role, seed)
            jobs.append(Job(
                job_id=name, condition=condition.name, role=role, seed=seed,
                run_dir=ExperimentFolder(exp_dir).run(name).path,
                state_path=ExperimentFolder(exp_dir).job_state(name),
                config=spec.train_config(condition, seed),
                evaluations=evaluations,
                sensitivity_of=_sensitivity_of(plan, role, evaluations),
            ))
    return jobs


# -- job state -------------------------------------------------------------------------
def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def read_state(job: Job) -> dict[str, Any]:
    """The job's state file, or ``{"status": "pending"}`` if it has none or is unreadable."""
    try:
        return json.loads(job.state_path.read_text())
    except (OSError, json.JSONDecodeError):
        return {"job_id": job.job_id, "status": "pending"}


def write_state(job: Job, **values: Any) -> dict[str, Any]:
    """Merge ``values`` into the job's state file (atomic replace); returns the new state."""
    state = read_state(job)
    state.update(values, job_id=job.job_id, fingerprint=job.fingerprint(), updated=_now())
    atomic_write_text(job.state_path, json.dumps(state, indent=2, sort_keys=True))
    return state


def is_done(job: Job) -> bool:
    """True if the job finished with the same definition it has now."""
    state = read_state(job)
    return state.get("status") == "done" and state.get("fingerprint") == job.fingerprint()


# -- stages ----------------------------------------------------------------------------
def _train_stage(job: Job) -> tuple[str, int]:
    from infantroll.train import RunError, load_config, resume, run_status, train

    if job.cohort:
        return _train_cohort_stage(job)
    config_path = job.run_dir / CONFIG_FILE
    if not config_path.is_file():
        train(job.config, job.run_dir, progress=False)
        return "trained", job.config.total_timesteps
    if load_config(config_path).to_dict() != job.config.to_dict():
        raise RunError(f"{job.run_dir} holds a run with another configuration than the "
                       "spec asks for; move it away or use another --out")
    status = run_status(job.run_dir)
    if status.finished:
        return "skipped", 0
    resume(job.run_dir, progress=False)
    return "resumed", job.config.total_timesteps - status.timesteps


def _train_cohort_stage(job: Job) -> tuple[str, int]:
    """The training stage of a cohort's leader: train (or resume) every member together.

    The cohort was formed by :func:`infantroll.experiments.cohorts.plan_cohorts`.
    """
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
    mode, total = "trained-alone", 0
    for m in members:
        total += _train_stage(replace(m, cohort=()))[1]
    return mode, total


def _evaluated(folder: Path, episodes: int) -> bool:
    try:
        return json.loads((folder / SUMMARY_FILE).read_text())["episodes"] == episodes
    except (OSError, KeyError, json.JSONDecodeError):
        return False


def _eval_stage(job: Job) -> tuple[list[str], int]:
    from infantroll.rollouts.evaluate import evaluate

    done, episodes = [], 0
    for ev in job.evaluations:
        if _evaluated(job.run_dir / EVAL_DIR / ev.embodiment, ev.episodes):
            continue
        evaluate(job.run_dir, ev.episodes, body_age=ev.body_age,
                 actuation_age=ev.actuation_age, actions=ev.actions)
        done.append(ev.embodiment)
        episodes += ev.episodes
    return done, episodes


def _analysis_current(job: Job) -> bool:
    try:
        summary = json.loads((job.run_dir / ANALYSIS_DIR / SUMMARY_FILE).read_text())
    except (OSError, json.JSONDecodeError):
        return False
    return set(summary.get("embodiments", [])) >= {e.embodiment for e in job.evaluations}


def _analysis_stage(job: Job, fresh_evaluations: bool) -> bool:
    # The analysis package is imported here only, so the runner works without it
    # until a job actually reaches this stage.
    from infantroll.analysis.evaluations import non_roll_reason
    from infantroll.analysis.pipeline import analyze_run
    from infantroll.analysis.sensitivity import write_sensitivity

    if non_roll_reason(job.run_dir):  # a milestone task: its evaluation is its result
        return False
    analysed = fresh_evaluations or not _analysis_current(job)
    if analysed:
        analyze_run(job.run_dir)
    if job.sensitivity_of is not None and (
            analysed or not (job.run_dir / ANALYSIS_DIR / SENSITIVITY_FILE).is_file()):
        write_sensitivity(job.run_dir, job.sensitivity_of)
        analysed = True
    return analysed


def _limit_threads() -> None:
    # One CPU per job: torch would otherwise start a thread per core in every worker.
    import torch

    torch.set_num_threads(1)


def _run_lock(job: Job) -> Any:
    from infantroll.train.lock import run_lock

    # One writer per run folder: this job, from training through evaluation and analysis.
    return run_lock(job.run_dir)


class _StageSeconds(TypedDict, total=False):
    """The :class:`JobResult` stage times reached so far."""

    train_s: float
    eval_s: float
    analysis_s: float


def _stages(job: Job, t0: float, timings: _StageSeconds,
            stages: list[str]) -> tuple[str, int, list[str], int, bool]:
    mode, steps = _train_stage(job)
    timings["train_s"] = time.perf_counter() - t0
    stages.append(f"train:{mode}")
    evaluated, episodes = _eval_stage(job)
    timings["eval_s"] = time.perf_counter() - t0 - timings["train_s"]
    stages += [f"eval:{name}" for name in evaluated]
    t_an = time.perf_counter()
    analysed = _analysis_stage(job, bool(evaluated))
    timings["analysis_s"] = time.perf_counter() - t_an
    stages.append("analysis" if analysed else "analysis:skipped")
    return mode, steps, evaluated, episodes, analysed


def run_job(job: Job, attempt: int = 1) -> JobResult:
    """Train (or resume), evaluate and analyse one run; never raises for job errors.

    Parameters
    ----------
    job : Job
        The job description.
    attempt : int
        Attempt number, recorded in the state file.

    Returns
    -------
    JobResult
        ``ok`` True with timings, or ``ok`` False with the error and traceback. The
        state file says ``done`` or ``failed`` accordingly.
    """
    host = socket.gethostname()
    write_state(job, status="running", attempt=attempt, started=_now(), host=host,
                pid=os.getpid(), error=None, traceback=None)
    t0 = time.perf_counter()
    timings: _StageSeconds = {}
    stages: list[str] = []
    try:
        _limit_threads()
        with _run_lock(job):
            mode, steps, evaluated, episodes, analysed = _stages(job, t0, timings, stages)
    except Exception as err:  # a job must report, not crash the pool
        result = JobResult(job.job_id, ok=False, attempt=attempt,
                           error=f"{type(err).__name__}: {err}",
                           traceback=traceback.format_exc(), host=host,
                           total_s=time.perf_counter() - t0, stages=tuple(stages), **timings)
        _finish(job, "failed", result)
        return result
    result = JobResult(job.job_id, ok=True, attempt=attempt, host=host, train_mode=mode,
                       trained_steps=steps, evaluated_episodes=episodes, analysed=analysed,
                       total_s=time.perf_counter() - t0, stages=tuple(stages), **timings)
    _finish(job, "done", result)
    return result


def _finish(job: Job, status: str, result: JobResult) -> None:
    fields = _state_fields(result)
    # Every attempt's costs are kept: a resumed run's training is spread over several.
    attempt = {k: fields[k] for k in ("train_mode", "trained_steps", "evaluated_episodes",
                                      "train_s", "eval_s", "analysis_s", "total_s")}
    history = [*read_state(job).get("history", []), {"attempt": result.attempt,
                                                     "status": status, **attempt}]
    write_state(job, status=status, finished=_now(), history=history, **fields)


def _state_fields(result: JobResult) -> dict[str, Any]:
    keep = ("error", "traceback", "train_mode", "trained_steps", "evaluated_episodes",
            "analysed", "train_s", "eval_s", "analysis_s", "total_s")
    out = {k: getattr(result, k) for k in keep}
    out["stages"] = list(result.stages)
    return out
