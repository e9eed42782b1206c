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


def start_logging(agent: Any, tb_dir: str, *, fresh: bool) -> None:
    """Set ``agent`` up to log as SB3's ``learn`` does, without the rest of its set-up.

    What ``learn``'s ``_setup_learn`` prepares for logging only: the TensorBoard logger
    (``tb_dir/ppo_<n>``, a new folder for a fresh run, the last one continued on a
    resume), the clock and start count of ``time/fps`` and empty episode windows. Its
    environment reset is left out: the cohort trainer steps the worlds itself.
    """
    import time
    from collections import deque

    from stable_baselines3.common.utils import configure_logger

    agent.set_logger(configure_logger(agent.verbose, tb_dir, "ppo", fresh))
    agent.start_time = time.time_ns()
    agent._num_timesteps_at_start = agent.num_timesteps
    agent.ep_info_buffer = deque(maxlen=agent._stats_window_size)
    agent.ep_success_buffer = deque(maxlen=agent._stats_window_size)


def add_episode_infos(agent: Any, infos: list[dict[str, Any]], dones: Any) -> None:
    """One step's infos into the episode windows ``rollout/ep_*_mean`` are taken from."""
    agent._update_info_buffer(infos, dones)
