"""Training: SB3 PPO over the rolling task into self-describing, resumable run folders.

``train``, ``resume`` and ``prepare_run`` (:mod:`infantroll.train.run`, the training loop)
are imported on first use, so that loading a policy for evaluation
(:mod:`infantroll.train.policy`) does not import the training loop.
"""

from importlib import import_module
from typing import Any

from infantroll.runfolder import RunError
from infantroll.train.agent import agent_class, make_agent, make_vec_env
from infantroll.train.config import (
                                     PPO_PRESETS,
                                     GrowthConfig,
                                     PPOConfig,
                                     TrainConfig,
                                     load_config,
                                     make_config,
                                     ppo_preset,
                                     save_config,
)
from infantroll.train.provenance import run_status

_FROM_RUN: tuple[str, ...] = ("prepare_run", "resume", "train")

__all__ = ["PPO_PRESETS", "GrowthConfig", "PPOConfig", "RunError", "TrainConfig",
           "agent_class", "load_config",
           "make_agent", "make_config", "make_vec_env", "ppo_preset", "prepare_run", "resume",
           "run_status", "save_config", "train"]


def __getattr__(name: str) -> Any:
    """``train``, ``resume`` and ``prepare_run`` from :mod:`infantroll.train.run`, lazily."""
    if name in _FROM_RUN:
        value = getattr(import_module("infantroll.train.run"), name)
        globals()[name] = value  # cached: later lookups (and pdoc, which reads __dict__) see it
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
