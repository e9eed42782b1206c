"""A tiny cohort trained on MuJoCo Warp (Warp's CPU device), end to end: plain run folders,
the trainer's tensors on the Warp device."""

import json

import pytest

pytest.importorskip("mujoco_warp", reason='MuJoCo Warp not installed (pip install -e ".[gpu]")')

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import torch  # noqa: E402

from infantroll.train import make_config  # noqa: E402
from infantroll.train.cohort import cohort_configs, train_cohort  # noqa: E402

pytestmark = pytest.mark.usefixtures("one_torch_thread")

WARP = {"ppo.n_steps": 64, "ppo.batch_size": 32, "ppo.n_epochs": 2, "env.max_steps": 25,
        "ppo.backend": "warp", "ppo.warp_device": "cpu"}


def _cohort() -> list:
    config = make_config(9, steps=128, checkpoint_every=64, seed=7).with_overrides(WARP)
    return cohort_configs(config, 2)


def _guarded_run(configs, out, guard) -> list:
    """``configs`` trained as one cohort by a trainer whose rollouts and updates
    :class:`HostCopyGuard` watches; checks that its tensors live on the Warp device."""
    from infantroll.train.cohort import CohortTrainer, member_dirs
    from infantroll.train.run import prepare_run

    dirs = member_dirs(out, configs)
    for c, d in zip(configs, dirs, strict=True):
        prepare_run(c, d)
    trainer = CohortTrainer(configs, dirs, progress=False)
    try:
        device = trainer.worlds.device
        assert trainer.device == device == torch.device("cpu")  # ppo.warp_device=cpu
        guard.watch(trainer)
        runs = trainer.learn()
        tensors = [*trainer.policy.params, *trainer.adam.exp_avg, *trainer.adam.exp_avg_sq,
                   *(m.last_obs for m in trainer.members)]
        assert all(t.device == device for t in tensors)
    finally:
        trainer.close()
    k, n = len(configs), configs[0].ppo.n_envs
    steps = configs[0].total_timesteps // n
    flags = [c for c in guard.calls if c[1] == "host_flags"]
    # One host transfer per control step, the Warp worlds' own done flags as a tensor.
    assert len(flags) == steps and all(c[2] is torch.Tensor and c[3] == (k, n) for c in flags)
    assert all(c[0] == "_update" and c[3] == (k,) for c in guard.calls if c[1] == "host")
    return runs


@pytest.mark.slow
def test_a_cohort_trains_on_warp_into_plain_run_folders_deterministically(
        tmp_path, host_copy_guard):
    from stable_baselines3 import PPO

    from infantroll.rollouts.evaluate import evaluate
    from infantroll.train.config import load_config
    from infantroll.train.run import checkpoints

    configs = _cohort()
    # On the device path: observations, rewards and dones stay tensors on the Warp device
    runs = _guarded_run(configs, tmp_path / "a", host_copy_guard)
    assert [r.name for r in runs] == ["seed7", "seed8"]
    weights = []
    for config, run in zip(configs, runs, strict=True):
        assert load_config(run / "config.toml") == config
        model = PPO.load(run / "model.zip", device="cpu")  # SB3 on the CPU, unchanged
        assert model.num_timesteps == 128
        assert [step for step, _ in checkpoints(run)] == [64]
        progress = pd.read_csv(run / "progress.csv")
        # 25-step episodes: rollouts ended episodes, so the reset and info path ran
        assert list(progress["timesteps"]) == [64, 128] and progress["episodes"].iloc[-1] >= 4
        weights.append(model.policy.state_dict())
    assert not torch.equal(weights[0]["action_net.weight"], weights[1]["action_net.weight"])
    assert (evaluate(runs[0], episodes=1) / "summary.json").is_file()  # CPU MuJoCo eval
    meta = json.loads((runs[0] / "meta.json").read_text())
    assert meta["status"] == "finished"
    # Warp's CPU device is deterministic: the same cohort again (through train_cohort)
    # gives the same weights.
    again = train_cohort(configs, tmp_path / "b", progress=False)
    for first, run in zip(weights, again, strict=True):
        second = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
        for name in first:
            np.testing.assert_array_equal(first[name].numpy(), second[name].numpy())


def test_warp_cohort_refuses_what_it_cannot_train(tmp_path):
    from infantroll.train.cohort import CohortError

    configs = cohort_configs(make_config(9, steps=128, seed=7).with_overrides(
        {**WARP, "ppo.use_sde": True}), 2)
    with pytest.raises(CohortError, match=r"ppo.backend='warp' needs cohort training.*gSDE"):
        train_cohort(configs, tmp_path / "c", progress=False)
    with pytest.raises(CohortError, match=r"groups=2: ppo.backend='warp' trains a cohort as one"):
        train_cohort(_cohort(), tmp_path / "d", progress=False, groups=2)
    assert not (tmp_path / "d").exists()


@pytest.mark.slow
def test_a_diverged_world_is_reset_counted_and_never_poisons_a_model(tmp_path, monkeypatch):
    """NaN injected into one world's velocities on Warp's CPU device, twice (one in each
    rollout): the world ends as a diverged termination, is reset, and both models'
    weights and Adam moments stay finite; progress.csv's cumulative ``diverged_worlds``
    counts the two for that member and none for the other."""
    from stable_baselines3 import PPO

    from infantroll.env.warp import WarpWorlds

    simulate = WarpWorlds._simulate
    calls = {"n": 0}

    def blow_up(self):
        simulate(self)
        calls["n"] += 1
        if calls["n"] in (10, 80):  # control steps in the first and the second rollout
            body, slot = self._body_of(1)  # model 1 (seed 8), its world 0
            body.views["qvel"][slot * self.num_envs] = float("nan")

    monkeypatch.setattr(WarpWorlds, "_simulate", blow_up)
    runs = train_cohort(_cohort(), tmp_path / "c", progress=False)
    assert calls["n"] == 128
    counts = []
    for run in runs:
        state = PPO.load(run / "model.zip", device="cpu").policy.state_dict()
        assert all(torch.isfinite(v).all() for v in state.values()), run.name
        progress = pd.read_csv(run / "progress.csv")
        assert list(progress["timesteps"]) == [64, 128]
        counts.append(progress["diverged_worlds"].tolist())
        assert np.isfinite(progress["recent_rho_max"]).all()
    assert counts == [[0, 0], [1, 2]]
