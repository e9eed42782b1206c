"""Tidy tables of a whole experiment, written to ``<exp>/tables/*.parquet``.

Built from the run folders (``analysis/episodes.parquet``, ``progress.csv``,
evaluation recordings) and the job state files. Column conventions: ``run`` is the job
id, ``train_body_age`` / ``train_actuation_age`` the embodiment a model was trained on,
``body_age`` / ``actuation_age`` the one it was evaluated on.

Tables
------
``runs``
    One row per planned run (failed ones included, with NaN metrics): condition, role,
    seed, ages, alpha, lr, exploration method (``PPOConfig.exploration``), status;
    success over the first ``episodes`` of the trained embodiment (``success_rate``,
    ``successful_model`` >= 75 %, durations to side-lying, laterality); velocities and
    unique-pattern counts over the pattern episodes; ``first_70_timestep``, the first
    logged timestep at which training success reached 70 % (NaN if never);
    ``rule_model``, True for the run Fig. 6's rule picks (:func:`rule_model_run`),
    missing (NA) for every run where the spec's rule is "none" or no single model is
    planned.
``episodes``
    Every analysed episode of every embodiment (``seed`` is the episode's reset seed,
    ``train_seed`` the run's), with flags ``matched`` (trained
    embodiment), ``success_set`` (one of the first ``episodes``, deterministic actions),
    ``pattern_set`` (trained embodiment, one of the first ``pattern_episodes``, with the
    spec's ``evaluation.actions``, sampled for "both") and ``single_model``;
    ``actions`` says how each episode chose its actions.
``conditions``
    One row per condition: share of successful models, pooled durations, velocities,
    laterality and unique-pattern shares, runs planned / done / failed; ``start`` and
    ``switches`` (the task switches in words, "" for the paper's task) as in ``runs``.
``grid``
    One row per (run, evaluated embodiment): success rate and model success (Fig. 3).
``patterns``
    Support and movement distributions per condition (``scope`` "condition"), of
    the single model (``scope`` "single_model") and of the model Fig. 6's rule picks
    from its pattern episodes (``scope`` "rule_model"); ``share_af`` renormalises A-F.
``jsd``
    Jensen-Shannon divergence of each distribution against every real-infant one, for
    both K16 row assignments; ``jsd`` in the analysis package's base, ``jsd_nats`` in
    nats (the authors' unit).
``sweep``
    One row per (swept parameter, value) at the sweep age, ``selected`` = default.
``learning_curves``
    ``progress.csv`` rows of every finished run (deterministic columns only).
``actuation``
    Fig. 6b: per movement pattern, the first episode of the single model showing it,
    as ipsi/contralateral actuation profiles over time.
``jobs``
    Job bookkeeping: status, attempts, error, host and summed timings (not
    deterministic, so kept apart from the result tables).
``reference_patterns``, ``reference_durations``
    The real-infant data (K16, K21, S24) used for comparison.
"""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.atomic import atomic_write_bytes
from infantroll.experiments.jobs import Job, expand_jobs, is_done, read_state
from infantroll.experiments.spec import DEFAULT_ALPHA, ExperimentSpec
from infantroll.rollouts.records import embodiment_name
from infantroll.runfolder import (
    ANALYSIS_DIR,
    EPISODES_FILE,
    EVAL_DIR,
    PROGRESS_FILE,
    ExperimentFolder,
)

TABLES: tuple[str, ...] = ("runs", "episodes", "conditions", "grid", "patterns", "jsd",
                           "sweep", "learning_curves", "actuation", "jobs",
                           "reference_patterns", "reference_durations")
#: Tables whose content depends only on the spec and the seeds (not on timing or host).
RESULT_TABLES: tuple[str, ...] = tuple(t for t in TABLES if t != "jobs")
LIMBS: tuple[str, ...] = ("TR", "IA", "CA", "IL", "CL")
_CURVE_COLUMNS = ("timesteps", "episodes", "recent_success", "recent_return",
                  "recent_rho_max", "recent_length", "noise_beta", "intrinsic")
_SUCCESS_COLUMNS = ["n_episodes", "n_success", "success_rate", "successful_model",
                    "laterality_index", "n_left", "n_right"] + [
    f"duration_s_{s}" for s in ("n", "mean", "sd", "median", "min", "max")]
_PATTERN_COLUMNS = ["n_classified", "n_included"] + [
    f"v_{limb}_{s}" for limb in LIMBS for s in ("mean", "sd")] + [
    "n_unique_support", "n_unique_movement", "n_unique_patterns"]
_CONDITION_SUCCESS = ["n_models", "n_successful_models", "share_successful_models",
                      "mean_success_rate", "mean_abs_laterality",
                      "share_abs_laterality_one"] + [
    f"duration_s_{s}" for s in ("n", "mean", "sd", "median", "min", "max")]
_CONDITION_PATTERN = [f"v_{limb}_{s}" for limb in LIMBS for s in ("mean", "sd")] + [
    "mean_unique_movement", "share_one_support_pattern", "share_one_movement_pattern",
    "share_one_combined_pattern"]


# -- run bookkeeping -------------------------------------------------------------------
def _status(job: Job) -> str:
    if is_done(job):
        return "done"
    status = read_state(job).get("status", "pending")
    return "interrupted" if status == "running" else status


def run_row(spec: ExperimentSpec, job: Job, status: str,
            single: tuple[str, int] | None) -> dict[str, Any]:
    """One row of :func:`run_info` (``single``: :meth:`ExperimentSpec.single_model_run`)."""
    c = spec.condition(job.condition)
    return {"run": job.job_id, "condition": job.condition, "role": job.role,
            "seed": job.seed, "train_body_age": c.body_age,
            "train_actuation_age": c.actuation_age, "alpha": c.alpha, "lr": c.lr,
            "preset": c.preset, "start": job.config.env.start,
            "switches": spec.switches(c), "exploration": job.config.ppo.exploration,
            "timesteps": job.config.total_timesteps,
            "single_model": single == (job.condition, job.seed), "status": status}


def run_info(spec: ExperimentSpec, jobs: Sequence[Job]) -> pd.DataFrame:
    """One row per job: what it trains and its status."""
    single = spec.single_model_run()
    return pd.DataFrame([run_row(spec, job, _status(job), single) for job in jobs])


def job_table(jobs: Sequence[Job]) -> pd.DataFrame:
    """Status, attempts, errors and summed timings of every job (from state files)."""
    rows = []
    for job in jobs:
        state = read_state(job)
        history = state.get("history", [])
        row: dict[str, Any] = {
            "run": job.job_id, "condition": job.condition, "seed": job.seed,
            "status": _status(job), "attempts": int(state.get("attempts", len(history))),
            "error": state.get("error"), "host": state.get("host"),
            "timesteps": job.config.total_timesteps, "planned_episodes": job.episodes,
        }
        for key in ("trained_steps", "evaluated_episodes", "train_s", "eval_s", "analysis_s",
                    "total_s"):
            row[key] = float(sum(h.get(key, 0) or 0 for h in history))
        rows.append(row)
    return pd.DataFrame(rows)


# -- episodes --------------------------------------------------------------------------
def _empty_episodes() -> pd.DataFrame:
    columns = ["run", "condition", "role", "start", "switches", "train_seed", "train_body_age",
               "train_actuation_age", "alpha", "lr", "embodiment", "body_age",
               "actuation_age", "episode", "success", "t_side_lying", "direction",
               "classified", "included", "support", "movement",
               *[f"v_{limb}" for limb in LIMBS], "matched", "success_set", "pattern_set",
               "single_model"]
    return pd.DataFrame({c: pd.Series(dtype=object) for c in columns})


def label_episodes(frame: pd.DataFrame, run: str,
                   row: pd.Series | dict[str, Any]) -> pd.DataFrame:
    """A run's ``analysis/episodes.parquet`` with its run and condition columns in front.

    ``row`` is the run's :func:`run_info` row; ``frame`` is changed in place.
    """
    frame["run"] = run
    # ``seed`` is already the episode's reset seed; the training seed is train_seed.
    for col, src in (("switches", "switches"), ("start", "start"),
                     ("lr", "lr"), ("alpha", "alpha"),
                     ("train_actuation_age", "train_actuation_age"),
                     ("train_body_age", "train_body_age"), ("train_seed", "seed"),
                     ("role", "role"), ("condition", "condition")):
        frame.insert(frame.columns.get_loc("run") + 1, col, row[src])
    return frame


def combine_episodes(spec: ExperimentSpec, frames: Sequence[pd.DataFrame]) -> pd.DataFrame:
    """Labelled episode frames of several runs as one flagged table (empty: the schema)."""
    if not frames:
        return _empty_episodes()
    return flag_episodes(spec, pd.concat(frames, ignore_index=True))


def episode_frame(spec: ExperimentSpec, jobs: Sequence[Job],
                  info: pd.DataFrame) -> pd.DataFrame:
    """Analysed episodes of every finished run, with condition columns and set flags.

    Runs of a milestone task (no roll analysis) are left out.
    """
    from infantroll.analysis.evaluations import non_roll_reason

    meta = info.set_index("run")
    frames = []
    for job in jobs:
        if meta.at[job.job_id, "status"] != "done":
            continue
        path = job.run_dir / ANALYSIS_DIR / EPISODES_FILE
        if not path.is_file() and non_roll_reason(job.run_dir):
            continue  # a milestone task's run has no roll analysis
        frame = pd.read_parquet(path)
        frames.append(label_episodes(frame, job.job_id, meta.loc[job.job_id]))
    return combine_episodes(spec, frames)


def flag_episodes(spec: ExperimentSpec, ep: pd.DataFrame) -> pd.DataFrame:
    """Add the ``matched``, ``success_set``, ``pattern_set`` and ``single_model`` flags.

    ``ep`` is changed in place and returned.
    """
    plan = spec.evaluation
    ep["matched"] = ((ep["body_age"] == ep["train_body_age"])
                     & (ep["actuation_age"] == ep["train_actuation_age"]))
    # Tables written before sampled evaluations existed have no ``actions`` column.
    actions = ep["actions"] if "actions" in ep else pd.Series("deterministic", index=ep.index)
    ep["success_set"] = (ep["episode"] < plan.episodes) & (actions == "deterministic")
    ep["pattern_set"] = (ep["matched"] & (ep["episode"] < plan.analysed_episodes)
                         & (actions == plan.pattern_actions))
    single = spec.single_model_run()
    single_id = f"{single[0]}_seed{single[1]}" if single else None
    ep["single_model"] = (ep["matched"] & (ep["run"] == single_id)
                          & (actions == plan.pattern_actions))
    return ep


# -- summaries -------------------------------------------------------------------------
def _summary(frame: pd.DataFrame, by: Sequence[str], columns: Sequence[str],
             rename: dict[str, str] | None = None) -> pd.DataFrame:
    from infantroll.analysis.summaries import model_summary

    keys = list(by)
    if frame.empty:
        # Keys stay object columns so that merging on them with run info works.
        out = pd.DataFrame({c: pd.Series(dtype=object if c in keys else float)
                            for c in [*keys, *columns]})
    else:
        out = model_summary(frame, by=keys)[[*keys, *columns]]
    return out.rename(columns=rename or {})


def runs_table(info: pd.DataFrame, ep: pd.DataFrame) -> pd.DataFrame:
    """Per-run metrics (module docstring)."""
    success = _summary(ep[ep["matched"] & ep["success_set"]], ["run"], _SUCCESS_COLUMNS)
    patterns = _summary(ep[ep["pattern_set"]], ["run"], ["n_episodes", *_PATTERN_COLUMNS],
                        rename={"n_episodes": "n_pattern_episodes"})
    return info.merge(success, on="run", how="left").merge(patterns, on="run", how="left")


def _condition_summary(frame: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    from infantroll.analysis.summaries import condition_summary

    if frame.empty:
        return pd.DataFrame({c: pd.Series(dtype=float) for c in ["condition", *columns]})
    out = condition_summary(frame, condition=("condition",), model=("run",))
    return out[["condition", *columns]]


def conditions_table(spec: ExperimentSpec, info: pd.DataFrame,
                     ep: pd.DataFrame) -> pd.DataFrame:
    """Per-condition metrics (module docstring)."""
    rows = []
    for c in spec.all_conditions():
        runs = info[info["condition"] == c.name]
        config = spec.train_config(c, c.seeds[0])
        rows.append({"condition": c.name, "role": spec.role(c.name),
                     "train_body_age": c.body_age, "train_actuation_age": c.actuation_age,
                     "alpha": c.alpha, "lr": c.lr, "preset": c.preset,
                     "start": config.env.start, "switches": spec.switches(c),
                     "exploration": config.ppo.exploration,
                     "n_runs": len(runs), "n_done": int((runs["status"] == "done").sum()),
                     "n_failed": int((runs["status"] == "failed").sum())})
    base = pd.DataFrame(rows)
    success = _condition_summary(ep[ep["matched"] & ep["success_set"]], _CONDITION_SUCCESS)
    patterns = _condition_summary(ep[ep["pattern_set"]], _CONDITION_PATTERN)
    return base.merge(success, on="condition", how="left").merge(patterns, on="condition",
                                                                 how="left")


def grid_table(info: pd.DataFrame, ep: pd.DataFrame) -> pd.DataFrame:
    """Success of every run on every evaluated embodiment."""
    cols = ["n_episodes", "n_success", "success_rate", "successful_model"]
    per = _summary(ep[ep["success_set"]], ["run", "embodiment"], cols)
    ages = ep[["run", "embodiment", "body_age", "actuation_age"]].drop_duplicates(
        ["run", "embodiment"])
    keep = ["run", "condition", "role", "seed", "train_body_age", "train_actuation_age",
            "switches"]
    out = per.merge(ages, on=["run", "embodiment"], how="left")
    return info[keep].merge(out, on="run", how="inner")


# -- patterns and divergences ----------------------------------------------------------
def _distributions(frame: pd.DataFrame, by: Sequence[str]) -> pd.DataFrame:
    from infantroll.analysis.summaries import pattern_distribution

    if frame.empty:
        return pd.DataFrame()
    return pd.concat([pattern_distribution(frame, kind, by=by)
                      for kind in ("support", "movement")], ignore_index=True)


def _share_af(frame: pd.DataFrame) -> pd.Series:
    from infantroll.analysis.patterns import MOVEMENT_PATTERNS

    in_af = frame["pattern"].isin(MOVEMENT_PATTERNS) | (frame["kind"] == "support")
    counts = frame["count"].where(in_af, 0)
    totals = counts.groupby([frame["scope"], frame["group"], frame["kind"]]).transform("sum")
    return (counts / totals.replace(0, np.nan)).where(in_af)


def rule_model_run(spec: ExperimentSpec, runs: pd.DataFrame) -> str | None:
    """The run that ``evaluation.single_model_rule`` picks for Fig. 6, or None.

    ``"lowest_successful_seed"``: among the runs of the single model's condition, the
    lowest seed whose model is successful at its trained embodiment (``successful_model``
    of :func:`runs_table`, the study's one definition); runs not done have none and are
    passed over. Only success decides, never patterns, so the choice cannot favour the
    claim. None where no model of the condition is successful, where no single model is
    planned or where the rule is ``"none"``.
    """
    single = spec.single_model_run()
    if single is None or spec.evaluation.single_model_rule == "none":
        return None
    ok = runs["successful_model"].fillna(False).astype(bool)
    chosen = runs[(runs["condition"] == single[0]) & ok]
    return None if chosen.empty else str(chosen.loc[chosen["seed"].idxmin(), "run"])


def rule_model_flags(spec: ExperimentSpec, runs: pd.DataFrame) -> pd.Series:
    """The ``runs`` table's ``rule_model`` column (module docstring)."""
    if spec.single_model_run() is None or spec.evaluation.single_model_rule == "none":
        return pd.Series(pd.NA, index=runs.index, dtype="boolean")
    return (runs["run"] == rule_model_run(spec, runs)).astype("boolean")


def _scoped(frame: pd.DataFrame, by: str, scope: str) -> pd.DataFrame:
    out = _distributions(frame, [by])
    if not out.empty:
        out = out.rename(columns={by: "group"})
        out.insert(0, "scope", scope)
    return out


def patterns_table(ep: pd.DataFrame, rule_model: str | None = None) -> pd.DataFrame:
    """Support and movement distributions per condition, single model and rule's model.

    ``rule_model`` is the run of :func:`rule_model_run` (its pattern episodes; None
    gives no ``"rule_model"`` rows).
    """
    per_condition = _scoped(ep[ep["pattern_set"]], "condition", "condition")
    single = _scoped(ep[ep["single_model"]], "run", "single_model")
    rule = _scoped(ep[ep["pattern_set"] & (ep["run"] == rule_model)], "run", "rule_model")
    frames = [f for f in (per_condition, single, rule) if not f.empty]
    if not frames:
        return pd.DataFrame({c: pd.Series(dtype=object) for c in
                             ("scope", "group", "kind", "pattern", "count", "share",
                              "share_af")})
    out = pd.concat(frames, ignore_index=True)
    out["share_af"] = _share_af(out)
    return out


def _jsd_rows(frame: pd.DataFrame, by: str, scope: str) -> list[pd.DataFrame]:
    from infantroll.analysis.reference import ASSIGNMENTS
    from infantroll.analysis.summaries import jsd_table

    if frame.empty:
        return []
    out = []
    for assignment in ASSIGNMENTS:
        table = jsd_table(frame, by=(by,), assignment=assignment).rename(columns={by: "group"})
        table.insert(0, "scope", scope)
        out.append(table)
    return out


def divergence_table(spec: ExperimentSpec, ep: pd.DataFrame) -> pd.DataFrame:
    """JSD of every distribution against every real-infant one (module docstring)."""
    from infantroll.analysis.reference import age_group

    frames = (_jsd_rows(ep[ep["pattern_set"]], "condition", "condition")
              + _jsd_rows(ep[ep["single_model"]], "run", "single_model"))
    if not frames:
        return pd.DataFrame({c: pd.Series(dtype=object) for c in
                             ("scope", "group", "kind", "study", "infant_group", "assignment",
                              "n_model", "n_reference", "jsd", "jsd_low", "jsd_high",
                              "few_rolls", "base", "jsd_nats", "age_matched")})
    out = pd.concat(frames, ignore_index=True)
    out["jsd_nats"] = out["jsd"] * np.log(out["base"].astype(float))
    ages = {c.name: (c.body_age, c.actuation_age) for c in spec.all_conditions()}
    runs = ep.drop_duplicates("run").set_index("run")["condition"].to_dict()

    def matched(group: str, infant_group: str) -> bool:
        body, act = ages[runs.get(group, group)]
        return age_group(body) == infant_group and age_group(act) == infant_group

    out["age_matched"] = [matched(g, i) for g, i in zip(out["group"], out["infant_group"],
                                                         strict=True)]
    return out


def reference_tables() -> dict[str, pd.DataFrame]:
    """Real-infant pattern percentages (both K16 assignments) and durations."""
    from infantroll.analysis.reference import (
        ASSIGNMENTS,
        real_infant_durations,
        real_infant_patterns,
    )

    patterns = pd.concat([real_infant_patterns(a) for a in ASSIGNMENTS], ignore_index=True)
    totals = patterns.groupby(["study", "infant_group", "kind", "assignment"])["percent"]
    patterns["share_af"] = patterns["percent"] / totals.transform("sum")
    return {"reference_patterns": patterns, "reference_durations": real_infant_durations()}


# -- sweep and training curves ---------------------------------------------------------
def sweep_table(spec: ExperimentSpec, conditions: pd.DataFrame) -> pd.DataFrame:
    """Success per swept value at the sweep age (empty without a sweep)."""
    columns = ["parameter", "value", "selected", "condition", "n_models",
               "n_successful_models", "share_successful_models", "mean_success_rate"]
    if spec.sweep is None:
        return pd.DataFrame({c: pd.Series(dtype=object) for c in columns})
    from infantroll.train.config import ppo_preset

    s = spec.sweep
    alpha0, lr0 = DEFAULT_ALPHA, ppo_preset(s.preset).learning_rate
    rows = []
    for c in spec.all_conditions():
        if (c.body_age, c.actuation_age, c.preset) != (s.body_age, s.actuation_age, s.preset):
            continue
        if c.lr == lr0:
            rows.append({"parameter": "alpha", "value": c.alpha, "selected": c.alpha == alpha0,
                         "condition": c.name})
        if c.alpha == alpha0:
            rows.append({"parameter": "lr", "value": c.lr, "selected": c.lr == lr0,
                         "condition": c.name})
    stats = conditions[["condition", *columns[4:]]]
    out = pd.DataFrame(rows, columns=columns[:4]).merge(stats, on="condition", how="left")
    return out.sort_values(["parameter", "value"], ignore_index=True)


#: Meta columns of a learning-curve row, outermost first.
_CURVE_META = ("run", "condition", "role", "seed", "alpha", "lr", "train_body_age",
               "exploration")


def curve_columns(progress: pd.DataFrame) -> pd.DataFrame:
    """The deterministic columns of ``progress.csv`` that the tables keep."""
    return progress[[c for c in _CURVE_COLUMNS if c in progress.columns]].copy()


def label_curve(curve: pd.DataFrame, row: pd.Series | dict[str, Any]) -> pd.DataFrame:
    """``curve`` (:func:`curve_columns`) with the run's meta columns in front."""
    frame = curve.copy()
    for col in reversed(_CURVE_META):
        frame.insert(0, col, row[col])
    return frame


def empty_curves() -> pd.DataFrame:
    """A learning-curve table without rows."""
    return pd.DataFrame({c: pd.Series(dtype=float) for c in (*_CURVE_META, *_CURVE_COLUMNS)})


def learning_curves(jobs: Sequence[Job], info: pd.DataFrame) -> pd.DataFrame:
    """Training progress of every finished run."""
    meta = info.set_index("run")
    frames = []
    for job in jobs:
        path = job.run_dir / PROGRESS_FILE
        if meta.at[job.job_id, "status"] != "done" or not path.is_file():
            continue
        frames.append(label_curve(curve_columns(pd.read_csv(path)),
                                  {"run": job.job_id, **meta.loc[job.job_id].to_dict()}))
    if not frames:
        return empty_curves()
    return pd.concat(frames, ignore_index=True)


def actuation_table(spec: ExperimentSpec, jobs: Sequence[Job], ep: pd.DataFrame) -> pd.DataFrame:
    """Fig. 6b traces: the first episode of each movement pattern of the single model.

    The traces are :func:`infantroll.analysis.actuation.pattern_trace_rows` of the single
    model's evaluation, with the run's id in front.
    """
    from infantroll.analysis.actuation import TRACE_COLUMNS, pattern_trace_rows
    from infantroll.rollouts.records import load_evaluation

    chosen = ep[ep["single_model"] & ep["included"].astype(bool)]
    rows: list[dict[str, Any]] = []
    if not chosen.empty:
        run = chosen["run"].iloc[0]
        job = next(j for j in jobs if j.job_id == run)
        c = spec.condition(job.condition)
        record = load_evaluation(job.run_dir / EVAL_DIR
                                 / embodiment_name(c.body_age, c.actuation_age))
        rows = [{"run": run, **row} for row in pattern_trace_rows(record, chosen)]
    return pd.DataFrame(rows, columns=["run", *TRACE_COLUMNS])


# -- all together ----------------------------------------------------------------------
def first_learned(curves: pd.DataFrame, runs: Sequence[str]) -> pd.Series:
    """First timestep of each run's training success at 70 % (NaN if never or no curve)."""
    from infantroll.train.progress import first_reaching

    out = {}
    for run, curve in curves.groupby("run", sort=False):
        first = first_reaching(curve)
        out[run] = np.nan if first is None else float(first)
    return pd.Series([out.get(r, np.nan) for r in runs], dtype=float)


def derive_tables(spec: ExperimentSpec, info: pd.DataFrame, ep: pd.DataFrame,
                  curves: pd.DataFrame, actuation: pd.DataFrame,
                  jobs: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Every table of the module docstring from the per-run parts.

    The one route from runs to tables: :func:`build_tables` (run folders), the compact
    results folder (:mod:`infantroll.experiments.results`) and the synthetic tables all
    call it, so their tables cannot drift apart.

    Parameters
    ----------
    spec : ExperimentSpec
        The experiment.
    info : pandas.DataFrame
        :func:`run_info` rows (every planned run, with its status).
    ep : pandas.DataFrame
        Analysed episodes of the done runs with condition columns (:func:`flag_episodes`).
    curves, actuation, jobs : pandas.DataFrame
        The ``learning_curves``, ``actuation`` and ``jobs`` tables.
    """
    conditions = conditions_table(spec, info, ep)
    runs = runs_table(info, ep)
    runs["first_70_timestep"] = first_learned(curves, list(runs["run"])).to_numpy()
    runs["rule_model"] = rule_model_flags(spec, runs)
    return {
        "runs": runs,
        "episodes": ep,
        "conditions": conditions,
        "grid": grid_table(info, ep),
        "patterns": patterns_table(ep, rule_model_run(spec, runs)),
        "jsd": divergence_table(spec, ep),
        "sweep": sweep_table(spec, conditions),
        "learning_curves": curves,
        "actuation": actuation,
        "jobs": jobs,
        **reference_tables(),
    }


def build_tables(spec: ExperimentSpec, jobs: Sequence[Job]) -> dict[str, pd.DataFrame]:
    """Every table of the module docstring, from the run folders of ``jobs``."""
    info = run_info(spec, jobs)
    ep = episode_frame(spec, jobs, info)
    return derive_tables(spec, info, ep, learning_curves(jobs, info),
                         actuation_table(spec, jobs, ep), job_table(jobs))


def _write_parquet(path: Path, frame: pd.DataFrame) -> None:
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    atomic_write_bytes(path, buf.getvalue())


def aggregate(spec: ExperimentSpec, exp_dir: Path | str,
              jobs: Sequence[Job] | None = None) -> Path:
    """Write every table to ``exp_dir/tables/`` (atomically, file by file).

    Returns
    -------
    pathlib.Path
        The tables folder.
    """
    exp_dir = Path(exp_dir)
    jobs = list(jobs) if jobs is not None else expand_jobs(spec, exp_dir)
    folder = ExperimentFolder(exp_dir)
    for name, frame in build_tables(spec, jobs).items():
        _write_parquet(folder.table(name), frame)
    return folder.tables


def load_tables(exp_dir: Path | str) -> dict[str, pd.DataFrame]:
    """Read the tables of an experiment folder.

    Raises
    ------
    FileNotFoundError
        If the folder has no tables yet (the message names the command that makes them).
    """
    folder = ExperimentFolder(Path(exp_dir))
    missing = [n for n in TABLES if not folder.table(n).is_file()]
    if missing:
        raise FileNotFoundError(f"{folder.tables} lacks {missing}: run `infantroll experiment "
                                f"run SPEC --out {exp_dir}` first")
    return {n: pd.read_parquet(folder.table(n)) for n in TABLES}
