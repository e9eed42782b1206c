"""The policy passes of evaluation: SB3's numbers bit for bit, without predict's overhead."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.episode import SampledPolicy, load_policy, mean_action
from infantroll.train.config import load_config
from infantroll.train.policy import load_policy_weights


@pytest.fixture(scope="module")
def shipped_policy(tmp_path_factory):
    run = install_shipped_run(tmp_path_factory.mktemp("shipped") / "run")
    return run, load_policy_weights(load_config(run / "config.toml"), run / "model.zip")


def _observations(policy, n=200):
    rng = np.random.default_rng(0)
    # wide enough that many actions leave the action space and get clipped
    return [(rng.normal(size=policy.observation_space.shape) * 5).astype(np.float32)
            for _ in range(n)]


def test_deterministic_actions_are_predicts_bit_for_bit(shipped_policy):
    run, policy = shipped_policy
    act = load_policy(run)
    clipped = 0
    for obs in _observations(policy):
        want = policy.predict(obs, deterministic=True)[0]
        got = act(obs)
        assert got.dtype == want.dtype and got.shape == want.shape
        np.testing.assert_array_equal(got, want)
        clipped += int(np.any(want == policy.action_space.high))
    assert clipped  # the clipping path was exercised


def test_sampled_actions_are_the_distributions_bit_for_bit(shipped_policy):
    _, policy = shipped_policy
    sampled = SampledPolicy(policy)
    sampled.reseed(7)
    generator = torch.Generator().manual_seed(7)
    space = policy.action_space
    for obs in _observations(policy, 50):
        with torch.no_grad():  # the route through SB3's distribution object
            dist = policy.get_distribution(policy.obs_to_tensor(obs)[0]).distribution
            noise = torch.randn(dist.mean.shape, generator=generator)
            want = np.clip((dist.mean + dist.stddev * noise).numpy().reshape(space.shape),
                           space.low, space.high)
        np.testing.assert_array_equal(sampled(obs), want)


def test_policies_without_a_plain_gaussian_keep_sb3s_own_calls():
    obs_space = gym.spaces.Box(-1, 1, (4,), np.float32)
    act_space = gym.spaces.Box(-1, 1, (2,), np.float32)
    sde = ActorCriticPolicy(obs_space, act_space, lambda _: 1e-3, use_sde=True)
    plain = ActorCriticPolicy(obs_space, act_space, lambda _: 1e-3)
    assert mean_action(sde) is None and mean_action(plain) is not None
