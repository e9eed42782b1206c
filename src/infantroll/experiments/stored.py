"""Reading a results folder: its stored runs, every table rebuilt from them, ``runs.csv``.

:func:`load_results` rebuilds every table of :mod:`infantroll.experiments.tables` with
the functions the aggregator uses; a stored run is checked against the sha256 its
``run.json`` records before it is read.
"""

from __future__ import annotations

import hashlib
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.atomic import atomic_write_text
from infantroll.experiments import tables as agg
from infantroll.experiments.jobs import Job, expand_jobs
from infantroll.experiments.results_files import (
    ResultsCorrupt,
    _corrupt,
    _read_json,
    check_whole,
    is_results_folder,
)
from infantroll.experiments.spec import ExperimentSpec, read_spec_file
from infantroll.runfolder import (
    ACTUATION_FILE,
    CONFIG_FILE,
    CURVE_FILE,
    EPISODES_FILE,
    OUTCOMES_FILE,
    RUN_FILE,
    RUNS_DIR,
    SENSITIVITY_FILE,
    SPEC_FILE,
    VERSIONS_FILE,
)

#: The columns ``runs.csv`` starts with (the rest: every ``runs`` table column).
RUNS_CSV_COLUMNS: tuple[str, ...] = (
    "run", "condition", "role", "body_age", "actuation_age", "seed", "preset", "timesteps",
    "status", "eval_successes", "eval_episodes", "first_70_timestep", "wall_s", "cpu_s",
    "trainer")
_JOB_COLUMNS = ("run", "condition", "seed", "status", "attempts", "error", "host",
                "timesteps", "planned_episodes", "trained_steps", "evaluated_episodes",
                "train_s", "eval_s", "analysis_s", "total_s", "wall_s", "cpu_s", "cpu_shared_by",
                "train_wall_s", "trainer", "cohort")


@dataclass(frozen=True)
class StoredRun:
    """One run of a results folder."""

    path: Path
    meta: dict[str, Any]

    @property
    def run(self) -> str:
        """The run id."""
        return str(self.meta["run"])

    def fault(self) -> str | None:
        """What is wrong with its files (missing, or not the sha256 ``run.json`` records).

        None if nothing is. A run exported before the hashes is checked by reading its
        tables instead (a truncated parquet does not parse).
        """
        hashes = dict(self.meta.get("sha256") or {})
        if not hashes:
            return self._unreadable()
        for name, digest in sorted(hashes.items()):
            path = self.path / name
            try:
                actual = hashlib.sha256(path.read_bytes()).hexdigest()
            except OSError:
                return f"{path} is missing"
            if actual != digest:
                return (f"{path} differs from the sha256 recorded in {RUN_FILE} "
                        "(truncated or altered)")
        return None

    def _unreadable(self) -> str | None:
        import pyarrow as pa

        try:
            self.episodes(), self.curve(), self.actuation()
        except (OSError, ValueError, pa.ArrowException, pd.errors.ParserError) as err:
            return f"{self.path} holds a file that does not read ({err})"
        return None

    def check(self) -> None:
        """Raise :class:`ResultsCorrupt` (one line) if :meth:`fault` finds something."""
        fault = self.fault()
        if fault is not None:
            raise ResultsCorrupt(f"{fault}; run the study's `infantroll experiment run` "
                                 f"command again to re-export or retrain {self.run}, or "
                                 f"delete {self.path}")

    def episodes(self) -> pd.DataFrame:
        """Its analysed episodes, trained embodiment first, floats as 64-bit again.

        The other embodiments' episodes have their outcome columns only (the rest NaN).
        """
        frames = [_read_parquet(self.path / EPISODES_FILE)]
        if (self.path / OUTCOMES_FILE).is_file():
            frames.append(_read_parquet(self.path / OUTCOMES_FILE))
        out = pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
        for col in out.columns:
            if out[col].dtype == np.float32:
                out[col] = out[col].astype(np.float64)
        return out

    def curve(self) -> pd.DataFrame | None:
        """Its learning curve, or None."""
        path = self.path / CURVE_FILE
        return pd.read_csv(path) if path.is_file() else None

    def actuation(self) -> pd.DataFrame | None:
        """Its Fig. 6b traces (single model only), or None."""
        path = self.path / ACTUATION_FILE
        return _read_parquet(path) if path.is_file() else None

    def config_text(self) -> str:
        """Its saved ``config.toml``."""
        return (self.path / CONFIG_FILE).read_text()

    def same_content(self, other: StoredRun) -> bool:
        """True if both hold the same computation and the same results (costs aside)."""
        if (self.meta.get("fingerprint") != other.meta.get("fingerprint")
                or self.config_text() != other.config_text()
                or not self.episodes().equals(other.episodes())):
            return False
        for a, b in ((self.curve(), other.curve()), (self.actuation(), other.actuation())):
            if (a is None) != (b is None) or (a is not None and not a.equals(b)):
                return False
        return True


def _read_parquet(path: Path) -> pd.DataFrame:
    """A run's table; a missing or damaged file is one line naming it, never a guess."""
    if not path.is_file():
        raise _corrupt(path, "missing, though the run's run.json is there")
    try:
        return pd.read_parquet(path)
    except (OSError, ValueError) as err:  # pyarrow's ArrowInvalid is a ValueError
        raise _corrupt(path, f"not a parquet table: {type(err).__name__}") from None


def stored_runs(results: Path | str) -> dict[str, StoredRun]:
    """Every complete run of a results folder, by run id."""
    out = {}
    for path in sorted((Path(results) / RUNS_DIR).glob(f"*/{RUN_FILE}")):
        meta = _read_json(path)
        if meta.get("run") == path.parent.name:
            out[path.parent.name] = StoredRun(path.parent, meta)
    return out


def _whole_results(results: Path | str) -> Path:
    """``results`` as a path, once it is a whole results folder; else raise."""
    results = Path(results)
    check_whole(results)
    if not is_results_folder(results):
        raise FileNotFoundError(f"{results} is not a results folder (no {SPEC_FILE} and "
                                f"{VERSIONS_FILE}); see docs/results.md")
    return results


def load_spec_of(results: Path | str) -> ExperimentSpec:
    """The spec of a results folder.

    Raises
    ------
    FileNotFoundError
        If ``results`` is no results folder.
    """
    results = _whole_results(results)
    return read_spec_file(results / SPEC_FILE)


def load_results(results: Path | str) -> tuple[ExperimentSpec, dict[str, pd.DataFrame]]:
    """The spec and every table of :data:`infantroll.experiments.TABLES`, from ``results``.

    Planned runs the folder does not hold are rows with status ``missing``; a stored run
    whose fingerprint is not the spec's has status ``stale`` and is not counted.

    Returns
    -------
    tuple of (ExperimentSpec, dict of str to pandas.DataFrame)
        Tables as :func:`~infantroll.experiments.tables.build_tables` gives them, plus
        ``sensitivity`` (empty where no run has one).
    """
    spec = load_spec_of(results)
    stored = stored_runs(results)
    jobs = expand_jobs(spec, Path(results) / "_")  # paths unused: nothing is read there
    single = spec.single_model_run()
    rows, states = [], {}
    for job in jobs:
        run = stored.get(job.job_id)
        status = ("missing" if run is None else "done"
                  if run.meta.get("fingerprint") == job.fingerprint() else "stale")
        states[job.job_id] = status
        rows.append(agg.run_row(spec, job, status, single))
    info = pd.DataFrame(rows)
    meta = info.set_index("run")
    done = [j for j in jobs if states[j.job_id] == "done"]
    parts = {j.job_id: _read_run(stored[j.job_id]) for j in done}
    ep = agg.combine_episodes(spec, [agg.label_episodes(parts[j.job_id][0], j.job_id,
                                                        meta.loc[j.job_id]) for j in done])
    curves = [agg.label_curve(c, {"run": j.job_id, **meta.loc[j.job_id].to_dict()})
              for j in done if (c := parts[j.job_id][1]) is not None]
    traces = [t for j in done if (t := parts[j.job_id][2]) is not None]
    tables = agg.derive_tables(
        spec, info, ep, pd.concat(curves, ignore_index=True) if curves else agg.empty_curves(),
        pd.concat(traces, ignore_index=True) if traces
        else agg.actuation_table(spec, [], ep.iloc[0:0]),
        _job_rows(jobs, stored, states))
    tables["sensitivity"] = _sensitivity(stored, done)
    return spec, tables


def _read_run(run: StoredRun) -> tuple[pd.DataFrame, pd.DataFrame | None,
                                       pd.DataFrame | None]:
    """A stored run's episodes, curve and traces, checked (:meth:`StoredRun.check`).

    Raises
    ------
    ResultsCorrupt
        One line naming the file or the run's folder, if a file differs from its hash or
        does not parse.
    """
    run.check()
    return run.episodes(), run.curve(), run.actuation()


def _job_rows(jobs: Sequence[Job], stored: Mapping[str, StoredRun],
              states: Mapping[str, str]) -> pd.DataFrame:
    rows = []
    for job in jobs:
        meta = stored[job.job_id].meta if states[job.job_id] == "done" else {}
        row = {"run": job.job_id, "condition": job.condition, "seed": job.seed,
               "status": states[job.job_id], "attempts": int(meta.get("attempts", 0)),
               "error": None, "host": meta.get("host"), "trainer": meta.get("trainer"),
               "cohort": meta.get("cohort"),
               "timesteps": job.config.total_timesteps, "planned_episodes": job.episodes}
        for key in ("trained_steps", "evaluated_episodes", "train_s", "eval_s",
                    "analysis_s", "total_s", "wall_s", "cpu_s", "cpu_shared_by",
                    "train_wall_s"):
            value = meta.get(key)
            row[key] = float(value) if value is not None else float("nan")
        rows.append(row)
    frame = pd.DataFrame(rows, columns=list(_JOB_COLUMNS))
    for key in ("trained_steps", "evaluated_episodes", "train_s", "eval_s", "analysis_s",
                "total_s"):
        frame[key] = frame[key].fillna(0.0)  # what a missing run has cost so far
    return frame


def _sensitivity(stored: Mapping[str, StoredRun], done: Sequence[Job]) -> pd.DataFrame:
    frames = [pd.read_csv(p).assign(run=j.job_id) for j in done
              if (p := stored[j.job_id].path / SENSITIVITY_FILE).is_file()]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def runs_csv(tables: Mapping[str, pd.DataFrame]) -> pd.DataFrame:
    """``runs.csv``: :data:`RUNS_CSV_COLUMNS`, then every other ``runs`` column."""
    runs = tables["runs"].copy()
    jobs = tables["jobs"].set_index("run")
    runs["body_age"] = runs["train_body_age"]
    runs["actuation_age"] = runs["train_actuation_age"]
    runs["eval_successes"] = runs["n_success"]
    runs["eval_episodes"] = runs["n_episodes"]
    runs["wall_s"] = runs["run"].map(jobs["wall_s"]) if "wall_s" in jobs else float("nan")
    runs["cpu_s"] = runs["run"].map(jobs["cpu_s"]) if "cpu_s" in jobs else float("nan")
    runs["trainer"] = runs["run"].map(jobs["trainer"]) if "trainer" in jobs else None
    for col in ("eval_successes", "eval_episodes", "first_70_timestep"):
        runs[col] = runs[col].astype("Int64")
    rest = [c for c in runs.columns if c not in RUNS_CSV_COLUMNS]
    return runs[[*RUNS_CSV_COLUMNS, *rest]]


def update_results(results: Path | str) -> dict[str, pd.DataFrame]:
    """Rewrite the folder's summary CSVs from its runs; returns every table."""
    results = Path(results)
    _, tables = load_results(results)
    for name, frame in (("runs", runs_csv(tables)), ("grid", tables["grid"]),
                        ("conditions", tables["conditions"])):
        atomic_write_text(results / f"{name}.csv", frame.to_csv(index=False,
                                                                float_format="%.6g"))
    return tables


@dataclass(frozen=True)
class StudySummary:
    """A results folder's summary without its spec being typed (see :func:`read_summary`)."""

    spec: dict[str, Any]  #: ``experiment.toml`` as plain TOML values
    runs: pd.DataFrame  #: ``runs.csv``
    curves: pd.DataFrame  #: the ``curve.csv`` of every done run, with column ``run``
    configs: Mapping[str, str]  #: the saved ``config.toml`` of every done run that has one


def read_summary(results: Path | str) -> StudySummary:
    """``experiment.toml``, ``runs.csv`` and the done runs' curves and configs.

    Unlike :func:`load_results` it does not type the spec, so it reads a folder whose
    spec names settings this code does not know (a study of a later version, or
    of tasks added on another branch); ``runs.csv`` is the folder's summary, written by
    :func:`update_results`, with each run's status.

    Raises
    ------
    FileNotFoundError
        If ``results`` is no results folder.
    """
    results = _whole_results(results)
    spec = tomllib.loads((results / SPEC_FILE).read_text(encoding="utf-8"))
    runs = pd.read_csv(results / "runs.csv")
    stored = stored_runs(results)
    done = [r for r in runs.loc[runs["status"] == "done", "run"] if r in stored]
    frames = [c.assign(run=r) for r in done if (c := stored[r].curve()) is not None]
    curves = (pd.concat(frames, ignore_index=True) if frames
              else pd.DataFrame(columns=["run", "timesteps", "recent_success"]))
    return StudySummary(spec, runs, curves, {r: stored[r].config_text() for r in done
                                              if (stored[r].path / CONFIG_FILE).is_file()})
