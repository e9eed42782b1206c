"""Small SB3 callbacks: episode metrics for logs and the progress bar, and checkpoints."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

from infantroll.train.exploration import exploration_stats
from infantroll.train.progress import REFRESH_EVERY, ProgressLog, TrainingProgressBar

#: Episodes averaged for "recent" statistics.
WINDOW = 100


class EpisodeMetricsCallback(BaseCallback):
    """Tracks per-episode rho, success and reward terms from the env's ``info``.

    At every rollout end it logs means over the last :data:`WINDOW` episodes to
    TensorBoard (``rollout/success_rate``, ``rollout/rho_max``, ``reward/<term>``,
    ``time/fps``, ``exploration/noise_beta``) and appends one row to ``progress.csv``
    (with ``noise_beta``, the current noise exponent, and ``intrinsic``, the mean
    per-step intrinsic reward added in this rollout, both 0 for plain PPO; and
    ``diverged_worlds``, the number of episodes since the run started that ended because
    their world's physics diverged, cumulative like ``episodes``). With
    ``episode_log`` (growth runs) every finished episode's body and actuation ages go
    there (``episodes.csv``), and each progress row and TensorBoard (``growth/body_age``)
    get the rollout's mean.
    """

    def __init__(self, log: ProgressLog, bar: TrainingProgressBar, n_envs: int,
                 episode_log: ProgressLog | None = None) -> None:
        super().__init__()
        self._log = log
        self._episode_log = episode_log
        self._rollout_ages: list[tuple[float, float]] = []
        self._bar = bar
        self._rho_max = np.zeros(n_envs)
        self._terms: list[dict[str, float]] = [{} for _ in range(n_envs)]
        self._episodes: deque[dict[str, float]] = deque(maxlen=WINDOW)
        self._episode_count = 0
        self._diverged_count = 0

    def get_state(self) -> dict[str, Any]:
        """Episode counter, running episode sums and the recent-episode window."""
        return {"rho_max": self._rho_max.copy(), "terms": [dict(t) for t in self._terms],
                "episodes": [dict(e) for e in self._episodes],
                "episode_count": int(self._episode_count),
                "diverged_count": int(self._diverged_count)}

    def continue_count(self, episodes: int, diverged: int = 0) -> None:
        """Count episodes (and diverged ones) on from these (a resume without saved metrics)."""
        self._episode_count = int(episodes)
        self._diverged_count = int(diverged)

    def set_state(self, state: dict[str, Any]) -> None:
        """Continue from a :meth:`get_state` (so ``progress.csv`` counts on after a resume)."""
        rho_max = np.asarray(state["rho_max"], dtype=float)
        if rho_max.shape != self._rho_max.shape:
            raise ValueError(f"saved metrics are of {rho_max.size} envs, not "
                             f"{self._rho_max.size}")
        self._rho_max = rho_max.copy()
        self._terms = [dict(t) for t in state["terms"]]
        self._episodes = deque((dict(e) for e in state["episodes"]), maxlen=WINDOW)
        self._episode_count = int(state["episode_count"])
        # States saved before the count existed: count on from 0 (docs/training.md).
        self._diverged_count = int(state.get("diverged_count", 0))

    def _on_step(self) -> bool:
        infos: list[dict[str, Any]] = self.locals["infos"]
        dones = self.locals["dones"]
        for i, info in enumerate(infos):
            if "rho" in info:  # a RollEnv step: accumulate the episode here
                self._rho_max[i] = max(self._rho_max[i], info["rho"])
                for name, value in info["reward_terms"].items():
                    self._terms[i][name] = self._terms[i].get(name, 0.0) + value
            if dones[i]:
                self._end_episode(i, info)
        steps = self.num_timesteps
        # The mean over recent episodes only where the bar redraws (it costs ~20 us).
        self._bar.update(steps, self._recent("success") if steps % REFRESH_EVERY == 0
                         else math.nan)
        return True

    def _end_episode(self, i: int, info: dict[str, Any]) -> None:
        # A BatchedRollEnv reports the episode's statistics only at its end.
        stats = info.get("episode_stats")
        if stats is None:
            stats = {"rho_max": self._rho_max[i],
                     **{f"reward_{k}": v for k, v in self._terms[i].items()}}
        episode = {"success": float(info["is_success"]), "rho_max": stats["rho_max"],
                   "length": float(info["episode"]["l"]),
                   "return": float(info["episode"]["r"]),
                   "diverged": float(info.get("diverged", False))}
        episode.update({k: v for k, v in stats.items() if k.startswith("reward_")})
        if self._episode_log is not None:  # growth: log every episode's ages
            ages = (float(info["body_age"]), float(info["actuation_age"]))
            self._rollout_ages.append(ages)
            self._episode_log.append({
                "timesteps": self.num_timesteps, "episode": self._episode_count,
                "env": i, "body_age": ages[0], "actuation_age": ages[1],
                "success": episode["success"], "rho_max": episode["rho_max"],
                "length": episode["length"]})
        self._episodes.append(episode)
        self._episode_count += 1
        self._diverged_count += int(bool(info.get("diverged", False)))
        self._rho_max[i] = 0.0
        self._terms[i] = {}

    def _recent(self, key: str) -> float:
        if not self._episodes:
            return float("nan")
        return float(np.mean([e.get(key, 0.0) for e in self._episodes]))

    def _on_rollout_end(self) -> None:
        keys = sorted({k for e in self._episodes for k in e})
        row = {"timesteps": self.num_timesteps, "episodes": self._episode_count,
               "diverged_worlds": self._diverged_count, "fps": self._bar.fps(),
               "wall_s": self._bar.elapsed()}
        row.update({f"recent_{k}": self._recent(k) for k in keys})
        # Exploration settings of this rollout; the intrinsic reward is kept apart from
        # the extrinsic terms above and never enters success.
        row.update(exploration_stats(self.model))
        self.logger.record("exploration/noise_beta", row["noise_beta"])
        for key in keys:
            group = "reward" if key.startswith("reward_") else "rollout"
            self.logger.record(f"{group}/{key.removeprefix('reward_')}", row[f"recent_{key}"])
        self.logger.record("time/fps_infantroll", row["fps"])
        if self._rollout_ages:  # mean age of the episodes that ended in this rollout
            row["body_age"] = float(np.mean([a for a, _ in self._rollout_ages]))
            row["actuation_age"] = float(np.mean([a for _, a in self._rollout_ages]))
            self.logger.record("growth/body_age", row["body_age"])
            self.logger.record("growth/actuation_age", row["actuation_age"])
            self._rollout_ages = []
        self._log.append(row)


class CheckpointCallback(BaseCallback):
    """Calls ``save(model, timesteps)`` once per ``every`` timesteps, after an update.

    It fires at the start of the rollout that follows the update crossing each multiple
    of ``every``, so the saved weights include every update of the timesteps they are
    labelled with.
    """

    def __init__(self, every: int, save: Callable[[Any, int], None]) -> None:
        super().__init__()
        self._every = every
        self._save = save
        self._next: int | None = None

    def _on_rollout_start(self) -> None:
        steps = self.num_timesteps
        if self._next is None:
            self._next = (steps // self._every + 1) * self._every
            return
        if steps >= self._next:
            self._save(self.model, steps)
            self._next = (steps // self._every + 1) * self._every

    def _on_step(self) -> bool:
        return True
