"""Runs of one study reused by another: the check that their training settings are equal.

A study may read some of its conditions from another study's results folder instead of
training them again (the ``milestones`` ladder reads its supine-to-prone roll at 1-9
months from ``results/reproduction``). That is sound only if each reused run was trained
with exactly the settings the reusing study would give it. :func:`reuse_differences`
compares a stored run's saved ``config.toml``, read with the current code (so a setting
added since takes its default, as the older code behaved), with the configuration the
reusing spec gives that condition and seed.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from typing import Any

from infantroll.experiments.schema import ExperimentSpec
from infantroll.train.config import TrainConfig


def flat_settings(values: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested settings (a config's ``to_dict``) as ``{"ppo.learning_rate": ...}``."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if isinstance(value, Mapping):
            out.update(flat_settings(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def config_differences(saved_text: str, expected: TrainConfig) -> list[str]:
    """Every setting in which a saved ``config.toml`` differs from ``expected``.

    Empty if they are the same run settings. A saved config that the current code cannot
    read is one difference saying why.
    """
    try:
        saved = TrainConfig.from_dict(tomllib.loads(saved_text))
    except (tomllib.TOMLDecodeError, ValueError, TypeError) as err:
        return [f"the saved config does not read with this code ({err})"]
    a, b = flat_settings(saved.to_dict()), flat_settings(expected.to_dict())
    return [f"{key}: saved {a.get(key)!r}, expected {b.get(key)!r}"
            for key in sorted(set(a) | set(b)) if a.get(key) != b.get(key)]


def reuse_differences(spec: ExperimentSpec, condition: str, seed: int,
                      saved_text: str) -> list[str]:
    """How a stored run differs from ``spec``'s run of ``condition`` and ``seed`` (empty: equal)."""
    return config_differences(saved_text, spec.train_config(spec.condition(condition), seed))
