"""Tiny experiment specs shared by the experiment tests (smallest budgets that work)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import tomli_w

from infantroll.experiments.jobs import Job
from infantroll.experiments.presets import quick_values
from infantroll.experiments.spec import ExperimentSpec, spec_from_dict
from infantroll.train.config import preset_version, save_config
from infantroll.train.provenance import new_meta, write_meta

#: Budgets that make a job take seconds: 2 PPO updates of 128 steps, 30-step episodes.
TINY_BUDGET: dict[str, Any] = {
    "total_timesteps": 256, "checkpoint_every": 128,
    "env": {"max_steps": 30}, "ppo": {"n_steps": 128, "n_epochs": 1},
}
TINY_EVALUATION: dict[str, Any] = {
    "episodes": 1, "embodiments": "grid", "grid_ages": [3, 9], "pattern_episodes": 2,
    "single_model_episodes": 3,
}


def shrunk_quick() -> dict[str, Any]:
    """The ``quick`` preset with one seed and the tiny budgets (4 jobs)."""
    values = quick_values()
    values.update(TINY_BUDGET, seeds=[0])
    values["evaluation"] = dict(TINY_EVALUATION)
    values["sweep"] = {**values["sweep"], "seeds": [0]}
    return values


def tiny_values(ages: tuple[float, ...] = (3, 9), **extra: Any) -> dict[str, Any]:
    """A spec like the issue's minimal one, with the tiny budgets."""
    values: dict[str, Any] = {"name": "tiny", "seeds": [0], **TINY_BUDGET,
                              "conditions": [{"body_age": a} for a in ages],
                              "evaluation": {"episodes": 1}}
    values.update(extra)
    return values


def tiny_spec(**extra: Any) -> ExperimentSpec:
    """:func:`tiny_values` as a spec."""
    return spec_from_dict(tiny_values(**extra))


def write_spec(path: Path, values: dict[str, Any]) -> Path:
    """Write ``values`` as a TOML spec file."""
    path.write_text(tomli_w.dumps(values))
    return path


def fake_run_folder(job: Job, timesteps: int = 128, status: str = "running",
                    **cohort: Any) -> None:
    """``job``'s run folder as training leaves it, without training.

    Killed at a checkpoint by default, or finished with ``status="finished"`` (and a
    ``model.zip``); ``cohort`` is the ``meta.json`` cohort record.
    """
    job.run_dir.mkdir(parents=True)
    save_config(job.run_dir / "config.toml", job.config)
    meta = new_meta(job.config.seed, job.config.total_timesteps,
                    preset_version(job.config.preset))
    meta.update(status=status, timesteps=timesteps)
    if cohort:
        meta["cohort"] = cohort
    write_meta(job.run_dir, meta)
    if status == "finished":
        (job.run_dir / "model.zip").write_bytes(b"")
