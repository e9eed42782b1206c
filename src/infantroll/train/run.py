"""Train one PPO policy into a self-describing, resumable run folder.

Run folder layout::

    config.toml        every setting, resolved
    meta.json          versions, git commit, host, times, seed, status
    body.xml           MJCF of the trained body (provenance; the env builds from MjSpec)
    progress.csv       one row per rollout (timesteps, fps, success rate, rho, reward terms)
    tb/                TensorBoard logs
    checkpoints/       step_<timesteps>.zip every ``checkpoint_every`` timesteps
    model.zip          the final policy

Checkpoints, ``progress.csv``, ``meta.json`` and ``model.zip`` are written atomically, so a
kill -9 leaves the newest complete checkpoint to resume from.
"""

from __future__ import annotations

import io
import json
import platform
import socket
import subprocess
import time
import zipfile
from dataclasses import dataclass
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.body import build_spec
from infantroll.train.config import TrainConfig, load_config, save_config

CONFIG_FILE = "config.toml"
META_FILE = "meta.json"
MODEL_FILE = "model.zip"
PROGRESS_FILE = "progress.csv"
CHECKPOINT_DIR = "checkpoints"
KEEP_CHECKPOINTS = 3


class RunError(RuntimeError):
    """A run folder cannot be used as asked (missing, finished, corrupt)."""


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


def save_model_atomic(model: Any, path: Path) -> None:
    """``model.save`` into memory, then an atomic write of the bytes."""
    buffer = io.BytesIO()
    model.save(buffer)
    atomic_write_bytes(path, buffer.getvalue())


def run_status(run_dir: Path) -> RunStatus:
    """Whether ``run_dir`` is finished and how far it got."""
    meta = read_meta(run_dir)
    done = checkpoints(run_dir)
    return RunStatus(run_dir, bool(meta.get("status") == "finished"
                                   and (run_dir / MODEL_FILE).is_file()),
                     int(meta.get("timesteps", done[-1][0] if done else 0)))


# -- the training loop -----------------------------------------------------------------
def make_vec_env(config: TrainConfig) -> Any:
    """The vectorised training env of ``config``: ``ppo.n_envs`` Monitor-wrapped envs."""
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from infantroll.env import RollEnv

    settings = config.env.to_dict()

    def factory() -> Any:
        return Monitor(RollEnv(**settings))

    return DummyVecEnv([factory] * config.ppo.n_envs)


def make_agent(config: TrainConfig, vec_env: Any, tb_dir: Path | None = None) -> Any:
    """The SB3 PPO agent the trainer uses for ``config`` on ``vec_env``.

    This is the one place where ``config.ppo`` becomes an agent; ``tb_dir`` (optional)
    is where TensorBoard logs go.
    """
    from stable_baselines3 import PPO

    p = config.ppo
    return PPO(
        "MlpPolicy", vec_env, learning_rate=p.learning_rate, n_steps=p.n_steps,
        batch_size=p.batch_size, n_epochs=p.n_epochs, gamma=p.gamma, gae_lambda=p.gae_lambda,
        clip_range=p.clip_range, ent_coef=p.ent_coef, vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm, policy_kwargs={"net_arch": list(p.net_arch)},
        seed=config.seed, device=p.device, verbose=0,
        tensorboard_log=None if tb_dir is None else str(tb_dir))


def _load_latest(run_dir: Path, vec_env: Any) -> tuple[Any, int] | None:
    from stable_baselines3 import PPO

    found = checkpoints(run_dir)
    for _, path in reversed(found):
        if _readable(path):
            model = PPO.load(path, env=vec_env, device="cpu")
            return model, int(model.num_timesteps)
    if found:
        raise RunError(f"every checkpoint in {run_dir / CHECKPOINT_DIR} is corrupt; "
                       "delete them to restart the run from scratch")
    return None


def prepare_run(config: TrainConfig, out: Path, *, overwrite: bool = False) -> Path:
    """Create (or, with ``overwrite``, recreate) a run folder holding ``config``."""
    out = Path(out)
    if (out / CONFIG_FILE).exists():
        status = run_status(out)
        if status.finished and not overwrite:
            raise RunError(f"{out} holds a finished run; pass --overwrite to replace it or "
                           "choose another --out")
        if not overwrite:
            raise RunError(f"{out} holds an unfinished run; continue it with "
                           f"`infantroll train --resume {out}` or pass --overwrite")
        import shutil

        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)
    save_config(out / CONFIG_FILE, config)
    spec = build_spec(config.env.body_age, config.env.resolved_actuation_age,
                      **config.env.scene())
    atomic_write_text(out / "body.xml", spec.to_xml())
    _write_meta(out, {"status": "created", "seed": config.seed, "created": _now(),
                      "host": socket.gethostname(), "versions": _versions(),
                      "git_commit": _git_commit(), "timesteps": 0,
                      "total_timesteps": config.total_timesteps})
    return out


def train(config: TrainConfig, out: Path | str = "runs/default", *, overwrite: bool = False,
          progress: bool = True) -> Path:
    """Train a fresh run of ``config`` into ``out``; returns the run folder."""
    run_dir = prepare_run(config, Path(out), overwrite=overwrite)
    return _train_into(run_dir, config, progress=progress)


def resume(run_dir: Path | str, *, progress: bool = True) -> Path:
    """Continue an interrupted run from its newest readable checkpoint."""
    run_dir = Path(run_dir)
    if not (run_dir / CONFIG_FILE).is_file():
        raise RunError(f"{run_dir} is not a run folder (no {CONFIG_FILE}); start one with "
                       "`infantroll train --out DIR`")
    if run_status(run_dir).finished:
        raise RunError(f"{run_dir} is already finished ({MODEL_FILE} exists)")
    return _train_into(run_dir, load_config(run_dir / CONFIG_FILE), progress=progress)


def _train_into(run_dir: Path, config: TrainConfig, *, progress: bool) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList

    from infantroll.train.callbacks import CheckpointCallback, EpisodeMetricsCallback
    from infantroll.train.progress import ProgressLog, TrainingProgressBar

    torch.set_num_threads(config.ppo.torch_threads)
    vec_env = make_vec_env(config)
    loaded = _load_latest(run_dir, vec_env)
    model, start = loaded if loaded else (make_agent(config, vec_env, run_dir / "tb"), 0)
    if loaded:
        model.tensorboard_log = str(run_dir / "tb")
    log = ProgressLog.load(run_dir / PROGRESS_FILE, up_to=start)
    meta = read_meta(run_dir)
    meta.update(status="running", started=meta.get("started", _now()))
    meta.setdefault("resumed_at", [])
    if start:
        meta["resumed_at"].append({"timesteps": start, "time": _now()})
    _write_meta(run_dir, meta)

    def on_checkpoint(model: Any, steps: int) -> None:
        path = run_dir / CHECKPOINT_DIR / f"step_{steps:09d}.zip"
        save_model_atomic(model, path)
        for _, old in checkpoints(run_dir)[:-KEEP_CHECKPOINTS]:
            old.unlink(missing_ok=True)
        log.save()
        meta["timesteps"] = steps
        _write_meta(run_dir, meta)

    remaining = config.total_timesteps - start
    bar = TrainingProgressBar(config.total_timesteps, start, enabled=progress)
    metrics = EpisodeMetricsCallback(log, bar, n_envs=config.ppo.n_envs)
    ckpt = CheckpointCallback(config.checkpoint_every, on_checkpoint)
    wall = time.perf_counter()
    with bar:
        if remaining > 0:
            model.learn(total_timesteps=remaining, callback=CallbackList([metrics, ckpt]),
                        reset_num_timesteps=not loaded, tb_log_name="ppo",
                        progress_bar=False)
    save_model_atomic(model, run_dir / MODEL_FILE)
    log.save()
    meta.update(status="finished", finished=_now(), timesteps=int(model.num_timesteps),
                wall_s_last_session=round(time.perf_counter() - wall, 1))
    _write_meta(run_dir, meta)
    vec_env.close()
    return run_dir
