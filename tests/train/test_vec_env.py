import numpy as np
import pandas as pd
import pytest
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import DummyVecEnv

from infantroll.env.batched import BatchedRollEnv
from infantroll.train import load_config, make_config, make_vec_env, train
from infantroll.train.policy import load_policy_weights

TINY = {"ppo.n_steps": 128, "ppo.batch_size": 64, "env.max_steps": 60}


def _weights(run):
    model = PPO.load(run / "model.zip", device="cpu")  # every preset's model loads in SB3
    return [p.detach().numpy() for p in model.policy.parameters()]


@pytest.mark.parametrize("preset", ["paper", "fast"])
def test_batched_env_trains_the_same_weights_as_dummyvecenv_monitor(tmp_path, preset):
    runs = {}
    for vec in ("batched", "dummy"):
        overrides = {**TINY, "ppo.vec_env": vec}
        if preset == "fast":
            overrides["ppo.n_steps"] = 32  # 8 envs x 32 = 256-step rollouts
            overrides["ppo.batch_size"] = 128
        cfg = make_config(9, preset=preset, steps=512, checkpoint_every=10**6)
        runs[vec] = train(cfg.with_overrides(overrides), tmp_path / vec, progress=False)
    for a, b in zip(_weights(runs["batched"]), _weights(runs["dummy"]), strict=True):
        np.testing.assert_array_equal(a, b)
    # ... and in the product's safe loader (weights only, network from config.toml)
    config = load_config(runs["batched"] / "config.toml")
    policy = load_policy_weights(config, runs["batched"] / "model.zip")
    for a, b in zip(_weights(runs["batched"]), policy.parameters(), strict=True):
        np.testing.assert_array_equal(a, b.detach().numpy())
    logs = [pd.read_csv(runs[v] / "progress.csv").drop(columns=["fps", "wall_s"])
            for v in ("batched", "dummy")]
    pd.testing.assert_frame_equal(*logs)


def test_make_vec_env_picks_batched_and_falls_back(monkeypatch):
    cfg = make_config(9, preset="fast")
    assert isinstance(make_vec_env(cfg), BatchedRollEnv)
    assert isinstance(make_vec_env(cfg.with_overrides({"ppo.vec_env": "dummy"})), DummyVecEnv)
    monkeypatch.setattr("infantroll.env.batched.batched_support", lambda c: "no env.touch")
    with pytest.warns(UserWarning, match="no env.touch; using DummyVecEnv"):
        assert isinstance(make_vec_env(cfg), DummyVecEnv)
    with pytest.raises(ValueError, match="ppo.vec_env='x'"):
        cfg.with_overrides({"ppo.vec_env": "x"})
