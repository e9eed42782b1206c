"""Evaluate a trained run: deterministic (or sampled) actions, fixed seeds, any embodiment.

As in the paper, a model counts as *successful* if it rolls in at least 75 % of its
evaluation episodes (30 of 40). The roll duration is the time from the first
observation to side-lying (rho >= 0.5), over successful episodes, to compare with
Siegel et al. (2024). A milestone task (``env.task``, docs/tasks.md) is evaluated the
same way: ``success`` is its own rule, ``rho`` its progress, ``t_success`` the time to its
success and ``t_side_lying`` NaN.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.env import RollConfig, RollEnv
from infantroll.rollouts.episode import (
    ACTION_MODES,
    FIRST_EVAL_SEED,
    EpisodeTrace,
    load_policy,
    run_episode,
)
from infantroll.rollouts.records import (
    ACTIONS_COLUMN,
    EvaluationRecord,
    embodiment_name,
    save_evaluation,
)
from infantroll.runfolder import CONFIG_FILE, EVAL_DIR
from infantroll.train.config import load_config

#: Share of rolled episodes for a model to count as successful (paper: 30 of 40).
MODEL_SUCCESS_SHARE = 0.75


def _stack(traces: list[EpisodeTrace], actions: str, task: str = "roll") -> EvaluationRecord:
    n, t = len(traces), max(tr.length for tr in traces) + 1
    nu, nsite = traces[0].ctrl.shape[1], traces[0].sites.shape[1]
    rho = np.full((n, t), np.nan)
    ctrl = np.full((n, t, nu), np.nan, dtype=np.float32)
    sites = np.full((n, t, nsite, 3), np.nan, dtype=np.float32)
    for i, tr in enumerate(traces):
        k = tr.length + 1
        rho[i, :k], ctrl[i, :k], sites[i, :k] = tr.rho, tr.ctrl, tr.sites
    table = pd.DataFrame({
        "episode": np.arange(n),
        "seed": [tr.seed for tr in traces],
        "success": [tr.success for tr in traces],
        "length": [tr.length for tr in traces],
        "t_side_lying": [tr.first_time(0.5) if task == "roll" else math.nan
                         for tr in traces],
        "t_success": [success_time(tr, task) for tr in traces],
        "rho_max": [float(np.max(tr.rho)) for tr in traces],
        "return": [tr.episode_return for tr in traces],
        ACTIONS_COLUMN: actions,
    })
    touch = None
    if traces[0].touch is not None:
        touch = np.full((n, t, traces[0].touch.shape[1]), np.nan, dtype=np.float32)
        for i, tr in enumerate(traces):
            touch[i, : tr.length + 1] = tr.touch
    return EvaluationRecord(table, rho, ctrl, sites, np.stack([tr.lateral_axis for tr in traces]),
                            np.array([tr.length for tr in traces]), traces[0].dt, touch)


def success_time(trace: EpisodeTrace, task: str) -> float:
    """Seconds to success (NaN if none): the roll's first rho >= 0.95; a milestone's end.

    A milestone task succeeds on the step its hold completes, which ends the episode, so
    its success time is the episode's length (side-lying has no meaning there: NaN).
    """
    if not trace.success:
        return math.nan
    return trace.first_time(0.95) if task == "roll" else trace.length * trace.dt


def _stats(values: pd.Series) -> dict[str, float | None]:
    values = values.dropna()
    if values.empty:
        return {"median": None, "mean": None, "sd": None, "n": 0}
    return {"median": float(values.median()), "mean": float(values.mean()),
            "sd": float(values.std(ddof=1)) if len(values) > 1 else 0.0, "n": int(len(values))}


def summarize(episodes: pd.DataFrame) -> dict[str, Any]:
    """Success fraction, model success (>= 75 %) and durations of successful episodes."""
    n = len(episodes)
    rolled = episodes[episodes["success"]]
    share = len(rolled) / n if n else 0.0
    return {
        "episodes": n,
        "successes": int(len(rolled)),
        "success_fraction": share,
        "model_successful": bool(n and len(rolled) >= math.ceil(MODEL_SUCCESS_SHARE * n)),
        "model_success_rule": f">= {MODEL_SUCCESS_SHARE:.0%} of episodes rolled",
        "side_lying_s": _stats(rolled["t_side_lying"]),
        "success_s": _stats(rolled["t_success"]),
        "rho_max_mean": float(episodes["rho_max"].mean()) if n else None,
    }


def trained_task(run_dir: Path) -> RollConfig:
    """The task ``run_dir`` was trained on (its ``config.toml``)."""
    if not (run_dir / CONFIG_FILE).is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder (no {CONFIG_FILE}); "
                                "train one with `infantroll train --out DIR`")
    return load_config(run_dir / CONFIG_FILE).env


def on_embodiment(task: RollConfig, body_age: float | None = None,
                  actuation_age: float | None = None) -> RollConfig:
    """``task`` with another body and/or actuation age.

    Ages left as None keep the task's, so ``body_age`` alone changes only the body size
    and keeps the trained strength.
    """
    return replace(
        task,
        body_age=task.body_age if body_age is None else body_age,
        actuation_age=(task.resolved_actuation_age if actuation_age is None
                       else actuation_age),
    )


def embodiment_config(run_dir: Path, body_age: float | None = None,
                      actuation_age: float | None = None) -> RollConfig:
    """The trained task of ``run_dir`` on another embodiment (see :func:`on_embodiment`)."""
    return on_embodiment(trained_task(run_dir), body_age, actuation_age)


def evaluate(run_dir: Path | str, episodes: int = 40, *, body_age: float | None = None,
             actuation_age: float | None = None, first_seed: int = FIRST_EVAL_SEED,
             model_path: Path | None = None, actions: str = "deterministic") -> Path:
    """Evaluate ``run_dir``'s final policy; returns ``run_dir/eval/<embodiment>/``.

    Ages as in :func:`on_embodiment`. ``actions="sampled"`` draws every action from the
    policy's Gaussian (as the authors' pattern collector did), reseeded per episode so
    that a seed always gives the same episode, and writes ``<embodiment>_sampled/``;
    the mode is recorded as ``"actions"`` in ``summary.json`` and in every row of
    ``episodes.parquet``.
    """
    run_dir = Path(run_dir)
    if int(episodes) != episodes or episodes < 1:
        raise ValueError(f"episodes={episodes!r}; expected an integer >= 1")
    if actions not in ACTION_MODES:
        raise ValueError(f"actions={actions!r} is not allowed; expected one of "
                         f"{list(ACTION_MODES)}")
    trained = trained_task(run_dir)
    env_config = on_embodiment(trained, body_age, actuation_age)
    policy = load_policy(run_dir, model_path, actions)
    env = RollEnv(**env_config.to_dict())
    try:
        traces = [run_episode(env, policy, first_seed + i) for i in range(episodes)]
    finally:
        env.close()
    record = _stack(traces, actions, env_config.task)
    summary = summarize(record.episodes)
    if env_config.task != "roll":  # the roll's summaries stay as they were
        summary["task"] = env_config.task
        summary["model_success_rule"] = (f">= {MODEL_SUCCESS_SHARE:.0%} of episodes "
                                         f"succeeded ({env_config.task}, docs/tasks.md)")
    summary.update(body_age=env_config.body_age, actuation_age=env_config.resolved_actuation_age,
                   trained_body_age=trained.body_age,
                   trained_actuation_age=trained.resolved_actuation_age,
                   first_seed=first_seed, deterministic=actions == "deterministic",
                   actions=actions)
    out = run_dir / EVAL_DIR / embodiment_name(env_config.body_age,
                                               env_config.resolved_actuation_age, actions)
    save_evaluation(out, record, summary)
    return out
