"""The rolling worlds of a whole cohort of models, stepped together.

:class:`CohortWorlds` holds ``K`` models' worlds, ``N`` per model (``K x N`` in all), one
:class:`~infantroll.env.config.RollConfig` per model, so models of different body ages
share one call. Each model's worlds are a
:class:`~infantroll.env.batched.BatchedRollEnv`, which computes rewards, terminations,
resets and observations for all its worlds at once with the shared functions of
:mod:`infantroll.env.task`; the physics of all ``K x N`` worlds advances in one call that
spreads the worlds over a pool of threads, each running MuJoCo's ``mj_step`` (which
releases the GIL) on its share. So model ``k`` sees exactly the observations, rewards and
episode ends of ``BatchedRollEnv(N, configs[k])`` seeded alike, bit for bit, whatever
``K`` and the thread count.

Why not ``mujoco.rollout``: it advances many worlds in MuJoCo's native thread pool, but
it hands back only the ``mjSTATE_FULLPHYSICS`` state and the sensors of each step, not
``qacc_warmstart`` (the constraint solver's starting point), nor ``xmat`` (the belly
axes the reward reads). A control step that starts without the previous step's warm
start converges to a slightly different solution (measured: qpos differs by 3e-8 after
one step, 1e-6 after 300), so a cohort stepped through it would no longer be its
preset's learner bit for bit. The thread pool here keeps every ``MjData`` (warm start
included) and costs the same native ``mj_step`` calls.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import gymnasium as gym
import mujoco
import numpy as np

from infantroll.env.batched import (
    BatchedRollEnv,
    WorldArrays,
    batched_support,
    task_step,
    write_commands,
)
from infantroll.env.config import RollConfig
from infantroll.env.task import simulate
from infantroll.machine import usable_cores

if TYPE_CHECKING:
    import torch


class _Share(NamedTuple):
    """One thread's part of one model's worlds (see ``CohortWorlds._partition``)."""

    model: mujoco.MjModel
    worlds: list[mujoco.MjData]
    #: Physics steps per control step, and whether each evaluates the sensors.
    skip: int
    every_substep: bool


@dataclass(frozen=True)
class _Shared:
    """The task state of every model's worlds as one batch (see ``_share_arrays``)."""

    #: (K, N, ...) arrays whose row k model k's env keeps (``BatchedRollEnv.share``).
    arrays: WorldArrays
    #: The force ranges (K, 1, nu), the control step per world (K * N,).
    low: np.ndarray
    high: np.ndarray
    step_dt: np.ndarray


def cohort_env_support(configs: Sequence[RollConfig]) -> str | None:
    """None if :class:`CohortWorlds` implements every config, else why not (one line)."""
    for k, config in enumerate(configs):
        reason = batched_support(config)
        if reason:
            return f"model {k}: {reason}"
    return None


class CohortWorlds:
    """``K`` models x ``N`` rolling worlds, stepped in one call.

    Interface (:class:`infantroll.env.worlds.Worlds` is what the cohort trainer uses of
    it; :class:`~infantroll.env.warp.WarpWorlds` offers the same, its arrays torch
    tensors, and callers use ``torch.as_tensor`` / ``np.asarray`` on what they get):

    ``CohortWorlds(configs, n_envs, *, threads=None)``
        ``configs``: one :class:`RollConfig` per model (``K = len(configs)``; body ages
        may differ, observation and action sizes may not); ``n_envs``: worlds per model
        (``N``); ``threads``: physics threads (default: the usable cores).
    ``num_models``, ``num_envs``, ``observation_space``, ``action_space``, ``device``
        ``K``, ``N``, one world's spaces (the same for every model), and None (numpy
        arrays, no torch device).
    ``seed(seeds)``
        One seed (or None) per model: model ``k``'s world ``i`` is reset with
        ``seeds[k] + i`` at the next :meth:`reset`, as SB3 seeds a ``VecEnv``.
    ``reset() -> obs``
        Reset every world; ``obs`` is ``(K, N, obs_dim)`` float32.
    ``step(actions) -> (obs, rewards, dones, infos)``
        ``actions`` ``(K, N, nu)``; ``obs`` ``(K, N, obs_dim)`` float32, ``rewards``
        ``(K, N)`` float32, ``dones`` ``(K, N)`` bool, ``infos[k][i]`` a dict. SB3
        ``VecEnv`` auto-reset: a finished world is reset at once and ``obs`` holds its
        new episode's first observation; its info holds ``terminal_observation``,
        ``episode`` (``r``, ``l``, ``t``), ``episode_stats``, ``is_success``,
        ``diverged``, ``TimeLimit.truncated``, ``body_age`` and ``actuation_age``
        (empty dict while an episode runs).
    ``get_state() -> dict`` / ``set_state(state)``
        Everything an exact continuation needs (numpy arrays, numbers, strings):
        ``{"n_models": K, "envs": [BatchedRollEnv.get_state() of each model]}``.
    ``envs``
        The ``K`` :class:`BatchedRollEnv` (SB3 ``VecEnv``); model ``k``'s one is what
        its SB3 ``PPO`` object is built on.
    ``close()``
        Stop the thread pool.
    """

    def __init__(self, configs: Sequence[RollConfig], n_envs: int, *,
                 threads: int | None = None) -> None:
        configs = list(configs)
        if not configs:
            raise ValueError("configs is empty; expected one RollConfig per model")
        reason = cohort_env_support(configs)
        if reason:
            raise ValueError(reason)
        self.envs = [BatchedRollEnv(n_envs, c) for c in configs]
        first = self.envs[0]
        for k, env in enumerate(self.envs[1:], 1):
            if env.observation_space.shape != first.observation_space.shape \
                    or env.action_space.shape != first.action_space.shape:
                raise ValueError(f"model {k} has observations {env.observation_space.shape}"
                                 f" and actions {env.action_space.shape}; model 0 has "
                                 f"{first.observation_space.shape} and "
                                 f"{first.action_space.shape}")
        self.num_models = len(self.envs)
        self.num_envs = int(n_envs)
        #: No torch device: these worlds take and hand over numpy arrays.
        self.device: torch.device | None = None
        self.observation_space: gym.spaces.Box = first.observation_space  # type: ignore[assignment]
        self.action_space: gym.spaces.Box = first.action_space  # type: ignore[assignment]
        threads = usable_cores() if threads is None else int(threads)
        if threads < 1:
            raise ValueError(f"threads={threads!r} is not allowed; expected an integer >= 1")
        self.threads = min(threads, self.num_models * self.num_envs)
        self._plan = self._partition()
        # The calling thread steps the first share itself.
        self._pool = ThreadPoolExecutor(self.threads - 1) if self.threads > 1 else None
        self._shared = self._share_arrays(configs)

    def _partition(self) -> list[list[_Share]]:
        """Each thread's share: (its own copy of a model, that model's worlds, skip, sensors).

        ``simulate`` switches the sensors off and on in the model it steps, so every
        thread needs its own copy of each model it touches (thread 0 uses the original).
        """
        worlds = [(k, i) for k in range(self.num_models) for i in range(self.num_envs)]
        bounds = np.linspace(0, len(worlds), self.threads + 1).round().astype(int)
        plan = []
        for t in range(self.threads):
            share: dict[int, list[mujoco.MjData]] = {}
            for k, i in worlds[bounds[t]: bounds[t + 1]]:
                share.setdefault(k, []).append(self.envs[k].worlds[i])
            plan.append([_Share(self.envs[k].model if t == 0 else copy.copy(self.envs[k].model),
                                data, self.envs[k].frame_skip, self.envs[k].every_substep)
                         for k, data in share.items()])
        return plan

    @staticmethod
    def _advance(shares: list[_Share]) -> None:
        for share in shares:
            simulate(share.model, share.worlds, share.skip, share.every_substep)

    def _physics(self) -> None:
        if self._pool is None:
            self._advance(self._plan[0])
            return
        others = [self._pool.submit(self._advance, shares) for shares in self._plan[1:]]
        self._advance(self._plan[0])
        for future in others:
            future.result()

    def _share_arrays(self, configs: list[RollConfig]) -> _Shared | None:
        """Every env's per-world arrays as rows of one (K, N) batch, or None.

        When the models differ only in their ages, one :func:`task_step` computes the
        rewards, flags and episode sums of all ``K x N`` worlds with the same numpy
        operations each env would run on its ``N`` (so bit for bit the same numbers); the
        envs keep their rows (:meth:`BatchedRollEnv.share`), so their resets,
        ``get_state`` and ``set_state`` keep working on them. Otherwise each env steps
        its own worlds.
        """
        neutral = [c.to_dict() | {"body_age": 0.0, "actuation_age": None} for c in configs]
        if any(n != neutral[0] for n in neutral):
            return None
        arrays = WorldArrays.stack([env.arrays for env in self.envs])
        for k, env in enumerate(self.envs):
            env.share(arrays.row(k))
        return _Shared(arrays=arrays,
                       low=np.stack([env.command_low for env in self.envs])[:, None, :],
                       high=np.stack([env.command_high for env in self.envs])[:, None, :],
                       step_dt=np.repeat([env.step_dt for env in self.envs], self.num_envs))

    def _step_shared(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                         list[list[dict[str, Any]]]]:
        # BatchedRollEnv.begin_step / end_step of every env at once (see _share_arrays).
        sh, n = self._shared, self.num_envs
        assert sh is not None
        worlds = [data for env in self.envs for data in env.worlds]
        start_time = write_commands(actions, sh.low, sh.high, sh.arrays.ctrl, worlds)
        self._physics()
        env0 = self.envs[0]
        out, reward, diverged = task_step(env0.config, env0.sign, sh.arrays.flat(),
                                          [w for env in self.envs for w in env.handles],
                                          start_time, sh.step_dt)
        dones = np.logical_or(out.terminated, out.truncated)
        infos: list[list[dict[str, Any]]] = [[{} for _ in range(n)] for _ in self.envs]
        for world in np.flatnonzero(dones):
            k, i = divmod(int(world), n)
            infos[k][i] = self.envs[k].finish_episode(i, bool(out.success[world]),
                                                      bool(out.truncated[world]),
                                                      bool(diverged[world]))
        shape = (self.num_models, n)
        return (sh.arrays.obs.copy(), reward.astype(np.float32).reshape(shape),
                dones.reshape(shape), infos)

    # -- interface -----------------------------------------------------------------------
    def seed(self, seeds: Sequence[int | None]) -> None:
        """Model ``k``'s world ``i`` resets with ``seeds[k] + i`` at the next :meth:`reset`."""
        if len(seeds) != self.num_models:
            raise ValueError(f"{len(seeds)} seeds for {self.num_models} models")
        for env, seed in zip(self.envs, seeds, strict=True):
            env.seed(seed)

    def reset(self) -> np.ndarray:
        """Reset every world; observations ``(K, N, obs_dim)`` float32."""
        return np.stack([env.reset() for env in self.envs])

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                          list[list[dict[str, Any]]]]:
        """One control step of every world (see the class docstring)."""
        actions = np.asarray(actions, dtype=np.float32)
        expected = (self.num_models, self.num_envs, *self.action_space.shape)
        if actions.shape != expected:
            raise ValueError(f"actions have shape {actions.shape}; expected {expected}")
        if self._shared is not None:
            return self._step_shared(actions)
        starts = []
        for env, act in zip(self.envs, actions, strict=True):
            env.step_async(act)
            starts.append(env.begin_step())
        self._physics()
        results = [env.end_step(start) for env, start in zip(self.envs, starts, strict=True)]
        obs = np.stack([r[0] for r in results])
        rewards = np.stack([r[1] for r in results])
        dones = np.stack([r[2] for r in results])
        return obs, rewards, dones, [r[3] for r in results]

    def get_state(self) -> dict[str, Any]:
        """Every model's worlds' state (see :meth:`BatchedRollEnv.get_state`)."""
        return {"n_models": self.num_models, "envs": [env.get_state() for env in self.envs]}

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`get_state`."""
        if int(state["n_models"]) != self.num_models:
            raise ValueError(f"state has {int(state['n_models'])} models; these worlds have "
                             f"{self.num_models}")
        for env, saved in zip(self.envs, state["envs"], strict=True):
            env.set_state(saved)
        self._plan = self._partition()  # a state of other ages rebuilt a model

    def close(self) -> None:
        """Stop the physics threads."""
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None
        for env in self.envs:
            env.close()
