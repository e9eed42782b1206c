"""Exploration beyond SB3's white Gaussian noise: coloured noise and RND curiosity.

Built by :func:`infantroll.train.make_agent` when ``config.ppo`` asks for it (see
:class:`~infantroll.train.config.PPOConfig`); with the defaults make_agent builds SB3's
plain ``PPO("MlpPolicy", ...)`` and nothing here is used.

Coloured noise
    :class:`ColoredNoisePolicy` samples ``action = mean + std * eps`` with ``eps`` the next
    sample of each env's 1/f^beta sequence (:class:`~infantroll.train.noise.ColoredNoiseProcess`)
    instead of a fresh standard-normal draw. Log-probabilities, entropy and the PPO update
    are those of the Gaussian, as in Hollenstein et al. (AAAI 2024). Rollout collection
    and ``predict(obs, deterministic=False)`` share the process: each stochastic call
    consumes the next sample of each env's sequence. Episode starts come from SB3's own
    flags (the ``dones`` of each step during training, ``episode_start`` in ``predict``),
    so any SB3 ``VecEnv`` drives it.
Curiosity (RND)
    :class:`IntrinsicRolloutBuffer` adds ``intrinsic_coef`` times the normalised RND
    reward of each step's next observation to the rollout's rewards inside
    ``compute_returns_and_advantage``, i.e. before GAE (the cohort trainer adds
    :meth:`ExplorationPPO.intrinsic_rewards` at the same point). (SB3 calls
    ``callback.on_rollout_end`` only after GAE, so a callback there would be too late.)
"""

from __future__ import annotations

from typing import Any, TypedDict

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.buffers import RolloutBuffer
from stable_baselines3.common.callbacks import BaseCallback, CallbackList
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.preprocessing import get_action_dim, get_flattened_obs_dim

from infantroll.train import sb3_state
from infantroll.train.noise import ColoredNoiseProcess, NoiseSchedule
from infantroll.train.rnd import RND


class _NoiseArgs(TypedDict):
    noise_beta: float
    noise_length: int
    noise_seed: int
    n_envs: int


#: The keyword arguments :class:`ColoredNoisePolicy` adds to SB3's policy.
NOISE_KWARGS = frozenset(_NoiseArgs.__annotations__)


class ColoredGaussianDistribution(DiagGaussianDistribution):
    """Diagonal Gaussian whose samples use coloured draws as their ``eps``.

    ``noise`` serves batches of its ``n_envs`` (rollouts and ``predict`` on the training
    envs); a batch of another size (e.g. one env at evaluation) gets a process of its
    own, with the same seed and the current exponent, so it never disturbs the training
    envs' sequences.
    """

    def __init__(self, action_dim: int, noise: ColoredNoiseProcess) -> None:
        super().__init__(action_dim)
        self.noise = noise
        self._others: dict[int, ColoredNoiseProcess] = {}

    def process_for(self, n_envs: int) -> ColoredNoiseProcess:
        """The noise process serving batches of ``n_envs`` observations."""
        if n_envs == self.noise.n_envs:
            return self.noise
        if n_envs not in self._others:
            self._others[n_envs] = ColoredNoiseProcess(
                self.noise.beta, self.noise.action_dim, self.noise.length, self.noise.seed,
                n_envs)
        other = self._others[n_envs]
        other.beta = self.noise.beta
        return other

    def sample(self) -> torch.Tensor:
        """``mean + std * eps``, ``eps`` the next sample of each env's sequence."""
        mean = self.distribution.mean
        eps = self.process_for(mean.shape[0]).sample()
        eps_t = torch.as_tensor(eps, dtype=mean.dtype, device=mean.device)
        return mean + self.distribution.stddev * eps_t


class ColoredNoisePolicy(ActorCriticPolicy):
    """SB3's MLP actor-critic with coloured exploration noise.

    Extra keyword arguments (saved with the model, so the policy can be rebuilt from
    them alone): ``noise_beta`` (the exponent at the start), ``noise_length`` (samples per
    sequence, the episode limit), ``noise_seed`` (the run's seed) and ``n_envs``.
    """

    def __init__(self, *args: Any, noise_beta: float = 0.0, noise_length: int = 500,
                 noise_seed: int = 0, n_envs: int = 1, **kwargs: Any) -> None:
        self._noise_args = _NoiseArgs(noise_beta=float(noise_beta),
                                      noise_length=int(noise_length),
                                      noise_seed=int(noise_seed), n_envs=int(n_envs))
        super().__init__(*args, **kwargs)

    def _build(self, lr_schedule: Any) -> None:
        a = self._noise_args
        process = ColoredNoiseProcess(a["noise_beta"], get_action_dim(self.action_space),
                                      a["noise_length"], a["noise_seed"], a["n_envs"])
        self.action_dist = ColoredGaussianDistribution(process.action_dim, process)
        super()._build(lr_schedule)

    @property
    def noise(self) -> ColoredNoiseProcess:
        """The per-env noise process shared by rollouts and ``predict``."""
        return self._colored.noise

    @property
    def _colored(self) -> ColoredGaussianDistribution:
        dist = self.action_dist
        assert isinstance(dist, ColoredGaussianDistribution)  # _build sets it
        return dist

    def _get_constructor_parameters(self) -> dict[str, Any]:
        return {**super()._get_constructor_parameters(), **self._noise_args}

    def predict(self, observation: Any, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[np.ndarray, Any]:
        """SB3's ``predict``; envs flagged in ``episode_start`` start fresh sequences."""
        if episode_start is not None and not deterministic:
            flags = np.asarray(episode_start, dtype=bool).reshape(-1)
            self._colored.process_for(flags.shape[0]).reset(flags)
        return super().predict(observation, state, episode_start, deterministic)


class IntrinsicRolloutBuffer(RolloutBuffer):
    """A rollout buffer that adds ``intrinsic(buffer)`` to its rewards before GAE.

    ``intrinsic`` is set by :class:`ExplorationPPO`; while it is None the buffer is SB3's.
    """

    intrinsic: Any = None

    def compute_returns_and_advantage(self, last_values: torch.Tensor,
                                      dones: np.ndarray) -> None:
        """Add the intrinsic rewards, then SB3's GAE."""
        if self.intrinsic is not None:
            self.rewards += self.intrinsic(self)
        super().compute_returns_and_advantage(last_values, dones)


class ExplorationCallback(BaseCallback):
    """Drives the noise process and records next observations for RND.

    ``ExplorationPPO`` runs it before the user's callbacks: it sets the scheduled exponent
    at each rollout start, starts fresh noise sequences where SB3 flags episode starts,
    and keeps each step's next observation (the terminal one at episode ends).
    """

    model: ExplorationPPO

    def _on_training_start(self) -> None:
        noise = self.model.noise_process
        if noise is not None:
            starts = np.asarray(sb3_state.last_episode_starts(self.model), dtype=bool)
            if starts.shape[0] != noise.n_envs:
                noise.resize(starts.shape[0])
            noise.reset(starts)

    def _on_rollout_start(self) -> None:
        noise = self.model.noise_process
        if noise is not None and self.model.noise_schedule is not None:
            noise.beta = self.model.noise_schedule.beta_at(self.num_timesteps)
        self.model.next_observations = []

    def _on_step(self) -> bool:
        dones = np.asarray(self.locals["dones"], dtype=bool)
        noise = self.model.noise_process
        if noise is not None:
            noise.reset(dones)
        if self.model.rnd is not None:
            self.model.next_observations.append(
                next_observations(self.locals["new_obs"], dones, self.locals["infos"]))
        return True


def next_observations(new_obs: Any, dones: np.ndarray, infos: list[dict[str, Any]]
                      ) -> np.ndarray:
    """One step's next observations for RND: ``new_obs``, the terminal one where done."""
    next_obs = np.array(new_obs, dtype=np.float64, copy=True)
    for i in np.flatnonzero(dones):
        terminal = infos[i].get("terminal_observation")
        if terminal is not None:
            next_obs[i] = terminal
    return next_obs


class ExplorationPPO(PPO):
    """SB3 PPO with the coloured-noise schedule and RND wired in.

    Parameters (besides PPO's)
    --------------------------
    noise_schedule : NoiseSchedule or None
        Exponent over training (needs ``ColoredNoisePolicy``).
    intrinsic_coef : float
        Weight of the normalised RND reward; RND is used when ``rnd_seed`` is not None.
    rnd_seed : int or None
        Seed of the RND networks; None turns RND off.
    """

    def __init__(self, *args: Any, noise_schedule: NoiseSchedule | None = None,
                 intrinsic_coef: float = 0.0, rnd_seed: int | None = None,
                 **kwargs: Any) -> None:
        self.noise_schedule = noise_schedule
        self.intrinsic_coef = float(intrinsic_coef)
        self.rnd_seed = rnd_seed
        self.rnd: RND | None = None
        self.next_observations: list[np.ndarray] = []
        #: Latest mean per-step intrinsic reward added (coefficient included).
        self.last_intrinsic = 0.0
        kwargs.setdefault("rollout_buffer_class", IntrinsicRolloutBuffer)
        super().__init__(*args, **kwargs)

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.rnd_seed is not None and self.rnd is None:
            obs_dim = get_flattened_obs_dim(self.observation_space)
            self.rnd = RND(obs_dim, self.rnd_seed, gamma=self.gamma)
        if isinstance(self.rollout_buffer, IntrinsicRolloutBuffer) and self.rnd is not None:
            self.rollout_buffer.intrinsic = self._intrinsic_rewards

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "next_observations"]

    @property
    def noise_process(self) -> ColoredNoiseProcess | None:
        """The policy's noise process, or None with white noise."""
        return self.policy.noise if isinstance(self.policy, ColoredNoisePolicy) else None

    @property
    def noise_beta(self) -> float:
        """The exponent of the sequences drawn now (0 with white noise)."""
        noise = self.noise_process
        return 0.0 if noise is None else noise.beta

    def exploration_state(self) -> dict[str, Any]:
        """The noise process's state, for an exact resume (RND is saved with the model)."""
        noise = self.noise_process
        return {"noise": None if noise is None else noise.get_state()}

    def set_exploration_state(self, state: dict[str, Any]) -> None:
        """Restore :meth:`exploration_state` (call after loading the model)."""
        noise = self.noise_process
        if noise is not None and state.get("noise") is not None:
            noise.set_state(state["noise"])

    def _init_callback(self, callback: Any, progress_bar: bool = False) -> BaseCallback:
        user = super()._init_callback(callback, progress_bar)
        merged = CallbackList([ExplorationCallback(), user])
        merged.init_callback(self)
        return merged

    def _intrinsic_rewards(self, buffer: RolloutBuffer) -> np.ndarray:
        steps = len(self.next_observations)
        if steps != buffer.buffer_size:
            raise RuntimeError(f"RND saw {steps} steps of a {buffer.buffer_size}-step rollout")
        return self.intrinsic_rewards(
            np.stack(self.next_observations).reshape(buffer.buffer_size, buffer.n_envs, -1),
            buffer.rewards.dtype)

    def intrinsic_rewards(self, next_obs: np.ndarray, dtype: Any) -> np.ndarray:
        """The rollout's RND bonus ``(n_steps, n_envs)`` in ``dtype``; trains RND on it.

        ``next_obs (n_steps, n_envs, obs_dim)``: each step's next observation, the
        terminal one at an episode's end (what :class:`ExplorationCallback` records). The
        cohort trainer calls it with its own record of a member's rollout.
        """
        assert self.rnd is not None
        self.next_observations = []
        bonus = self.intrinsic_coef * self.rnd.rewards(next_obs)
        self.rnd.update(next_obs)
        self.last_intrinsic = float(bonus.mean())
        self.logger.record("exploration/intrinsic", self.last_intrinsic)
        return bonus.astype(dtype)


def exploration_stats(model: Any) -> dict[str, float]:
    """``noise_beta`` and ``intrinsic`` of the latest rollout (0 for plain PPO)."""
    return {"noise_beta": float(getattr(model, "noise_beta", 0.0)),
            "intrinsic": float(getattr(model, "last_intrinsic", 0.0))}
