"""What the cohort trainer needs of its worlds: the :class:`Worlds` protocol.

Two classes implement it: :class:`~infantroll.env.cohort.CohortWorlds` (CPU MuJoCo, numpy
arrays) and :class:`~infantroll.env.warp.WarpWorlds` (MuJoCo Warp, torch tensors on the
Warp device). mypy checks both against it (the functions at the end of this module, seen
only by the type checker, so importing this module imports neither MuJoCo Warp nor Warp).

Where :attr:`Worlds.device` is a ``torch.device``, the trainer takes the worlds' arrays as
torch tensors there and hands them its commands as tensors; where it is None, it works on
the CPU with numpy arrays.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

import gymnasium as gym
import torch
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

#: One step's results: observations ``(K, N, obs_dim)`` float32, rewards ``(K, N)``
#: float32, dones ``(K, N)`` bool (numpy arrays or torch tensors), ``infos[k][i]``.
StepResult = tuple[Any, Any, Any, list[list[dict[str, Any]]]]


@runtime_checkable
class Worlds(Protocol):
    """``K`` models x ``N`` rolling worlds stepped together, as the cohort trainer uses them.

    ``envs[k]`` is model ``k``'s worlds as an SB3 ``VecEnv`` (what its PPO object is built
    on, seeded through and saved with: ``seed``, ``get_state``, ``set_state``);
    ``observation_space`` and ``action_space`` are one world's (the same for every model).
    :meth:`step` auto-resets as SB3's ``VecEnv`` does: a finished world is reset at once,
    its new episode's first observation is in ``obs`` and its info holds
    ``terminal_observation``, ``episode``, ``episode_stats``, ``is_success``,
    ``diverged`` and ``TimeLimit.truncated`` (an empty dict while an episode runs).
    """

    @property
    def device(self) -> torch.device | None:
        """Where the worlds take and hand over torch tensors; None: numpy arrays."""
        ...

    @property
    def envs(self) -> Sequence[VecEnv]:
        """Model ``k``'s worlds as an SB3 ``VecEnv``."""
        ...

    @property
    def observation_space(self) -> gym.spaces.Box:
        """One world's observation space."""
        ...

    @property
    def action_space(self) -> gym.spaces.Box:
        """One world's action space (the force ranges the commands are clipped to)."""
        ...

    def reset(self) -> Any:
        """Reset every world; observations ``(K, N, obs_dim)`` float32."""
        ...

    def step(self, actions: Any) -> StepResult:
        """One control step of every world; ``actions`` ``(K, N, nu)`` (see the class)."""
        ...

    def close(self) -> None:
        """Release what the worlds hold (threads, device arrays)."""
        ...


if TYPE_CHECKING:  # mypy checks every worlds class against the protocol here
    from infantroll.env.cohort import CohortWorlds
    from infantroll.env.warp import WarpWorlds

    def _cohort_worlds_are_worlds(worlds: CohortWorlds) -> Worlds:
        return worlds

    def _warp_worlds_are_worlds(worlds: WarpWorlds) -> Worlds:
        return worlds
