"""Built-in experiment specs: ``paper`` (the whole study) and ``quick`` (minutes).

``paper`` follows the paper and the authors' scripts (real-infant-data.md §3.10-3.12,
§5.4, §6):

* main conditions: matched ages 1, 3, 6 (18 seeds each) and 9 months (36 seeds),
  10^6 timesteps, SB3 default PPO, alpha 0.02, lr 3e-4;
* evaluation: 40 episodes on every (body, actuation) pair of {1, 3, 6, 9} months
  (Fig. 3), 100 episodes of the trained embodiment for patterns (Figs. 4, 5) and 1000
  episodes of seed 0 at 9 months (Fig. 6);
* sweep at 9 months (Fig. 7): alpha 0.01, 0.02, 0.04, 0.06, 0.08 (the authors' set) at
  lr 3e-4, and lr 5e-5, 1e-4, 2e-4, 3e-4, 1e-3 at alpha 0.02. The authors' scripts show
  5e-5, 1e-4, 2e-4 and 3e-4 (runs at 6 months) and a help string names 1e-3; which of
  them the appendix figure used is not known. 18 seeds per sweep value (one batch of the
  authors' 19 hosts); the selected values reuse the main 9-month condition.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

from infantroll.experiments.spec import ExperimentSpec, spec_from_dict
from infantroll.train.config import ppo_preset


def paper_values() -> dict[str, Any]:
    """The ``paper`` spec as a plain dict (edit a copy to make a variant)."""
    return {
        "name": "paper",
        "seeds": 18,
        "timesteps": 1_000_000,
        "checkpoint_every": 100_000,
        "preset": "paper",
        "conditions": [
            {"body_age": 1}, {"body_age": 3}, {"body_age": 6}, {"body_age": 9, "seeds": 36},
        ],
        "evaluation": {
            "episodes": 40, "embodiments": "grid", "grid_ages": [1, 3, 6, 9],
            "pattern_episodes": 100, "single_model_episodes": 1000,
            "single_model": "age9", "single_model_seed": 0,
        },
        "sweep": {
            "body_age": 9, "alpha": [0.01, 0.02, 0.04, 0.06, 0.08],
            "lr": [5e-5, 1e-4, 2e-4, 3e-4, 1e-3], "seeds": 18,
        },
    }


def quick_values() -> dict[str, Any]:
    """The ``quick`` spec as a plain dict: 2 ages x 2 seeds, a short budget, every figure."""
    return {
        "name": "quick",
        "seeds": [0, 1],
        "timesteps": 20_480,
        "checkpoint_every": 10_240,
        "preset": "fast",
        "conditions": [{"body_age": 3}, {"body_age": 9}],
        "evaluation": {
            "episodes": 10, "embodiments": "grid", "grid_ages": [1, 3, 6, 9],
            "pattern_episodes": 20, "single_model_episodes": 40,
        },
        # Each sweep's first value is the main condition's, so those runs are reused.
        "sweep": {"body_age": 9, "alpha": [0.02, 0.04],
                  "lr": [ppo_preset("fast").learning_rate, 1e-3], "seeds": [0, 1]},
    }


PRESETS: Mapping[str, Callable[[], dict[str, Any]]] = MappingProxyType({
    "paper": paper_values,
    "quick": quick_values,
})


def preset(name: str) -> ExperimentSpec:
    """A built-in spec by name.

    Raises
    ------
    ValueError
        If ``name`` is not a preset.
    """
    if name not in PRESETS:
        raise ValueError(f"preset={name!r} is not an experiment preset; allowed: "
                         f"{sorted(PRESETS)}")
    return spec_from_dict(PRESETS[name]())
