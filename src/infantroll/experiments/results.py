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
"""

from __future__ import annotations

import hashlib
import io
import json
import platform
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.experiments import tables as agg
from infantroll.experiments.jobs import Job, expand_jobs, read_state
from infantroll.experiments.spec import ExperimentSpec, read_spec_file, spec_from_dict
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

#: The columns ``runs.csv`` starts with (the rest: every ``runs`` table column).
RUNS_CSV_COLUMNS: tuple[str, ...] = (
    "run", "condition", "role", "body_age", "actuation_age", "seed", "preset", "timesteps",
    "status", "eval_successes", "eval_episodes", "first_70_timestep", "wall_s", "cpu_s",
    "trainer")
#: Packages whose versions must agree between runs of one results folder.
VERSIONED: tuple[str, ...] = ("python", "infantroll", "mujoco", "gymnasium",
                              "stable-baselines3", "torch", "numpy")
#: What ``outcomes.parquet`` keeps of an episode on an embodiment it was not trained on.
OUTCOME_COLUMNS: tuple[str, ...] = ("run", "embodiment", "body_age", "actuation_age",
                                    "actions", "episode", "seed", "success",
                                    "t_side_lying", "t_success", "rho_max", "direction")
_JOB_COLUMNS = ("run", "condition", "seed", "status", "attempts", "error", "host",
                "timesteps", "planned_episodes", "trained_steps", "evaluated_episodes",
                "train_s", "eval_s", "analysis_s", "total_s", "wall_s", "cpu_s", "cpu_shared_by",
                "train_wall_s", "trainer", "cohort")


class ResultsMismatch(ValueError):
    """Two results (or a results folder and an experiment) that may not be combined."""


class ResultsCorrupt(ResultsMismatch):
    """A results folder with a file missing, truncated, altered or unreadable.

    Such a file is never read as if it were fine.
    """


#: The constraints file (in a source checkout) pinning the versions the committed study
#: ``results/reproduction`` was made with.
CONSTRAINTS_FILE = "constraints/reproduction.txt"


# -- small helpers ---------------------------------------------------------------------
def _float32(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with 64-bit float columns stored as 32-bit (7 significant digits).

    Every quantity in an episode table (seconds, 1/s, rho, R²) is far coarser than
    that, and it takes a study's folder from about 10 MB to a few.
    """
    out = frame.copy()
    for col in out.columns:
        if out[col].dtype == np.float64:
            out[col] = out[col].astype(np.float32)
    return out


def _parquet_bytes(frame: pd.DataFrame) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    # Neither pandas' schema metadata nor column statistics: for a run's few hundred
    # episodes they are half the file, and these tables read back the same without them
    # (plain columns, a range index).
    table = pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(None)
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", write_statistics=False)
    return buf.getvalue()


def _write_json(path: Path, value: Any) -> None:
    atomic_write_text(path, json.dumps(value, indent=2, sort_keys=True, default=str) + "\n")


def _read_json(path: Path) -> dict[str, Any]:
    """The JSON object in ``path``; {} if there is no such file.

    Raises
    ------
    ResultsCorrupt
        If the file is there but holds no JSON object (a damaged copy, not a missing one).
    """
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        return {}
    try:
        value = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise _corrupt(Path(path), f"not JSON: {err}") from None
    if not isinstance(value, dict):
        raise _corrupt(Path(path), "not a JSON object")
    return value


def _corrupt(path: Path, why: str) -> ResultsCorrupt:
    """The one-line error for an unreadable file of a results folder."""
    fix = "restore it (git checkout, or the copy it came from)"
    if path.parent.parent.name == RUNS_DIR:  # a run's file: that run can be made again
        fix += f", or delete {path.parent} so that the study makes that run again"
    return ResultsCorrupt(f"{path} is unreadable ({why}); {fix}")


def check_whole(results: Path | str) -> None:
    """Refuse a folder holding stored runs but not the files that say what they are.

    Without ``experiment.toml`` or ``versions.json`` a folder of runs would be taken for
    a new one and get this environment's spec or versions written over the truth.

    Raises
    ------
    ResultsCorrupt
        Naming the missing file.
    """
    results = Path(results)
    if not any((results / RUNS_DIR).glob(f"*/{RUN_FILE}")):
        return
    for name in (SPEC_FILE, VERSIONS_FILE):
        if not (results / name).is_file():
            raise ResultsCorrupt(f"{results} holds runs ({RUNS_DIR}/*/{RUN_FILE}) but no "
                                 f"{name}; restore it (git checkout, or the copy it came "
                                 "from) before reading or extending these results")


def held_versions(results: Path | str) -> dict[str, str]:
    """The versions a results folder's runs were made with ({} for a new folder).

    Raises
    ------
    ResultsCorrupt
        If ``versions.json`` is there but holds no ``versions`` table.
    """
    path = Path(results) / VERSIONS_FILE
    values = _read_json(path)
    if path.is_file() and not isinstance(values.get("versions"), dict):
        raise _corrupt(path, 'no "versions" table')
    return dict(values.get("versions", {}))


def _pins(path: Path) -> dict[str, str]:
    """``name==version`` lines of a pip constraints file ({} if there is none)."""
    try:
        lines = path.read_text().splitlines()
    except OSError:
        return {}
    pins = (line.split("#")[0].strip().partition("==") for line in lines)
    return {name.strip().lower(): version.strip() for name, sep, version in pins if sep}


def study_commit(results: Path | str) -> str | None:
    """The git commit of the code that made a results folder's newest run, if recorded."""
    newest: tuple[str, str] | None = None
    for path in sorted((Path(results) / RUNS_DIR).glob(f"*/{RUN_FILE}")):
        meta = _read_json(path)
        commit, finished = meta.get("git_commit"), str(meta.get("finished", ""))
        if commit and (newest is None or finished > newest[0]):
            newest = (finished, str(commit))
    return newest[1] if newest else None


def install_hint(held: Mapping[str, str], commit: str | None = None) -> str:
    """How to install the versions ``held`` (a results folder's), as one clause.

    Names :data:`CONSTRAINTS_FILE` when it pins exactly these versions (the committed
    study's), else lists them. Local version labels (``+cpu``) are not pip's to pin.
    Where infantroll's own version differs from this one, its code is part of the
    install: a worktree at ``commit`` (the study's, :func:`study_commit`), installed with
    this checkout's constraints file.
    """
    def plain(version: str) -> str:
        return version.split("+")[0]

    target, code = ".", ""
    ours = current_versions()["infantroll"]
    if commit and held.get("infantroll") not in (None, "unknown", ours):
        target = f"../infantroll-{held['infantroll']}"
        code = f"git worktree add {target} {commit[:12]} && "
    pins = _pins(Path(__file__).resolve().parents[3] / CONSTRAINTS_FILE)
    pinned = [k for k in VERSIONED if k in pins]
    if pinned and all(plain(held.get(k, "")) == pins[k] for k in pinned):
        torch = f"pip install torch=={pins['torch']} && " if "torch" in pins else ""
        constraints = CONSTRAINTS_FILE if target == "." else Path(
            __file__).resolve().parents[3] / CONSTRAINTS_FILE
        return (f"to continue it, install the code and versions it was made with: {code}"
                f"{torch}pip install -c {constraints} -e {target}")
    packages = " ".join(f"{k}=={plain(held[k])}" for k in VERSIONED[2:]
                        if held.get(k) not in (None, "unknown", "not installed"))
    return (f"to continue it, install the code and versions it was made with (Python "
            f"{held.get('python', 'unknown')}): {code}pip install {packages}"
            + (f" && pip install --no-deps -e {target}" if code else ""))


def normalise_versions(versions: Mapping[str, str]) -> dict[str, str]:
    """The :data:`VERSIONED` packages of a run's ``meta.json`` versions; Python as X.Y."""
    out = {k: str(versions.get(k, "unknown")) for k in VERSIONED}
    out["python"] = ".".join(out["python"].split(".")[:2])
    return out


def current_versions() -> dict[str, str]:
    """:func:`normalise_versions` of this Python environment."""
    from importlib import metadata

    found = {"python": platform.python_version()}
    for pkg in VERSIONED[1:]:
        try:
            found[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            found[pkg] = "not installed"
    return normalise_versions(found)


def _version_difference(a: Mapping[str, str], b: Mapping[str, str]) -> str:
    return ", ".join(f"{k} {a.get(k)} vs {b.get(k)}" for k in VERSIONED if a.get(k) != b.get(k))


# -- specs: compatible, and the union of their seeds -----------------------------------
def _without_seeds(values: dict[str, Any]) -> dict[str, Any]:
    # max_runs bounds a spec's size; it is no setting of the study's runs.
    out = {k: v for k, v in values.items() if k not in ("seeds", "max_runs")}
    out["conditions"] = [{k: v for k, v in c.items() if k != "seeds"}
                         for c in values["conditions"]]
    if "sweep" in out:
        out["sweep"] = {k: v for k, v in out["sweep"].items() if k != "seeds"}
    return out


def spec_differences(a: ExperimentSpec, b: ExperimentSpec) -> list[str]:
    """Settings (other than seeds) in which two specs differ; empty: the same study."""
    da, db = _without_seeds(a.to_dict()), _without_seeds(b.to_dict())
    return sorted(k for k in set(da) | set(db) if da.get(k) != db.get(k))


def _presets(spec: ExperimentSpec) -> list[str]:
    return sorted({c.preset for c in spec.all_conditions()})


def check_same_study(a: ExperimentSpec, b: ExperimentSpec, what: str) -> None:
    """Refuse (one line) two specs that are not the same study with possibly other seeds.

    Raises
    ------
    ResultsMismatch
        Naming the preset, or the settings, that differ.
    """
    if _presets(a) != _presets(b):
        raise ResultsMismatch(f"{what}: presets differ ({_presets(a)} vs {_presets(b)}); "
                              "results of different PPO presets are not one study")
    diff = spec_differences(a, b)
    if diff:
        raise ResultsMismatch(f"{what}: the specs differ in {diff} (studies {a.name!r} and "
                              f"{b.name!r}); only seeds may differ")


def union_spec(a: ExperimentSpec, b: ExperimentSpec) -> ExperimentSpec:
    """``a`` with every seed list the union of ``a``'s and ``b``'s (same study)."""
    check_same_study(a, b, "union of specs")
    da, db = a.to_dict(), b.to_dict()

    def union(x: list[int], y: list[int]) -> list[int]:
        return sorted(set(x) | set(y))

    da["seeds"] = union(da["seeds"], db["seeds"])
    if max(a.max_runs, b.max_runs) != a.max_runs:
        da["max_runs"] = b.max_runs
    for ca, cb in zip(da["conditions"], db["conditions"], strict=True):
        ca["seeds"] = union(ca["seeds"], cb["seeds"])
    if "sweep" in da:
        da["sweep"]["seeds"] = union(da["sweep"]["seeds"], db["sweep"]["seeds"])
    return spec_from_dict(da)


# -- where an experiment's results go --------------------------------------------------
def results_dir_for(exp_dir: Path | str) -> Path:
    """The results folder of an experiment folder (its link file, else ``results/``)."""
    exp_dir = Path(exp_dir)
    link = exp_dir / RESULTS_LINK
    if link.is_file():
        return Path(link.read_text().strip())
    return exp_dir / RESULTS_DIR


def is_results_folder(path: Path | str) -> bool:
    """True if ``path`` holds compact results (a spec and a ``runs/`` of run.json files)."""
    path = Path(path)
    return (path / SPEC_FILE).is_file() and (path / VERSIONS_FILE).is_file()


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
    from infantroll.analysis.pipeline import ANALYSIS_DIR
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
    episodes = pd.read_parquet(job.run_dir / ANALYSIS_DIR / RUN_EPISODES)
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


# -- reading a results folder ----------------------------------------------------------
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


def load_spec_of(results: Path | str) -> ExperimentSpec:
    """The spec of a results folder.

    Raises
    ------
    FileNotFoundError
        If ``results`` is no results folder.
    """
    results = Path(results)
    check_whole(results)
    if not is_results_folder(results):
        raise FileNotFoundError(f"{results} is not a results folder (no {SPEC_FILE} and "
                                f"{VERSIONS_FILE}); see docs/results.md")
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


def sync_results(spec: ExperimentSpec, jobs: Sequence[Job], results: Path | str,
                 done: Sequence[str]) -> dict[str, pd.DataFrame]:
    """Export every job in ``done`` that ``results`` lacks, then :func:`update_results`."""
    results = Path(results)
    for job in jobs:
        if job.job_id in done and not is_exported(job, results):
            export_run(spec, job, results)
    return update_results(results)


# -- merging ---------------------------------------------------------------------------
def merge_results(a: Path | str, b: Path | str, out: Path | str) -> Path:
    """Merge two results folders of one study into ``out`` (new, empty, ``a`` or ``b``).

    A run held by both is kept once if both copies are the same computation with the
    same results (costs may differ); otherwise the merge is refused.

    Raises
    ------
    ResultsMismatch
        One line: the specs (other than seeds), presets or versions disagree, a run
        conflicts, or ``out`` holds something else.
    """
    a, b, out = Path(a).resolve(), Path(b).resolve(), Path(out).resolve()
    spec_a, spec_b = load_spec_of(a), load_spec_of(b)
    check_same_study(spec_a, spec_b, f"cannot merge {a} and {b}")
    va, vb = held_versions(a), held_versions(b)
    if va != vb:
        raise ResultsMismatch(f"cannot merge {a} and {b}: versions differ "
                              f"({_version_difference(va, vb)})")
    if out not in (a, b) and out.exists() and any(out.iterdir()):
        raise ResultsMismatch(f"--out {out} is not empty; give a new folder (or A or B)")
    runs_a, runs_b = stored_runs(a), stored_runs(b)
    for stored in [*runs_a.values(), *runs_b.values()]:
        stored.check()  # a damaged copy is neither compared nor copied
    for run in sorted(set(runs_a) & set(runs_b)):
        if not runs_a[run].same_content(runs_b[run]):
            raise ResultsMismatch(f"cannot merge {a} and {b}: run {run} is in both with "
                                  "different results; remove one copy first")
    spec = union_spec(spec_a, spec_b)
    out.mkdir(parents=True, exist_ok=True)
    for run, stored in {**runs_b, **runs_a}.items():
        target = out / RUNS_DIR / run
        if stored.path.resolve() != target:
            _copy_run(stored.path, target)
    atomic_write_text(out / SPEC_FILE, spec.to_toml())
    _write_json(out / VERSIONS_FILE, {"versions": va})
    atomic_write_text(out / ".gitignore", "report/\n")
    update_results(out)
    return out


def _copy_run(src: Path, dst: Path) -> None:
    # Every file atomically, run.json last, as export_run writes them.
    files = sorted(p for p in src.iterdir() if p.is_file() and p.name != RUN_FILE)
    for path in [*files, src / RUN_FILE]:
        atomic_write_bytes(dst / path.name, path.read_bytes())


def folder_size(results: Path | str) -> int:
    """Bytes of every file in a results folder (a report written into it excluded)."""
    results = Path(results)
    return sum(p.stat().st_size for p in results.rglob("*")
               if p.is_file() and "report" not in p.relative_to(results).parts)

