"""The agent factory: the vectorised env and the SB3 PPO agent a run's config describes.

This is the one place where ``config.ppo`` becomes an agent; training
(:mod:`infantroll.train.run`) and policy loading (:mod:`infantroll.train.policy`) both
build from here, so the network evaluation loads is the network training saved.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Any

from infantroll.train.config import PPOConfig, TrainConfig

if TYPE_CHECKING:  # SB3 loads slowly: the functions import it when they run
    from stable_baselines3 import PPO

__all__ = ["POLICY", "agent_class", "check_backend", "learning_rate", "make_agent",
           "make_vec_env", "policy_class", "policy_kwargs"]

#: The SB3 policy of :func:`make_agent` (its class is ``PPO.policy_aliases[POLICY]``).
POLICY = "MlpPolicy"


def check_backend(config: TrainConfig) -> None:
    """Raise one line if ``config`` asks for physics this (one-model) trainer lacks."""
    if config.ppo.backend == "warp":
        raise ValueError("ppo.backend='warp' needs cohort training (--cohort K); the one-model "
                         "trainer steps CPU MuJoCo only")


def make_vec_env(config: TrainConfig) -> Any:
    """The vectorised training env of ``config``: ``ppo.n_envs`` worlds in one process.

    ``ppo.vec_env="batched"`` gives a :class:`~infantroll.env.batched.BatchedRollEnv`
    unless the env settings need something it does not implement; then (and for
    ``"dummy"``) it is SB3's ``DummyVecEnv`` of ``Monitor``-wrapped ``RollEnv``, with a
    warning saying why. Both give identical observations, rewards and episode ends.
    """
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    from infantroll.env import RollEnv
    from infantroll.env.batched import BatchedRollEnv, batched_support

    check_backend(config)
    if config.ppo.vec_env == "batched":
        reason = batched_support(config.env)
        if reason is None:
            return BatchedRollEnv(config.ppo.n_envs, config.env)
        warnings.warn(f"ppo.vec_env='batched': {reason}; using DummyVecEnv + Monitor "
                      "(same results, slower)", stacklevel=2)
    settings = config.env.to_dict()

    def factory() -> Any:
        return Monitor(RollEnv(**settings))

    return DummyVecEnv([factory] * config.ppo.n_envs)


def make_agent(config: TrainConfig, vec_env: Any, tb_dir: Path | None = None) -> Any:
    """The SB3 PPO agent the trainer uses for ``config`` on ``vec_env``.

    This is the one place where ``config.ppo`` becomes an agent; ``tb_dir`` (optional)
    is where TensorBoard logs go. With the default exploration settings it is SB3's
    plain ``PPO("MlpPolicy", ...)``, bit-identical to the agent of earlier versions.
    ``ppo.use_sde`` turns on SB3's gSDE. Coloured noise (``ppo.noise_beta`` /
    ``ppo.noise_schedule``) or ``ppo.intrinsic = "rnd"`` give an
    :class:`~infantroll.train.exploration.ExplorationPPO` (a ``PPO`` subclass) whose
    ``predict(obs, deterministic=False)`` draws from the same per-env noise process as
    rollout collection.
    """
    from stable_baselines3 import PPO

    p = config.ppo
    kwargs: dict[str, Any] = dict(
        learning_rate=learning_rate(p), n_steps=p.n_steps,
        batch_size=p.batch_size, n_epochs=p.n_epochs, gamma=p.gamma, gae_lambda=p.gae_lambda,
        clip_range=p.clip_range, ent_coef=p.ent_coef, vf_coef=p.vf_coef,
        max_grad_norm=p.max_grad_norm, target_kl=p.target_kl or None,
        policy_kwargs=policy_kwargs(config),
        seed=config.seed, device=p.device, verbose=0,
        tensorboard_log=None if tb_dir is None else str(tb_dir))
    if p.use_sde:
        kwargs.update(use_sde=True, sde_sample_freq=p.sde_sample_freq)
    if agent_class(config) is PPO:
        return PPO(POLICY, vec_env, **kwargs)

    from infantroll.train.exploration import ExplorationPPO
    from infantroll.train.noise import NoiseSchedule

    schedule = None
    if p.coloured_noise:
        start, end = p.noise_beta_range
        # The exponent is set at each rollout start, so the schedule ends at the last
        # rollout's start: that rollout runs at the end value.
        schedule = NoiseSchedule(start, end,
                                 max(config.total_timesteps - p.rollout_size, 1))
    rnd_seed = config.seed if p.intrinsic == "rnd" else None
    return ExplorationPPO(policy_class(config), vec_env, noise_schedule=schedule,
                          intrinsic_coef=p.intrinsic_coef, rnd_seed=rnd_seed, **kwargs)


def agent_class(config: TrainConfig) -> type[PPO]:
    """The SB3 algorithm class :func:`make_agent` builds for ``config`` (for ``load``)."""
    from stable_baselines3 import PPO

    if config.ppo.coloured_noise or config.ppo.intrinsic != "none":
        from infantroll.train.exploration import ExplorationPPO

        return ExplorationPPO
    return PPO


def policy_class(config: TrainConfig) -> type:
    """The policy class of :func:`make_agent`'s agent.

    SB3's MLP actor-critic, or its coloured-noise subclass; both have the same weights
    and the same deterministic actions.
    """
    from stable_baselines3 import PPO

    if config.ppo.coloured_noise:
        from infantroll.train.exploration import ColoredNoisePolicy

        return ColoredNoisePolicy
    return PPO.policy_aliases[POLICY]


def learning_rate(p: PPOConfig) -> Any:
    """SB3's ``learning_rate`` argument: the number itself, or a schedule of progress."""
    if p.lr_schedule == "linear":
        from stable_baselines3.common.utils import LinearSchedule

        return LinearSchedule(p.learning_rate, 0.0, 1.0)  # progress_remaining 1 -> 0
    return p.learning_rate


def policy_kwargs(config: TrainConfig) -> dict[str, Any]:
    """``policy_kwargs`` of :func:`make_agent`'s policy (built from ``config`` alone)."""
    out: dict[str, Any] = {"net_arch": list(config.ppo.net_arch)}
    if config.ppo.fused_adam:
        # Any optimizer_kwargs replace SB3's own Adam setting (eps=1e-5), so it is restated.
        out["optimizer_kwargs"] = {"eps": 1e-5, "fused": True}
    if config.ppo.log_std_init:
        out["log_std_init"] = config.ppo.log_std_init
    if config.ppo.coloured_noise:
        out.update(noise_beta=config.ppo.noise_beta_range[0],
                   noise_length=config.env.max_steps, noise_seed=config.seed,
                   n_envs=config.ppo.n_envs)
    return out
