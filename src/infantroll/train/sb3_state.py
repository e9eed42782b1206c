"""The SB3 learner's private fields this package reads and writes, in one place.

SB3's ``PPO`` keeps the state a rollout continues from and its update counters in
underscored attributes. Exact resume (:mod:`infantroll.train.state`), the coloured-noise
callback (:mod:`infantroll.train.exploration`) and the cohort trainer
(:mod:`infantroll.train.cohort`), which keeps these numbers itself and hands them to
each member's SB3 object for saving, go through these functions only, so an SB3 release
that renames a field is met here.
"""

from __future__ import annotations

from typing import Any


def last_obs(agent: Any) -> Any:
    """The observations the next rollout starts from (SB3's ``_last_obs``)."""
    return agent._last_obs


def last_episode_starts(agent: Any) -> Any:
    """Whether each world's episode starts at :func:`last_obs` (``_last_episode_starts``)."""
    return agent._last_episode_starts


def set_rollout_start(agent: Any, obs: Any, episode_starts: Any) -> None:
    """Where the next rollout starts: :func:`last_obs` and :func:`last_episode_starts`."""
    agent._last_obs = obs
    agent._last_episode_starts = episode_starts


def n_updates(agent: Any) -> int:
    """The gradient epochs the learner has run (SB3's ``_n_updates``, saved with it)."""
    return int(agent._n_updates)


def set_n_updates(agent: Any, n: int) -> None:
    """Set :func:`n_updates`."""
    agent._n_updates = n


def set_progress_remaining(agent: Any, remaining: float) -> None:
    """The schedules' progress, 1 at the start to 0 at the budget.

    SB3's ``_current_progress_remaining``, saved with the learner.
    """
    agent._current_progress_remaining = remaining
