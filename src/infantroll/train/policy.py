"""Load a trained policy's weights without unpickling anything (evaluation, rendering).

``model.zip`` is an SB3 archive, and SB3's loader unpickles (runs) code stored in it.
Evaluation and rendering therefore never use it: :func:`load_policy_weights` builds the
network from ``config.toml`` and reads only the tensors of ``policy.pth``
(``torch.load(weights_only=True)``).
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import Any

from infantroll.train.agent import policy_class, policy_kwargs
from infantroll.train.config import TrainConfig


def load_policy_weights(config: TrainConfig, model_path: Path) -> Any:
    """The policy :func:`~infantroll.train.agent.make_agent` builds, with ``model_path``'s weights.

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
