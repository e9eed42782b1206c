"""EpisodeMetricsCallback's ``diverged_worlds``: the episodes whose world diverged, counted
in progress.csv on every path, and carried through its saved state."""

import numpy as np
import pandas as pd
import pytest
import torch

from infantroll.env.batched import BatchedRollEnv
from infantroll.train import make_config, train
from infantroll.train.callbacks import EpisodeMetricsCallback
from infantroll.train.progress import ProgressLog, TrainingProgressBar

pytestmark = pytest.mark.usefixtures("one_torch_thread")

TINY = {"ppo.n_steps": 128, "ppo.batch_size": 64, "ppo.n_epochs": 1, "env.max_steps": 60}


def _blow_up_at(monkeypatch, steps):
    """Every BatchedRollEnv writes NaN into its world 0's velocities at these control steps
    (counted per env); CPU MuJoCo then resets that world, as for any blown-up state."""
    begin = BatchedRollEnv.begin_step

    def begin_step(self):
        start = begin(self)
        self._test_steps = getattr(self, "_test_steps", 0) + 1
        if self._test_steps in steps:
            self.worlds[0].qvel[:] = np.nan
        return start

    monkeypatch.setattr(BatchedRollEnv, "begin_step", begin_step)


def _finite_weights(run):
    from stable_baselines3 import PPO

    state = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
    return all(torch.isfinite(v).all() for v in state.values())


def test_a_plain_run_counts_its_diverged_worlds(tmp_path, monkeypatch):
    _blow_up_at(monkeypatch, {20, 150, 200})
    run = train(make_config(9, steps=256, checkpoint_every=10**9).with_overrides(TINY),
                tmp_path / "plain", progress=False)
    progress = pd.read_csv(run / "progress.csv")
    assert progress["diverged_worlds"].tolist() == [1, 3]  # cumulative, per rollout row
    assert progress["recent_diverged"].iloc[-1] > 0
    assert _finite_weights(run)


def test_a_cpu_cohort_counts_each_members_diverged_worlds(tmp_path, monkeypatch):
    from infantroll.env.cohort import CohortWorlds
    from infantroll.train.cohort import cohort_configs, train_cohort

    physics, calls = CohortWorlds._physics, []

    def blow_up(self):  # the cohort steps its worlds' physics in one pool call
        calls.append(1)
        if len(calls) == 30:
            for env in self.envs:
                env.worlds[0].qvel[:] = np.nan
        physics(self)

    monkeypatch.setattr(CohortWorlds, "_physics", blow_up)
    config = make_config(9, steps=256, checkpoint_every=10**9).with_overrides(TINY)
    runs = train_cohort(cohort_configs(config, 2), tmp_path / "cohort", progress=False)
    for run in runs:
        assert pd.read_csv(run / "progress.csv")["diverged_worlds"].tolist() == [1, 1]
        assert _finite_weights(run)


def test_the_count_is_saved_and_restored_and_older_states_count_from_zero(tmp_path):
    log = ProgressLog(tmp_path / "progress.csv")
    metrics = EpisodeMetricsCallback(log, TrainingProgressBar(10, 0, enabled=False), n_envs=2)
    info = {"is_success": False, "episode": {"l": 3, "r": 0.5}, "diverged": True,
            "episode_stats": {"rho_max": 0.1}}
    metrics._end_episode(0, info)
    metrics._end_episode(1, {**info, "diverged": False})
    state = metrics.get_state()
    assert (state["episode_count"], state["diverged_count"]) == (2, 1)
    again = EpisodeMetricsCallback(log, TrainingProgressBar(10, 0, enabled=False), n_envs=2)
    again.set_state(state)
    assert again.get_state()["diverged_count"] == 1
    older = {k: v for k, v in state.items() if k != "diverged_count"}
    again.set_state(older)  # a checkpoint from before the count
    assert again.get_state()["diverged_count"] == 0
    again.continue_count(7, 2)
    assert (again.get_state()["episode_count"], again.get_state()["diverged_count"]) == (7, 2)
