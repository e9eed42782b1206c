"""Compact results of an experiment: small, lasting, mergeable; no models or trajectories.

Every experiment keeps a results folder up to date as its jobs finish (the runner calls
:func:`export_run` and :func:`update_results`), so it can be committed, copied to
another machine or merged with results made elsewhere (:func:`merge_results`) without
an export step. Everything the report needs is in it: :func:`load_results` rebuilds
every table of :mod:`infantroll.experiments.tables` from it with the same functions
the aggregator uses, so ``infantroll report`` renders without the run folders.

Layout (``docs/results.md``)::

    experiment.toml       the spec; its seeds are those of the runs the folder may hold
    versions.json         package versions the runs were made with (one set per folder)
    runs.csv              one row per planned run (RUNS_CSV_COLUMNS first)
    grid.csv              success of every model on every evaluated embodiment
    conditions.csv        per-condition summaries
    .gitignore            keeps a report written here out of git
    runs/<run>/
      config.toml         the run's saved training config (retrain it alone from this)
      run.json            identity (fingerprint), versions, git commit, host, costs
      episodes.parquet    every analysed episode of the trained embodiment: outcome,
                          durations, patterns, velocities, timings
      outcomes.parquet    the other embodiments' episodes: outcome columns only
      curve.csv           learning curve (progress.csv: timesteps, success, rho, ...)
      actuation.parquet   the single model only: Fig. 6b actuation traces
      sensitivity.csv     where ``infantroll analyze RUN --sensitivity`` ran

A run is identified by its id (``<condition>_seed<S>``) and its job fingerprint (the
config and evaluations it computes); its content (config, episodes, curve, traces) is
what a merge compares, its costs and host are not.

``run.json`` records the sha256 of each of its run's files (``sha256``; runs exported
before it load unchecked), so a truncated or altered file is refused in one line
(:class:`ResultsCorrupt`) and a rerun of the study re-exports or retrains that run;
a file that does not parse is refused the same way.

This module writes a results folder (claim it, export a run into it, keep it in sync)
and is the one to import from; the rest lives beside it and is re-exported here:
:mod:`~infantroll.experiments.results_files` (errors, JSON and parquet, a folder's
wholeness), :mod:`~infantroll.experiments.versions` (package versions, the install
hint), :mod:`~infantroll.experiments.stored` (reading: stored runs, :func:`load_results`,
``runs.csv``) and :mod:`~infantroll.experiments.merge` (specs of one study, merging).
"""


from __future__ import annotations

import hashlib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.experiments import tables as agg
from infantroll.experiments.jobs import Job, read_state
from infantroll.experiments.merge import (
    check_same_study,
    merge_results,
    spec_differences,
    union_spec,
)
from infantroll.experiments.results_files import (
    ResultsCorrupt,
    ResultsMismatch,
    _float32,
    _parquet_bytes,
    _read_json,
    _write_json,
    check_whole,
    is_results_folder,
)
from infantroll.experiments.spec import ExperimentSpec, read_spec_file
from infantroll.experiments.stored import (
    RUNS_CSV_COLUMNS,
    StoredRun,
    load_results,
    load_spec_of,
    runs_csv,
    stored_runs,
    update_results,
)
from infantroll.experiments.versions import (
    CONSTRAINTS_FILE,
    VERSIONED,
    _version_difference,
    current_versions,
    held_versions,
    install_hint,
    normalise_versions,
    study_commit,
)
from infantroll.runfolder import (
    ACTUATION_FILE,
    CONFIG_FILE,
    CURVE_FILE,
    EPISODES_FILE,
    OUTCOMES_FILE,
    RESULTS_DIR,
    RESULTS_LINK,
    RUN_FILE,
    RUNS_DIR,
    SENSITIVITY_FILE,
    SPEC_FILE,
    VERSIONS_FILE,
)

# Every name callers have imported from here, wherever it now lives.
__all__ = [
    "CONSTRAINTS_FILE", "OUTCOME_COLUMNS", "RUNS_CSV_COLUMNS", "VERSIONED", "ResultsCorrupt",
    "ResultsMismatch", "StoredRun", "check_results", "check_same_study", "check_whole",
    "claim_results", "current_versions", "export_run", "folder_size", "held_versions",
    "in_results", "install_hint", "is_exported", "is_results_folder", "link_results",
    "load_results", "load_spec_of", "merge_results", "normalise_versions", "results_dir_for",
    "runs_csv", "spec_differences", "split_episodes", "stored_runs", "study_commit",
    "sync_results", "union_spec", "update_results", "write_run"]

#: What ``outcomes.parquet`` keeps of an episode on an embodiment it was not trained on.
OUTCOME_COLUMNS: tuple[str, ...] = ("run", "embodiment", "body_age", "actuation_age",
                                    "actions", "episode", "seed", "success",
                                    "t_side_lying", "t_success", "rho_max", "direction")


# -- where an experiment's results go --------------------------------------------------
def results_dir_for(exp_dir: Path | str) -> Path:
    """The results folder of an experiment folder (its link file, else ``results/``)."""
    exp_dir = Path(exp_dir)
    link = exp_dir / RESULTS_LINK
    if link.is_file():
        return Path(link.read_text().strip())
    return exp_dir / RESULTS_DIR


def check_results(results: Path | str, spec: ExperimentSpec,
                  versions: Mapping[str, str] | None = None) -> ExperimentSpec | None:
    """Refuse a results folder that ``spec`` may not write into; writes nothing.

    Returns
    -------
    ExperimentSpec or None
        The spec saved in the folder (None: no results folder there yet).

    Raises
    ------
    ResultsMismatch
        If the folder holds another study or results of other package versions (the
        message says how to install those).
    ResultsCorrupt
        If its ``experiment.toml`` or ``versions.json`` is missing or unreadable.
    """
    results = Path(results)
    versions = normalise_versions(versions) if versions is not None else current_versions()
    check_whole(results)
    if not is_results_folder(results):
        return None
    saved = read_spec_file(results / SPEC_FILE)
    check_same_study(saved, spec, f"{results} holds other results")
    held = held_versions(results)
    if held and held != versions:
        raise ResultsMismatch(f"{results} holds results made with other versions "
                              f"({_version_difference(held, versions)}); "
                              f"{install_hint(held, study_commit(results))}, or use another "
                              "results folder")
    return saved


def claim_results(results: Path | str, spec: ExperimentSpec,
                  versions: Mapping[str, str] | None = None) -> ExperimentSpec:
    """Create ``results`` for ``spec``, or check an existing one holds the same study.

    The saved spec becomes the union of both seed lists, so a study extended by seeds
    keeps writing into the same folder. ``versions`` (default: this environment's) must
    be the folder's.

    Returns
    -------
    ExperimentSpec
        The spec now saved in the folder.

    Raises
    ------
    ResultsMismatch, ResultsCorrupt
        As :func:`check_results`.
    """
    results = Path(results)
    versions = normalise_versions(versions) if versions is not None else current_versions()
    saved = check_results(results, spec, versions)
    if saved is not None:
        spec = union_spec(saved, spec)
    results.mkdir(parents=True, exist_ok=True)
    atomic_write_text(results / SPEC_FILE, spec.to_toml())
    _write_json(results / VERSIONS_FILE, {"versions": versions})
    atomic_write_text(results / ".gitignore", "report/\n")
    return spec


def link_results(exp_dir: Path, results: Path | str | None) -> Path:
    """Record where ``exp_dir``'s results go (None: the default, or the one linked)."""
    if results is None:
        return results_dir_for(exp_dir)
    path = Path(results).resolve()
    if path != (exp_dir / RESULTS_DIR).resolve():
        atomic_write_text(exp_dir / RESULTS_LINK, str(path) + "\n")
    return path


# -- one run in, one run out -----------------------------------------------------------
def _run_meta(job: Job) -> dict[str, Any]:
    from infantroll.train.run import read_meta

    meta = read_meta(job.run_dir)
    state = read_state(job)
    history = state.get("history", [])
    costs = {k: float(sum(h.get(k, 0) or 0 for h in history))
             for k in ("trained_steps", "evaluated_episodes", "train_s", "eval_s",
                       "analysis_s", "total_s")}
    cohort = meta.get("cohort") if isinstance(meta.get("cohort"), dict) else None
    return {"run": job.job_id, "condition": job.condition, "seed": job.seed,
            "fingerprint": job.fingerprint(), "finished": state.get("finished"),
            "attempts": int(state.get("attempts", len(history))), "host": state.get("host"),
            "versions": normalise_versions(meta.get("versions", {})),
            "git_commit": meta.get("git_commit") or meta.get("git"),
            "timesteps": int(meta.get("timesteps", job.config.total_timesteps)),
            "wall_s": meta.get("wall_s_last_session"),
            "cpu_s": meta.get("cpu_s_last_session"),
            # A cohort member's cpu_s is its process's, shared by this many members.
            "cpu_shared_by": meta.get("cpu_shared_by"),
            # Which trainer made it: a plain run, or a member of a cohort of K models.
            "trainer": f"cohort of {int(cohort.get('size', 0))}" if cohort is not None
            else "plain",
            # The cohort's run folders (recorded since 2026-12-17), one name per cohort.
            "cohort": "+".join(cohort["members"]) if cohort is not None and cohort.get("members")
            else None, **costs}


def is_exported(job: Job, results: Path) -> bool:
    """True if ``results`` holds ``job``'s latest finished state."""
    folder = results / RUNS_DIR / job.job_id
    meta = _read_json(folder / RUN_FILE)
    return (meta.get("fingerprint") == job.fingerprint()
            and meta.get("finished") == read_state(job).get("finished")
            and StoredRun(folder, meta).fault() is None)


def in_results(job: Job, results: Path) -> bool:
    """True if ``results`` holds a finished run of ``job``'s definition (same fingerprint).

    Such a job need not run again in this experiment folder, even if its run folder is
    gone (another machine, an earlier sitting): its compact results are what a study
    keeps (``run.json`` is written last, so a run folder with it is whole). A run whose
    files differ from their recorded hashes is not held: it runs again.
    """
    folder = results / RUNS_DIR / job.job_id
    meta = _read_json(folder / RUN_FILE)
    return (bool(meta) and meta.get("fingerprint") == job.fingerprint()
            and StoredRun(folder, meta).fault() is None)


def split_episodes(episodes: pd.DataFrame, body_age: float,
                   actuation_age: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """A run's episodes as (trained embodiment, every column; others, outcome columns).

    Patterns, velocities and timings are only ever read at the trained embodiment
    (:func:`~infantroll.experiments.tables.flag_episodes`), so the cross-embodiment
    episodes keep only what the grid needs; that keeps a study a few MB.
    """
    matched = (episodes["body_age"] == body_age) & (episodes["actuation_age"] == actuation_age)
    keep = [c for c in OUTCOME_COLUMNS if c in episodes.columns]
    return (episodes[matched].reset_index(drop=True),
            episodes.loc[~matched, keep].reset_index(drop=True))


def write_run(results: Path, meta: dict[str, Any], episodes: pd.DataFrame, config_text: str,
              *, curve: pd.DataFrame | None = None, actuation: pd.DataFrame | None = None,
              sensitivity: str | None = None) -> Path:
    """Write one run's compact results (every file atomic, ``run.json`` last).

    ``episodes`` is the run's ``analysis/episodes.parquet``; ``meta`` must hold ``run``,
    ``fingerprint``, ``train_body_age`` and ``train_actuation_age``.
    """
    out = Path(results) / RUNS_DIR / str(meta["run"])
    matched, others = split_episodes(episodes, meta["train_body_age"],
                                     meta["train_actuation_age"])
    files: dict[str, bytes] = {EPISODES_FILE: _parquet_bytes(_float32(matched))}
    if not others.empty:
        files[OUTCOMES_FILE] = _parquet_bytes(_float32(others))
    files[CONFIG_FILE] = config_text.encode("utf-8")
    if curve is not None:
        files[CURVE_FILE] = agg.curve_columns(curve).to_csv(
            index=False, float_format="%.6g").encode("utf-8")
    if actuation is not None and not actuation.empty:
        files[ACTUATION_FILE] = _parquet_bytes(actuation)
    if sensitivity is not None:
        files[SENSITIVITY_FILE] = sensitivity.encode("utf-8")
    for name, payload in files.items():
        atomic_write_bytes(out / name, payload)
    # run.json last: a run folder without it is incomplete and is not read. Its hashes
    # tell a damaged file from a good one.
    _write_json(out / RUN_FILE, {**meta, "sha256": {
        name: hashlib.sha256(payload).hexdigest() for name, payload in files.items()}})
    return out


def export_run(spec: ExperimentSpec, job: Job, results: Path | str) -> Path:
    """Copy a finished job's compact results into ``results/runs/<run>/``.

    Raises
    ------
    ResultsMismatch
        If the run was made with other package versions than the folder's.
    """
    from infantroll.analysis.evaluations import non_roll_reason
    from infantroll.analysis.pipeline import ANALYSIS_DIR, task_episodes
    from infantroll.analysis.pipeline import EPISODES_FILE as RUN_EPISODES
    from infantroll.analysis.sensitivity import SENSITIVITY_FILE as RUN_SENSITIVITY
    from infantroll.train.progress import training_wall_s
    from infantroll.train.run import CONFIG_FILE as RUN_CONFIG
    from infantroll.train.run import PROGRESS_FILE

    results = Path(results)
    meta = _run_meta(job)
    held = held_versions(results)
    if held and held != meta["versions"]:
        raise ResultsMismatch(f"{job.job_id} was made with other versions than {results} "
                              f"({_version_difference(held, meta['versions'])})")
    c = spec.condition(job.condition)
    meta.update(train_body_age=c.body_age, train_actuation_age=c.actuation_age)
    # A milestone task has no roll analysis: its evaluation episodes, analysis blank.
    episodes = (task_episodes(job.run_dir) if non_roll_reason(job.run_dir)
                else pd.read_parquet(job.run_dir / ANALYSIS_DIR / RUN_EPISODES))
    traces = None
    if spec.single_model_run() == (job.condition, job.seed):
        info = agg.run_info(spec, [job]).iloc[0]
        labelled = agg.combine_episodes(spec, [agg.label_episodes(episodes.copy(),
                                                                  job.job_id, info)])
        traces = agg.actuation_table(spec, [job], labelled)
    progress = job.run_dir / PROGRESS_FILE
    curve = pd.read_csv(progress) if progress.is_file() else None
    # Every session's, where a run was resumed (wall_s is the last session's only).
    meta["train_wall_s"] = training_wall_s(curve) if curve is not None else None
    sensitivity = job.run_dir / ANALYSIS_DIR / RUN_SENSITIVITY
    return write_run(results, meta, episodes, (job.run_dir / RUN_CONFIG).read_text(),
                     curve=curve,
                     actuation=traces,
                     sensitivity=sensitivity.read_text() if sensitivity.is_file() else None)


def sync_results(spec: ExperimentSpec, jobs: Sequence[Job], results: Path | str,
                 done: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Export every job in ``done`` that ``results`` lacks, then :func:`update_results`."""
    results = Path(results)
    for job in jobs:
        if job.job_id in done and not is_exported(job, results):
            export_run(spec, job, results)
    return update_results(results)


def folder_size(results: Path | str) -> int:
    """Bytes of every file in a results folder (a report written into it excluded)."""
    results = Path(results)
    return sum(p.stat().st_size for p in results.rglob("*")
               if p.is_file() and "report" not in p.relative_to(results).parts)

