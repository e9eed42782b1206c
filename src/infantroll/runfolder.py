"""Names of every file and folder of a run folder and of an experiment folder.

This is the one place that names them; every module imports the names from here.
It imports nothing else from the package, so any layer can use it.

Run folder (``infantroll train``, then ``evaluate``, ``analyze``, ``render``)::

    config.toml            every setting, resolved
    meta.json              versions, git commit, host, times, seed, status, sha256 of saves
    body.xml               MJCF of the trained body (provenance; the env builds from MjSpec)
    progress.csv           one row per rollout (timesteps, fps, success rate, rho, rewards)
    episodes.csv           growth runs: one row per training episode (timesteps, ages)
    tb/                    TensorBoard logs
    checkpoints/           step_<timesteps>.zip with step_<timesteps>.state.npz/.json
    model.zip              the final policy
    .lock, .lock.json      the writer lock and its holder (infantroll.train.lock)
    eval/<embodiment>/     episodes.parquet, trajectories.npz, summary.json
    analysis/              episodes.parquet, summary.json, jsd.csv, weight_bearing.parquet,
                           sensitivity.csv
    render/<name>/         roll.mp4, strip.png, key_<moment>.png, render.json

Experiment folder (``infantroll experiment run``, then ``report``)::

    experiment.toml        the resolved spec
    runs/<job_id>/         a run folder as above
    jobs/<job_id>.json     job state (status, attempt, error, timings)
    tables/<name>.parquet  aggregated tables (infantroll.experiments.tables)
    status.json            the last runner's summary
    .runner.lock           the runner's lock (flock), .runner.lock.json its holder
    report/                report.md, report.html, figures/<key>.png
    results/               the compact results folder (below)
    results_dir.txt        or: the path of a results folder elsewhere

Results folder (infantroll.experiments.results; docs/results.md)::

    experiment.toml, versions.json, runs.csv, grid.csv, conditions.csv, .gitignore
    runs/<run>/            config.toml, run.json, episodes.parquet, outcomes.parquet,
                           curve.csv, actuation.parquet, sensitivity.csv
    readings/              shares.csv, reasons.csv, rolls.csv, coverage.json: the
                           readings of the movement method re-measured on run folders
                           (tools/readings.py)
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

# -- run folder ------------------------------------------------------------------------
CONFIG_FILE = "config.toml"
META_FILE = "meta.json"
BODY_FILE = "body.xml"
MODEL_FILE = "model.zip"
PROGRESS_FILE = "progress.csv"
#: One row per training episode with its ages (growth runs only).
TRAIN_EPISODES_FILE = "episodes.csv"
TB_DIR = "tb"
CHECKPOINT_DIR = "checkpoints"
#: A checkpoint is ``checkpoints/step_<timesteps, 9 digits>.zip``.
CHECKPOINT_PREFIX = "step_"
#: Its exact-resume state files: ``<checkpoint stem>.state.npz`` and ``.state.json``.
STATE_SUFFIXES: tuple[str, str] = (".state.npz", ".state.json")
LOCK_FILE = ".lock"
HOLDER_FILE = ".lock.json"
#: Files of the lock itself: never deleted while the folder is in use (``--overwrite``).
LOCK_FILES: tuple[str, ...] = (LOCK_FILE, HOLDER_FILE)
EVAL_DIR = "eval"
ANALYSIS_DIR = "analysis"
RENDER_DIR = "render"

# -- an evaluation folder (eval/<embodiment>/) and the analysis folder -----------------
EPISODES_FILE = "episodes.parquet"
TRAJECTORIES_FILE = "trajectories.npz"
SUMMARY_FILE = "summary.json"
JSD_FILE = "jsd.csv"
#: Per-episode floor-contact table, written for evaluations recorded with touch.
WEIGHT_FILE = "weight_bearing.parquet"
SENSITIVITY_FILE = "sensitivity.csv"

# -- a render folder (render/<name>/) --------------------------------------------------
VIDEO_FILE = "roll.mp4"
STRIP_FILE = "strip.png"
RENDER_META_FILE = "render.json"

# -- experiment folder -----------------------------------------------------------------
SPEC_FILE = "experiment.toml"
RUNS_DIR = "runs"
JOBS_DIR = "jobs"
TABLES_DIR = "tables"
STATUS_FILE = "status.json"
RUNNER_LOCK_FILE = ".runner.lock"
#: Host, pid and start time of the runner holding ``RUNNER_LOCK_FILE`` (for messages).
RUNNER_HOLDER_FILE = ".runner.lock.json"
REPORT_DIR = "report"
FIGURES_DIR = "figures"
#: The report, as Markdown and as HTML (in ``report/``, also in a demo folder).
REPORT_MD_FILE = "report.md"
REPORT_HTML_FILE = "report.html"

# -- results folder (RUNS_DIR, SPEC_FILE, CONFIG_FILE, EPISODES_FILE, SENSITIVITY_FILE too) --
#: Default results folder inside an experiment folder.
RESULTS_DIR = "results"
#: File in an experiment folder naming a results folder elsewhere (one absolute path).
RESULTS_LINK = "results_dir.txt"
VERSIONS_FILE = "versions.json"
RUN_FILE = "run.json"
OUTCOMES_FILE = "outcomes.parquet"
CURVE_FILE = "curve.csv"
ACTUATION_FILE = "actuation.parquet"
#: The readings of the movement method, re-measured on run folders' trajectories.
READINGS_DIR = "readings"
READING_SHARES_FILE = "shares.csv"
READING_REASONS_FILE = "reasons.csv"
READING_ROLLS_FILE = "rolls.csv"
#: The code commit, settings and runs behind the reading files.
READING_COVERAGE_FILE = "coverage.json"


class RunError(RuntimeError):
    """A run folder cannot be used as asked (missing, finished, corrupt, untrusted)."""


@dataclass(frozen=True)
class RunFolder:
    """Paths inside one run folder, e.g. ``RunFolder(path).meta``."""

    path: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))

    @property
    def config(self) -> Path:
        """``config.toml``."""
        return self.path / CONFIG_FILE

    @property
    def meta(self) -> Path:
        """``meta.json``."""
        return self.path / META_FILE

    @property
    def body(self) -> Path:
        """``body.xml``."""
        return self.path / BODY_FILE

    @property
    def model(self) -> Path:
        """``model.zip``."""
        return self.path / MODEL_FILE

    @property
    def progress(self) -> Path:
        """``progress.csv``."""
        return self.path / PROGRESS_FILE

    @property
    def train_episodes(self) -> Path:
        """``episodes.csv`` (growth runs)."""
        return self.path / TRAIN_EPISODES_FILE

    @property
    def tb(self) -> Path:
        """``tb/``."""
        return self.path / TB_DIR

    @property
    def checkpoints(self) -> Path:
        """``checkpoints/``."""
        return self.path / CHECKPOINT_DIR

    def checkpoint(self, timesteps: int) -> Path:
        """``checkpoints/step_<timesteps, 9 digits>.zip``."""
        return self.checkpoints / f"{CHECKPOINT_PREFIX}{timesteps:09d}.zip"

    @property
    def eval(self) -> Path:
        """``eval/``."""
        return self.path / EVAL_DIR

    def evaluation(self, embodiment: str) -> Path:
        """``eval/<embodiment>/``."""
        return self.eval / embodiment

    @property
    def analysis(self) -> Path:
        """``analysis/``."""
        return self.path / ANALYSIS_DIR

    @property
    def render(self) -> Path:
        """``render/``."""
        return self.path / RENDER_DIR


@dataclass(frozen=True)
class ExperimentFolder:
    """Paths inside one experiment folder, e.g. ``ExperimentFolder(path).tables``."""

    path: Path

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", Path(self.path))

    @property
    def spec(self) -> Path:
        """``experiment.toml``."""
        return self.path / SPEC_FILE

    @property
    def runs(self) -> Path:
        """``runs/``."""
        return self.path / RUNS_DIR

    def run(self, job_id: str) -> RunFolder:
        """The run folder ``runs/<job_id>/``."""
        return RunFolder(self.runs / job_id)

    @property
    def jobs(self) -> Path:
        """``jobs/``."""
        return self.path / JOBS_DIR

    def job_state(self, job_id: str) -> Path:
        """``jobs/<job_id>.json``."""
        return self.jobs / f"{job_id}.json"

    @property
    def tables(self) -> Path:
        """``tables/``."""
        return self.path / TABLES_DIR

    def table(self, name: str) -> Path:
        """``tables/<name>.parquet``."""
        return self.tables / f"{name}.parquet"

    @property
    def status(self) -> Path:
        """``status.json``."""
        return self.path / STATUS_FILE

    @property
    def lock(self) -> Path:
        """``.runner.lock``."""
        return self.path / RUNNER_LOCK_FILE

    @property
    def report(self) -> Path:
        """``report/``."""
        return self.path / REPORT_DIR
