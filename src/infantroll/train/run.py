"""Train one PPO policy into a self-describing, resumable run folder.

The run folder's files are named in :mod:`infantroll.runfolder` (its docstring shows
the layout).

Checkpoints, ``progress.csv``, ``meta.json`` and ``model.zip`` are written atomically, so a
kill -9 leaves the newest complete checkpoint to resume from. A checkpoint's ``.zip``
is written last, after its state files and the hash that ``meta.json`` records for it:
a visible checkpoint is a complete one.

Loading: ``model.zip`` is an SB3 archive, and SB3's loader unpickles (runs) code stored
in it. Evaluation and rendering therefore never use it: :func:`load_policy_weights`
builds the network from ``config.toml`` and reads only the tensors of ``policy.pth``
(``torch.load(weights_only=True)``). Resuming does use SB3's loader, and first checks
the file's sha256 against the one ``meta.json`` recorded when this code saved it.
"""

from __future__ import annotations

import hashlib
import io
import json
import platform
import socket
import subprocess
import time
import warnings
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.body import build_spec
from infantroll.runfolder import (
    BODY_FILE,
    CHECKPOINT_DIR,
    CONFIG_FILE,
    LOCK_FILES,
    META_FILE,
    MODEL_FILE,
    PROGRESS_FILE,
    TB_DIR,
    TRAIN_EPISODES_FILE,
)
from infantroll.train.config import PPOConfig, TrainConfig, load_config, save_config
from infantroll.train.lock import run_lock

if TYPE_CHECKING:  # SB3 loads slowly: the functions import it when they run
    from stable_baselines3 import PPO

KEEP_CHECKPOINTS = 3


class RunError(RuntimeError):
    """A run folder cannot be used as asked (missing, finished, corrupt, untrusted)."""


@dataclass(frozen=True)
class RunStatus:
    """What a run folder holds."""

    path: Path
    finished: bool
    timesteps: int


# -- provenance ------------------------------------------------------------------------
def _versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("infantroll", "mujoco", "gymnasium", "stable-baselines3", "torch", "numpy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _git_commit() -> str | None:
    try:
        result = subprocess.run(["git", "rev-parse", "HEAD"], cwd=Path(__file__).parent,
                                capture_output=True, text=True, timeout=5, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return result.stdout.strip() or None if result.returncode == 0 else None


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def read_meta(run_dir: Path) -> dict[str, Any]:
    """``meta.json`` of a run, or an empty dict if it has none yet."""
    path = run_dir / META_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def _write_meta(run_dir: Path, meta: dict[str, Any]) -> None:
    atomic_write_text(run_dir / META_FILE, json.dumps(meta, indent=2, sort_keys=True))


# -- checkpoints -----------------------------------------------------------------------
def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """(timesteps, path) of every checkpoint, oldest first."""
    folder = run_dir / CHECKPOINT_DIR
    found = []
    for path in folder.glob("step_*.zip") if folder.is_dir() else []:
        try:
            found.append((int(path.stem.removeprefix("step_")), path))
        except ValueError:
            continue
    return sorted(found)


def _readable(path: Path) -> bool:
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None and "policy.pth" in archive.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def model_bytes(model: Any) -> bytes:
    """What ``model.save`` writes, in memory."""
    buffer = io.BytesIO()
    model.save(buffer)
    return buffer.getvalue()


def save_model_atomic(model: Any, path: Path) -> None:
    """``model.save`` into memory, then an atomic write of the bytes."""
    atomic_write_bytes(path, model_bytes(model))


def sha256_file(path: Path) -> str:
    """Hex sha256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def check_trusted(run_dir: Path, path: Path, meta: dict[str, Any]) -> None:
    """Refuse ``path`` unless its sha256 is the one ``meta.json`` recorded when it was saved.

    SB3's loader unpickles the file, which can run any code put into it; a file this
    package saved into this folder has its hash in ``meta.json``.

    Raises
    ------
    RunError
        If the hash is missing or differs (the message says how to override: ``--trust``).
    """
    key = path.relative_to(run_dir).as_posix()
    recorded = meta.get("sha256", {}).get(key)
    if recorded is None:
        why = "has no hash recorded in meta.json"
    elif recorded != sha256_file(path):
        why = "differs from the sha256 recorded in meta.json when it was saved"
    else:
        return
    raise RunError(f"{path} {why}; resuming unpickles it, which can run code stored in it. "
                   "Pass --trust (trust=True) only if you trust where this folder came from")


def run_status(run_dir: Path) -> RunStatus:
    """Whether ``run_dir`` is finished and how far it got."""
    meta = read_meta(run_dir)
    done = checkpoints(run_dir)
    return RunStatus(run_dir, bool(meta.get("status") == "finished"
                                   and (run_dir / MODEL_FILE).is_file()),
                     int(meta.get("timesteps", done[-1][0] if done else 0)))


# -- the training loop -----------------------------------------------------------------
def check_backend(config: TrainConfig) -> None:
    """Raise one line if ``config`` asks for physics this (one-model) trainer lacks."""
    if config.ppo.backend == "warp":
        raise ValueError("ppo.backend='warp' needs cohort training (--cohort K); the one-model "
                         "trainer steps CPU MuJoCo only")


def make_vec_env(config: TrainConfig) -> Any:
    """The vectorised training env of ``config``: ``ppo.n_envs`` worlds in one process.

    ``ppo.vec_env="batched"`` gives a :class:`~infantroll.env.batched.BatchedRollEnv`
    unless the env settings need something it does not implement; then (and for
    ``"dummy"``) it is SB3's ``DummyVecEnv`` of ``Monitor``-wrapped ``RollEnv``, with a
    warning saying why. Both give identical observations, rewards and episode ends.
    """
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from infantroll.env import RollEnv
    from infantroll.env.batched import BatchedRollEnv, batched_support

    check_backend(config)
    if config.ppo.vec_env == "batched":
        reason = batched_support(config.env)
        if reason is None:
            return BatchedRollEnv(config.ppo.n_envs, config.env)
        warnings.warn(f"ppo.vec_env='batched': {reason}; using DummyVecEnv + Monitor "
                      "(same results, slower)", stacklevel=2)
    settings = config.env.to_dict()

    def factory() -> Any:
        return Monitor(RollEnv(**settings))

    return DummyVecEnv([factory] * config.ppo.n_envs)


def make_agent(config: TrainConfig, vec_env: Any, tb_dir: Path | None = None) -> Any:
    """The SB3 PPO agent the trainer uses for ``config`` on ``vec_env``.

    This is the one place where ``config.ppo`` becomes an agent; ``tb_dir`` (optional)
    is where TensorBoard logs go. With the default exploration settings it is SB3's
    plain ``PPO("MlpPolicy", ...)``, bit-identical to the agent of earlier versions.
    ``ppo.use_sde`` turns on SB3's gSDE. Coloured noise (``ppo.noise_beta`` /
    ``ppo.noise_schedule``) or ``ppo.intrinsic = "rnd"`` give an
    :class:`~infantroll.train.exploration.ExplorationPPO` (a ``PPO`` subclass) whose
    ``predict(obs, deterministic=False)`` draws from the same per-env noise process as
    rollout collection.
    """
    from stable_baselines3 import PPO

    p = config.ppo
    kwargs: dict[str, Any] = dict(
        learning_rate=_learning_rate(p), n_steps=p.n_steps,
        batch_size=p.batch_size, n_epochs=p.n_epochs, gamma=p.gamma, gae_lambda=p.gae_lambda,
        clip_range=p.clip_range, ent_coef=p.ent_coef, vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm, target_kl=p.target_kl or None,
        policy_kwargs=policy_kwargs(config),
        seed=config.seed, device=p.device, verbose=0,
        tensorboard_log=None if tb_dir is None else str(tb_dir))
    if p.use_sde:
        kwargs.update(use_sde=True, sde_sample_freq=p.sde_sample_freq)
    if agent_class(config) is PPO:
        return PPO(POLICY, vec_env, **kwargs)

    from infantroll.train.exploration import ExplorationPPO
    from infantroll.train.noise import NoiseSchedule

    schedule = None
    if p.coloured_noise:
        start, end = p.noise_beta_range
        # The exponent is set at each rollout start, so the schedule ends at the last
        # rollout's start: that rollout runs at the end value.
        schedule = NoiseSchedule(start, end,
                                 max(config.total_timesteps - p.rollout_size, 1))
    rnd_seed = config.seed if p.intrinsic == "rnd" else None
    return ExplorationPPO(policy_class(config), vec_env, noise_schedule=schedule,
                          intrinsic_coef=p.intrinsic_coef, rnd_seed=rnd_seed, **kwargs)


def agent_class(config: TrainConfig) -> type[PPO]:
    """The SB3 algorithm class :func:`make_agent` builds for ``config`` (for ``load``)."""
    from stable_baselines3 import PPO

    if config.ppo.coloured_noise or config.ppo.intrinsic != "none":
        from infantroll.train.exploration import ExplorationPPO

        return ExplorationPPO
    return PPO


#: The SB3 policy of :func:`make_agent` (its class is ``PPO.policy_aliases[POLICY]``).
POLICY = "MlpPolicy"


def policy_class(config: TrainConfig) -> type:
    """The policy class of :func:`make_agent`'s agent.

    SB3's MLP actor-critic, or its coloured-noise subclass; both have the same weights
    and the same deterministic actions.
    """
    from stable_baselines3 import PPO

    if config.ppo.coloured_noise:
        from infantroll.train.exploration import ColoredNoisePolicy

        return ColoredNoisePolicy
    return PPO.policy_aliases[POLICY]


def _learning_rate(p: PPOConfig) -> Any:
    """SB3's ``learning_rate`` argument: the number itself, or a schedule of progress."""
    if p.lr_schedule == "linear":
        from stable_baselines3.common.utils import LinearSchedule

        return LinearSchedule(p.learning_rate, 0.0, 1.0)  # progress_remaining 1 -> 0
    return p.learning_rate


def policy_kwargs(config: TrainConfig) -> dict[str, Any]:
    """``policy_kwargs`` of :func:`make_agent`'s policy (built from ``config`` alone)."""
    out: dict[str, Any] = {"net_arch": list(config.ppo.net_arch)}
    if config.ppo.fused_adam:
        # Any optimizer_kwargs replace SB3's own Adam setting (eps=1e-5), so it is restated.
        out["optimizer_kwargs"] = {"eps": 1e-5, "fused": True}
    if config.ppo.log_std_init:
        out["log_std_init"] = config.ppo.log_std_init
    if config.ppo.coloured_noise:
        out.update(noise_beta=config.ppo.noise_beta_range[0],
                   noise_length=config.env.max_steps, noise_seed=config.seed,
                   n_envs=config.ppo.n_envs)
    return out


def load_policy_weights(config: TrainConfig, model_path: Path) -> Any:
    """The policy :func:`make_agent` builds for ``config``, with ``model_path``'s weights.

    Nothing is unpickled: the network comes from ``config`` (the observation and action
    spaces from its task), and only the tensors of ``policy.pth`` inside the SB3 archive
    are read, with ``torch.load(weights_only=True)``. Its deterministic actions equal
    those of ``PPO.load(model_path)`` bit for bit.

    Raises
    ------
    FileNotFoundError
        No such file.
    ValueError
        Not an SB3 archive with ``policy.pth``, or weights of another network.
    """
    import pickle

    import torch

    from infantroll.env import RollEnv

    model_path = Path(model_path)
    if not model_path.is_file():
        raise FileNotFoundError(f"{model_path} not found: train the run to the end first "
                                "(`infantroll train --resume RUN_DIR`)")
    try:
        with zipfile.ZipFile(model_path) as archive:
            blob = archive.read("policy.pth")
        weights = torch.load(io.BytesIO(blob), map_location="cpu", weights_only=True)
    except (zipfile.BadZipFile, KeyError, OSError, RuntimeError, EOFError,
            pickle.UnpicklingError) as exc:
        raise ValueError(f"{model_path} is not a readable PPO model: {exc}") from None
    env = RollEnv(**config.env.to_dict())
    try:
        spaces = env.observation_space, env.action_space
    finally:
        env.close()
    # The learning rate only feeds the optimizer, which evaluation never steps.
    # As PPO builds it (gSDE changes the shape of log_std).
    policy = policy_class(config)(*spaces, lambda _: config.ppo.learning_rate,
                                  use_sde=config.ppo.use_sde, **policy_kwargs(config))
    try:
        policy.load_state_dict(weights)
    except (RuntimeError, TypeError, AttributeError) as exc:
        raise ValueError(f"{model_path} does not hold the network config.toml describes "
                         f"(net_arch {list(config.ppo.net_arch)}): {exc}") from None
    policy.set_training_mode(False)
    return policy


def _load_latest(run_dir: Path, vec_env: Any, meta: dict[str, Any], config: TrainConfig, *,
                 trust: bool) -> tuple[Any, Path] | None:
    found = checkpoints(run_dir)
    for _, path in reversed(found):
        if _readable(path):
            if not trust:
                check_trusted(run_dir, path, meta)
            return agent_class(config).load(path, env=vec_env, device="cpu"), path
    if found:
        raise RunError(f"every checkpoint in {run_dir / CHECKPOINT_DIR} is corrupt; "
                       "delete them to restart the run from scratch")
    return None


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
        _write_meta(out, {"status": "created", "seed": config.seed, "created": _now(),
                          "host": socket.gethostname(), "versions": _versions(),
                          "git_commit": _git_commit(), "timesteps": 0,
                          "total_timesteps": config.total_timesteps, "sha256": {}})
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


def _record_hash(run_dir: Path, meta: dict[str, Any], path: Path, payload: bytes) -> None:
    hashes = meta.setdefault("sha256", {})
    present = {p.relative_to(run_dir).as_posix() for _, p in checkpoints(run_dir)}
    for key in [k for k in hashes if k.startswith(f"{CHECKPOINT_DIR}/") and k not in present]:
        del hashes[key]  # pruned checkpoints
    hashes[path.relative_to(run_dir).as_posix()] = hashlib.sha256(payload).hexdigest()
    _write_meta(run_dir, meta)


def _prune_checkpoints(run_dir: Path) -> None:
    from infantroll.train.state import state_paths

    for _, old in checkpoints(run_dir)[:-KEEP_CHECKPOINTS]:
        old.unlink(missing_ok=True)  # the zip first: it is what makes a checkpoint visible
        for extra in state_paths(old.with_suffix("")):
            extra.unlink(missing_ok=True)


def _train_into(run_dir: Path, config: TrainConfig, *, progress: bool, trust: bool) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList

    from infantroll.train import lean
    from infantroll.train import state as exact
    from infantroll.train.callbacks import CheckpointCallback, EpisodeMetricsCallback
    from infantroll.train.growth import GrowthCallback
    from infantroll.train.progress import ProgressLog, TrainingProgressBar

    torch.set_num_threads(config.ppo.torch_threads)
    vec_env = make_vec_env(config)
    meta = read_meta(run_dir)
    loaded = _load_latest(run_dir, vec_env, meta, config, trust=trust)
    if loaded:
        model, checkpoint = loaded
        model.tensorboard_log = str(run_dir / TB_DIR)
        start = int(model.num_timesteps)
    else:
        model, checkpoint, start = make_agent(config, vec_env, run_dir / TB_DIR), None, 0
    if config.ppo.lean_passes:  # SB3's numbers with less Python per call (see lean.py)
        lean.install(model.policy)
    log = ProgressLog.load(run_dir / PROGRESS_FILE, up_to=start)
    growing = config.growth.enabled
    episode_log = ProgressLog.load(run_dir / TRAIN_EPISODES_FILE, up_to=start) if growing else None
    remaining = config.total_timesteps - start
    bar = TrainingProgressBar(config.total_timesteps, start, enabled=progress)
    metrics = EpisodeMetricsCallback(log, bar, n_envs=config.ppo.n_envs,
                                     episode_log=episode_log)
    stem = None if checkpoint is None else checkpoint.with_suffix("")
    exact_resume = stem is not None and exact.has_state(stem)
    if stem is not None and exact_resume:
        # Each env's saved state carries its ages, so it is rebuilt at the age it had.
        exact.restore(model, vec_env, metrics, exact.load_state(stem))
    elif log.rows:
        metrics.continue_count(int(log.rows[-1].get("episodes", 0)))
    callbacks: list[Any] = []
    if growing:
        # Before learn(): a fresh or inexact start resets first and so already builds the
        # age of ``start``; an exact resume switches at the envs' next episode boundary.
        growth = GrowthCallback(config.growth, config.total_timesteps)
        growth.apply(vec_env, start)
        callbacks.append(growth)
    meta.update(status="running", started=meta.get("started", _now()))
    meta.setdefault("resumed_at", [])
    if start:
        meta["resumed_at"].append({"timesteps": start, "time": _now(), "exact": exact_resume,
                                   "checkpoint": checkpoint.name if checkpoint else None})
    _write_meta(run_dir, meta)

    def on_checkpoint(model: Any, steps: int) -> None:
        # Order matters: state files, then the zip's hash, then the zip itself, so that
        # a checkpoint whose zip is visible has everything a resume needs on disk.
        path = run_dir / CHECKPOINT_DIR / f"step_{steps:09d}.zip"
        exact.save_state(path.with_suffix(""), exact.capture(model, vec_env, metrics))
        payload = model_bytes(model)
        log.save()
        if episode_log is not None:
            episode_log.save()
        _record_hash(run_dir, meta, path, payload)
        atomic_write_bytes(path, payload)
        _prune_checkpoints(run_dir)
        meta["timesteps"] = steps
        _write_meta(run_dir, meta)

    ckpt = CheckpointCallback(config.checkpoint_every, on_checkpoint)
    wall, cpu = time.perf_counter(), time.process_time()
    # torch.distributions' argument checks only raise on bad input; without them the
    # policy's forward passes cost ~10 % less and give the same numbers.
    validate = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    try:
        with bar:
            if remaining > 0:
                model.learn(total_timesteps=remaining,
                            callback=CallbackList([*callbacks, metrics, ckpt]),
                            reset_num_timesteps=not loaded, tb_log_name="ppo",
                            progress_bar=False)
    finally:
        torch.distributions.Distribution.set_default_validate_args(validate)
    payload = model_bytes(model)
    _record_hash(run_dir, meta, run_dir / MODEL_FILE, payload)
    atomic_write_bytes(run_dir / MODEL_FILE, payload)
    log.save()
    if episode_log is not None:
        episode_log.save()
    meta.update(status="finished", finished=_now(), timesteps=int(model.num_timesteps),
                wall_s_last_session=round(time.perf_counter() - wall, 3),
                cpu_s_last_session=round(time.process_time() - cpu, 3))
    _write_meta(run_dir, meta)
    vec_env.close()
    return run_dir
