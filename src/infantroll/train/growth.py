"""Growth during training: the callback that moves the envs to the scheduled ages.

Each :class:`~infantroll.env.RollEnv` rebuilds its body at its own next reset after
``set_ages`` (so every env switches at one of its episode boundaries and no episode
changes body half-way). A vectorised env that offers ``set_ages`` itself (the batched
env, one MjModel shared by all worlds) is switched only at rollout boundaries, where
it ends every world's episode as truncated.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from infantroll.train.config import GrowthConfig


def owns_set_ages(vec_env: Any) -> bool:
    """True for a vectorised env with its own ``set_ages`` (switch it per rollout)."""
    return callable(getattr(type(vec_env), "set_ages", None))


class GrowthCallback(BaseCallback):
    """Requests the ages of :meth:`GrowthConfig.ages_at` whenever they change."""

    def __init__(self, growth: GrowthConfig, total_timesteps: int) -> None:
        super().__init__()
        self._growth = growth
        self._total = total_timesteps
        self.requested: tuple[float, float] | None = None

    def apply(self, vec_env: Any, timesteps: int) -> tuple[float, float]:
        """Ask every env of ``vec_env`` for the ages at ``timesteps`` (if they changed)."""
        ages = self._growth.ages_at(timesteps, self._total)
        if ages != self.requested:
            if owns_set_ages(vec_env):
                vec_env.set_ages(*ages)
            else:
                vec_env.env_method("set_ages", *ages)
            self.requested = ages
        return ages

    def _on_step(self) -> bool:
        if not owns_set_ages(self.training_env):
            self.apply(self.training_env, self.num_timesteps)
        return True

    def _on_rollout_end(self) -> None:
        if owns_set_ages(self.training_env):
            self.apply(self.training_env, self.num_timesteps)
        if self.requested is not None:
            self.logger.record("growth/requested_body_age", self.requested[0])
            self.logger.record("growth/requested_actuation_age", self.requested[1])
