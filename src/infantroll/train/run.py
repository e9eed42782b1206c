"""Train one PPO policy into a self-describing, resumable run folder.

The run folder's files are named in :mod:`infantroll.runfolder` (its docstring shows
the layout); what the folder records about itself (meta.json, hashes, status) is
:mod:`infantroll.train.provenance`; the agent is built by :mod:`infantroll.train.agent`.

Checkpoints, ``progress.csv``, ``meta.json`` and ``model.zip`` are written atomically, so a
kill -9 leaves the newest complete checkpoint to resume from. A checkpoint's ``.zip``
is written last, after its state files and the hash that ``meta.json`` records for it:
a visible checkpoint is a complete one.

Resuming uses SB3's loader, which unpickles (runs) code stored in a checkpoint, so it first
checks the file's sha256 against the one ``meta.json`` recorded when this code saved it.
Evaluation never does: it loads weights only (:mod:`infantroll.train.policy`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.body import build_spec
from infantroll.runfolder import (
    BODY_FILE,
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LOCK_FILES,
    MODEL_FILE,
    PROGRESS_FILE,
    TB_DIR,
    TRAIN_EPISODES_FILE,
    RunError,
    RunFolder,
)
from infantroll.train.agent import agent_class, check_backend, make_agent, make_vec_env
from infantroll.train.config import TrainConfig, load_config, preset_version, save_config
from infantroll.train.lock import run_lock
from infantroll.train.provenance import (
    check_trusted,
    checkpoints,
    model_bytes,
    new_meta,
    now,
    prune_checkpoints,
    read_meta,
    readable,
    record_hash,
    run_status,
    sha256_file,
    write_meta,
)

if TYPE_CHECKING:
    from infantroll.train.callbacks import EpisodeMetricsCallback
    from infantroll.train.progress import ProgressLog

__all__ = ["finish_run", "mark_running", "prepare_run", "resume", "train", "write_checkpoint"]


def _load_latest(run_dir: Path, vec_env: Any, meta: dict[str, Any], config: TrainConfig, *,
                 trust: bool) -> tuple[Any, Path, dict[str, Any] | None] | None:
    """The newest intact checkpoint loaded onto ``vec_env``, with its resume state.

    A damaged checkpoint (truncated zip, sha256 not the recorded one, resume state
    truncated or altered) is skipped for the one before it, and noted in ``meta``'s
    ``discarded_checkpoints``; it is never unpickled. None: the run has no checkpoint.

    Raises
    ------
    RunError
        If no checkpoint is intact (the newest one's fault is named), or if one has no
        recorded hash and ``trust`` is off.
    """
    found = checkpoints(run_dir)
    faults: list[str] = []
    for _, path in reversed(found):
        fault, state = _checkpoint_fault(run_dir, path, meta, trust=trust)
        if fault is None:
            _note_discarded(meta, faults)
            return agent_class(config).load(path, env=vec_env, device="cpu"), path, state
        faults.append(fault)
    if found:
        raise RunError(f"every checkpoint in {run_dir / CHECKPOINT_DIR} is corrupt (newest: "
                       f"{faults[0]}); delete them to restart the run from scratch")
    return None


def _checkpoint_fault(run_dir: Path, path: Path, meta: dict[str, Any], *,
                      trust: bool) -> tuple[str | None, dict[str, Any] | None]:
    """(what is wrong with checkpoint ``path`` or None, its resume state or None)."""
    from infantroll.train import state as exact

    if not readable(path):
        return f"{path.name} is not an intact archive", None
    if not trust:
        recorded = meta.get("sha256", {}).get(path.relative_to(run_dir).as_posix())
        if recorded is None:
            check_trusted(run_dir, path, meta)  # raises: no hash is a trust question
        if recorded != sha256_file(path):
            return (f"{path.name} differs from the sha256 recorded in meta.json when it was "
                    "saved; pass --trust only if you trust where this folder came from"), None
    stem = path.with_suffix("")
    if not exact.has_state(stem):
        return None, None  # a checkpoint from before exact resume: continued approximately
    try:
        return None, exact.load_state(stem)
    except exact.StateError as err:
        return str(err), None


def _note_discarded(meta: dict[str, Any], faults: list[str]) -> None:
    """Record in ``meta`` the checkpoints skipped for an older one (kept for inspection)."""
    if faults:
        meta.setdefault("discarded_checkpoints", []).extend(
            {"time": now(), "why": why} for why in faults)


def _clear_run_folder(out: Path) -> None:
    """Delete a run folder's contents, keeping the lock its writer (we) holds."""
    import shutil

    for child in out.iterdir():
        if child.name in LOCK_FILES:
            continue
        if child.is_dir() and not child.is_symlink():
            shutil.rmtree(child)
        else:
            child.unlink()


def prepare_run(config: TrainConfig, out: Path, *, overwrite: bool = False) -> Path:
    """Create (or, with ``overwrite``, recreate) a run folder holding ``config``.

    Takes the folder's writer lock while it checks and writes (see :func:`train`).
    """
    out = Path(out)
    with run_lock(out):
        if (out / CONFIG_FILE).exists():
            status = run_status(out)
            if status.finished and not overwrite:
                raise RunError(f"{out} holds a finished run; pass --overwrite to replace it "
                               "or choose another --out")
            if not overwrite:
                raise RunError(f"{out} holds an unfinished run; continue it with "
                               f"`infantroll train --resume {out}` or pass --overwrite")
            _clear_run_folder(out)
        save_config(out / CONFIG_FILE, config)
        spec = build_spec(config.env.body_age, config.env.resolved_actuation_age,
                          **config.env.scene())
        atomic_write_text(out / BODY_FILE, spec.to_xml())
        write_meta(out, new_meta(config.seed, config.total_timesteps,
                                 preset_version(config.preset)))
    return out


def train(config: TrainConfig, out: Path | str = "runs/default", *, overwrite: bool = False,
          progress: bool = True) -> Path:
    """Train a fresh run of ``config`` into ``out``; returns the run folder.

    The folder's writer lock (:func:`infantroll.train.lock.run_lock`) is held from
    before the folder is created until training ends; a second writer gets
    :class:`~infantroll.train.lock.RunLocked` naming this one.
    """
    check_backend(config)
    out = Path(out)
    with run_lock(out):
        run_dir = prepare_run(config, out, overwrite=overwrite)
        return _train_into(run_dir, config, progress=progress, trust=True)


def resume(run_dir: Path | str, *, progress: bool = True, trust: bool = False,
           expect: TrainConfig | None = None) -> Path:
    """Continue an interrupted run from its newest readable checkpoint, exactly.

    Parameters
    ----------
    run_dir
        The run folder.
    progress
        Show a progress bar.
    trust
        Load a checkpoint whose sha256 is not the one recorded in ``meta.json``
        (SB3's loader unpickles it: only for folders from a trusted source).
    expect
        The configuration the caller asked for; if it differs from the saved one, the
        run is not touched and the error names every differing setting.

    A checkpoint with its state files (written since exact resume exists) continues
    bit for bit as the uninterrupted run would; an older one continues approximately
    (fresh environments), and ``meta.json``'s ``resumed_at`` entry says which.
    """
    run_dir = Path(run_dir)
    if not (run_dir / CONFIG_FILE).is_file():
        raise RunError(f"{run_dir} is not a run folder (no {CONFIG_FILE}); start one with "
                       "`infantroll train --out DIR`")
    with run_lock(run_dir):
        config = load_config(run_dir / CONFIG_FILE)
        if expect is not None and (diff := config.differences(expect)):
            listing = ", ".join(f"{k} (saved {a!r}, given {b!r})" for k, (a, b) in diff.items())
            raise RunError(f"--resume {run_dir} continues with its saved settings; these "
                           f"options differ from its {CONFIG_FILE}: {listing}. Drop them, "
                           "or start a new run with --out")
        if run_status(run_dir).finished:
            raise RunError(f"{run_dir} is already finished ({MODEL_FILE} exists)")
        return _train_into(run_dir, config, progress=progress, trust=trust)


# -- one training session, step by step ------------------------------------------------
def _train_into(run_dir: Path, config: TrainConfig, *, progress: bool, trust: bool) -> Path:
    """Train ``run_dir`` from its newest checkpoint (or from scratch) to the end.

    The env is closed however training ends, also when it raises.
    """
    import torch

    torch.set_num_threads(config.ppo.torch_threads)
    vec_env = make_vec_env(config)
    try:
        _session(run_dir, config, vec_env, progress=progress, trust=trust)
    finally:
        vec_env.close()
    return run_dir


def _session(run_dir: Path, config: TrainConfig, vec_env: Any, *, progress: bool,
             trust: bool) -> None:
    """The steps of one training session on ``vec_env``, in the order they must run."""
    from infantroll.torchutil import distribution_checks_off
    from infantroll.train.callbacks import CheckpointCallback, EpisodeMetricsCallback
    from infantroll.train.progress import TrainingProgressBar

    meta = read_meta(run_dir)
    model, checkpoint, start, state = _start_model(run_dir, config, vec_env, meta, trust=trust)
    log, episode_log = _progress_logs(run_dir, config, start)
    bar = TrainingProgressBar(config.total_timesteps, start, enabled=progress)
    metrics = EpisodeMetricsCallback(log, bar, n_envs=config.ppo.n_envs,
                                     episode_log=episode_log)
    exact_resume = _restore_counters(model, vec_env, metrics, state, log)
    callbacks = _growth_callbacks(config, vec_env, start)
    mark_running(run_dir, meta, start, checkpoint, exact_resume)
    on_checkpoint = _checkpoint_writer(run_dir, meta, vec_env, metrics, (log, episode_log))
    callbacks += [metrics, CheckpointCallback(config.checkpoint_every, on_checkpoint)]
    wall, cpu = time.perf_counter(), time.process_time()
    with distribution_checks_off(), bar:
        _learn(model, config.total_timesteps - start, callbacks, fresh=checkpoint is None)
    finish_run(run_dir, meta, model, (log, episode_log), (wall, cpu))


def _start_model(run_dir: Path, config: TrainConfig, vec_env: Any, meta: dict[str, Any], *,
                 trust: bool) -> tuple[Any, Path | None, int, dict[str, Any] | None]:
    """(agent, checkpoint it was loaded from or None, its timesteps, its resume state)."""
    from infantroll.train import lean

    loaded = _load_latest(run_dir, vec_env, meta, config, trust=trust)
    state = None
    if loaded:
        model, checkpoint, state = loaded
        model.tensorboard_log = str(run_dir / TB_DIR)
        start = int(model.num_timesteps)
    else:
        model, checkpoint, start = make_agent(config, vec_env, run_dir / TB_DIR), None, 0
    if config.ppo.lean_passes:  # SB3's numbers with less Python per call (see lean.py)
        lean.install(model.policy)
    return model, checkpoint, start, state


def _progress_logs(run_dir: Path, config: TrainConfig,
                   start: int) -> tuple[ProgressLog, ProgressLog | None]:
    """``progress.csv`` and (growth runs) ``episodes.csv``, cut back to ``start``."""
    from infantroll.train.progress import ProgressLog

    log = ProgressLog.load(run_dir / PROGRESS_FILE, up_to=start)
    if not config.growth.enabled:
        return log, None
    return log, ProgressLog.load(run_dir / TRAIN_EPISODES_FILE, up_to=start)


def _restore_counters(model: Any, vec_env: Any, metrics: EpisodeMetricsCallback,
                      state: dict[str, Any] | None, log: ProgressLog) -> bool:
    """Restore envs, RNGs and counters from a checkpoint's resume ``state``; True if exact."""
    from infantroll.train import state as exact

    if state is not None:
        # Each env's saved state carries its ages, so it is rebuilt at the age it had.
        exact.restore(model, vec_env, metrics, state)
        return True
    if log.rows:
        last = log.rows[-1]
        diverged = float(last.get("diverged_worlds", 0))  # absent (NaN) in older files
        metrics.continue_count(int(last.get("episodes", 0)),
                               0 if math.isnan(diverged) else int(diverged))
    return False


def _growth_callbacks(config: TrainConfig, vec_env: Any, start: int) -> list[Any]:
    """The growth callback of a growth run (none otherwise), applied at ``start``."""
    from infantroll.train.growth import GrowthCallback

    if not config.growth.enabled:
        return []
    # Before learn(): a fresh or inexact start resets first and so already builds the
    # age of ``start``; an exact resume switches at the envs' next episode boundary.
    growth = GrowthCallback(config.growth, config.total_timesteps)
    growth.apply(vec_env, start)
    return [growth]


def mark_running(run_dir: Path, meta: dict[str, Any], start: int, checkpoint: Path | None,
                 exact_resume: bool, extra: Mapping[str, Any] | None = None) -> None:
    """``meta.json``: status running, where a resumed session started, and ``extra``.

    ``extra``: further entries the trainer records (a cohort member: its cohort).
    """
    meta.update(status="running", started=meta.get("started", now()))
    meta.setdefault("resumed_at", [])
    if start:
        meta["resumed_at"].append({"timesteps": start, "time": now(), "exact": exact_resume,
                                   "checkpoint": checkpoint.name if checkpoint else None})
    meta.update(extra or {})
    write_meta(run_dir, meta)


def _save_logs(logs: tuple[ProgressLog, ProgressLog | None]) -> None:
    for log in logs:
        if log is not None:
            log.save()


def write_checkpoint(run_dir: Path, meta: dict[str, Any], model: Any, steps: int,
                     state: dict[str, Any], logs: tuple[ProgressLog, ProgressLog | None]
                     ) -> None:
    """Write the checkpoint of step ``steps``: resume state, logs, model and ``meta.json``.

    ``state`` is what :func:`infantroll.train.state.capture` collects. Order matters:
    state files, then the zip's hash, then the zip itself, so that a checkpoint whose zip
    is visible has everything a resume needs on disk.
    """
    from infantroll.train import state as exact

    path = RunFolder(run_dir).checkpoint(steps)
    exact.save_state(path.with_suffix(""), state)
    payload = model_bytes(model)
    _save_logs(logs)
    record_hash(run_dir, meta, path, payload)
    atomic_write_bytes(path, payload)
    prune_checkpoints(run_dir)
    meta["timesteps"] = steps
    write_meta(run_dir, meta)


def _checkpoint_writer(run_dir: Path, meta: dict[str, Any], vec_env: Any,
                       metrics: EpisodeMetricsCallback,
                       logs: tuple[ProgressLog, ProgressLog | None]
                       ) -> Callable[[Any, int], None]:
    """What :class:`~infantroll.train.callbacks.CheckpointCallback` calls at each period."""
    from infantroll.train import state as exact

    def on_checkpoint(model: Any, steps: int) -> None:
        write_checkpoint(run_dir, meta, model, steps, exact.capture(model, vec_env, metrics),
                         logs)

    return on_checkpoint


def _learn(model: Any, remaining: int, callbacks: list[Any], *, fresh: bool) -> None:
    """SB3's ``learn`` for the ``remaining`` timesteps (nothing if none remain)."""
    from stable_baselines3.common.callbacks import CallbackList

    if remaining > 0:
        model.learn(total_timesteps=remaining, callback=CallbackList(callbacks),
                    reset_num_timesteps=fresh, tb_log_name="ppo", progress_bar=False)


def finish_run(run_dir: Path, meta: dict[str, Any], model: Any,
               logs: tuple[ProgressLog, ProgressLog | None], began: tuple[float, float],
               extra: Mapping[str, Any] | None = None) -> None:
    """Write ``model.zip`` (hash first), the logs and ``meta.json`` status finished.

    ``began``: ``time.perf_counter()`` and ``time.process_time()`` at the session's start.
    ``extra``: further entries the trainer records (a cohort member: ``cpu_shared_by``).
    """
    wall, cpu = began
    payload = model_bytes(model)
    record_hash(run_dir, meta, run_dir / MODEL_FILE, payload)
    atomic_write_bytes(run_dir / MODEL_FILE, payload)
    _save_logs(logs)
    meta.update(status="finished", finished=now(), timesteps=int(model.num_timesteps),
                wall_s_last_session=round(time.perf_counter() - wall, 3),
                cpu_s_last_session=round(time.process_time() - cpu, 3))
    meta.update(extra or {})
    write_meta(run_dir, meta)
