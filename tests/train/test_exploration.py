import numpy as np
import pandas as pd
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

from infantroll.train import make_agent, make_config, make_vec_env, train
from infantroll.train.exploration import ColoredNoisePolicy, ExplorationPPO
from infantroll.train.rnd import RND

TINY = {"ppo.n_steps": 128, "ppo.batch_size": 64, "env.max_steps": 100, "ppo.n_envs": 2}


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _config(seed=0, steps=512, **over):
    return make_config(9, seed=seed, steps=steps).with_overrides({**TINY, **over})


class AppliedNoise(BaseCallback):
    """Reconstructs eps = (action - mean) / std of every step actually taken."""

    def __init__(self):
        super().__init__()
        self.eps, self.starts = [], []

    def _on_step(self):
        with torch.no_grad():
            dist = self.model.policy.get_distribution(self.locals["obs_tensor"]).distribution
            actions = torch.as_tensor(self.locals["actions"])
            self.eps.append(((actions - dist.mean) / dist.stddev).numpy())
        self.starts.append(np.array(self.model._last_episode_starts, dtype=bool))
        return True


def _lag1(callback):
    eps, starts = np.stack(callback.eps), np.stack(callback.starts)  # (T, envs, act)
    same_episode = ~starts[1:]  # step t+1 continues step t's episode
    a, b = eps[:-1][same_episode], eps[1:][same_episode]
    return float(np.mean([np.corrcoef(a[:, k], b[:, k])[0, 1] for k in range(a.shape[1])]))


@pytest.fixture(scope="module")
def lag1():
    out = {}
    for beta in (0.0, 1.0):
        config = _config(**{"ppo.noise_beta": beta})
        recorder = AppliedNoise()
        make_agent(config, make_vec_env(config)).learn(256, callback=recorder)
        out[beta] = _lag1(recorder)
    return out


def test_pink_noise_applied_in_rollouts_is_autocorrelated(lag1):
    print(f"lag-1 autocorrelation of applied noise: beta=1 {lag1[1.0]:.3f}, "
          f"beta=0 {lag1[0.0]:.3f}")
    assert lag1[1.0] > 0.5  # pink noise in 100-step episodes: 0.63 here (0.8 at 16k steps)
    assert abs(lag1[0.0]) < 0.05


def test_defaults_give_todays_agent_bit_identical():
    config = _config()
    agent = make_agent(config, make_vec_env(config))
    assert type(agent) is PPO and type(agent.policy).__name__ == "ActorCriticPolicy"
    agent.learn(256)  # before the next agent re-seeds torch's global generator
    p = config.ppo
    # The agent exactly as make_agent built it before exploration options existed.
    today = PPO("MlpPolicy", make_vec_env(config), learning_rate=p.learning_rate,
                n_steps=p.n_steps, batch_size=p.batch_size, n_epochs=p.n_epochs,
                gamma=p.gamma, gae_lambda=p.gae_lambda, clip_range=p.clip_range,
                ent_coef=p.ent_coef, vf_coef=p.vf_coef, max_grad_norm=p.max_grad_norm,
                policy_kwargs={"net_arch": list(p.net_arch)}, seed=config.seed,
                device=p.device, verbose=0)
    today.learn(256)
    for (name, a), (_, b) in zip(agent.policy.state_dict().items(),
                                 today.policy.state_dict().items()):
        assert torch.equal(a, b), name


def _weights(run):
    return PPO.load(run / "model.zip", device="cpu").policy.state_dict()


def test_same_seed_same_run_and_schedule_reaches_its_end(tmp_path):
    config = _config(**{"ppo.noise_schedule": "infant"})
    a = train(config, tmp_path / "a", progress=False)
    b = train(config, tmp_path / "b", progress=False)
    for key, value in _weights(a).items():
        assert torch.equal(value, _weights(b)[key]), key
    progress = pd.read_csv(a / "progress.csv")
    assert progress["noise_beta"].iloc[0] == pytest.approx(0.69)
    assert progress["noise_beta"].iloc[-1] == pytest.approx(0.88)
    assert progress["noise_beta"].is_monotonic_increasing
    assert (progress["intrinsic"] == 0).all()
    other = train(_config(seed=1, **{"ppo.noise_schedule": "infant"}), tmp_path / "c",
                  progress=False)
    assert not torch.equal(_weights(other)["action_net.weight"],
                           _weights(a)["action_net.weight"])


def test_stochastic_predict_consumes_the_per_env_sequences():
    config = _config(**{"ppo.noise_beta": 1.0})
    agent = make_agent(config, make_vec_env(config))
    assert isinstance(agent, ExplorationPPO) and isinstance(agent.policy, ColoredNoisePolicy)
    obs = np.zeros((2, agent.observation_space.shape[0]), dtype=np.float32)
    first, _ = agent.predict(obs, deterministic=False)
    second, _ = agent.predict(obs, deterministic=False)
    assert not np.allclose(first, second)
    twin = make_agent(config, make_vec_env(config))
    np.testing.assert_allclose(twin.predict(obs, deterministic=False)[0], first)
    # episode_start restarts a sequence from the env's generator: a fresh draw, not a repeat
    third, _ = agent.predict(obs, episode_start=np.array([True, False]), deterministic=False)
    np.testing.assert_allclose(twin.predict(obs)[0][1], second[1])
    assert not np.allclose(third[0], twin.predict(obs)[0][0])
    mean, _ = agent.predict(obs, deterministic=True)
    np.testing.assert_array_equal(mean, agent.predict(obs, deterministic=True)[0])


class RolloutSnapshot(BaseCallback):
    """Each step's next observation, and the first rollout's buffer right after GAE."""

    def __init__(self):
        super().__init__()
        self.next_obs, self.buffer = [], None

    def _on_step(self):
        obs = np.array(self.locals["new_obs"], dtype=np.float64)
        for i in np.flatnonzero(self.locals["dones"]):  # SB3 has reset those envs already
            obs[i] = self.locals["infos"][i]["terminal_observation"]
        self.next_obs.append(obs)
        return True

    def _on_rollout_end(self):
        if self.buffer is None:
            b = self.model.rollout_buffer
            self.buffer = {k: np.array(getattr(b, k)) for k in (
                "observations", "rewards", "values", "advantages", "episode_starts")}
            self.buffer["last_dones"] = np.array(self.locals["dones"], dtype=np.float32)


def _first_rollout(config):
    agent = make_agent(config, make_vec_env(config))
    snapshot = RolloutSnapshot()
    agent.learn(config.ppo.rollout_size, callback=snapshot)
    return agent, snapshot


def _gae_of(bonus, episode_starts, last_dones, gamma, lam):
    """What adding ``bonus`` to the rewards adds to SB3's GAE advantages (values fixed)."""
    shift, carry = np.zeros_like(bonus, dtype=np.float64), np.zeros(bonus.shape[1])
    for t in reversed(range(bonus.shape[0])):
        continues = 1.0 - (last_dones if t == bonus.shape[0] - 1 else episode_starts[t + 1])
        carry = bonus[t] + gamma * lam * continues * carry
        shift[t] = carry
    return shift


def test_rnd_adds_a_logged_bonus_before_advantages(tmp_path):
    coef = 2.0
    config = _config(steps=256, **{"ppo.intrinsic": "rnd", "ppo.intrinsic_coef": coef})
    run = train(config, tmp_path / "rnd", progress=False)
    progress = pd.read_csv(run / "progress.csv")
    assert (progress["intrinsic"] > 0).all() and (progress["noise_beta"] == 0).all()
    # extrinsic terms and success are the env's own: the bonus is not in them
    assert {"recent_return", "recent_success"} <= set(progress)
    agent, rnd = _first_rollout(config)
    _, plain = _first_rollout(_config(steps=256))
    assert agent.last_intrinsic == pytest.approx(progress["intrinsic"].iloc[0], rel=1e-6)
    # RND is seeded apart from torch's global stream: both agents took the same first rollout
    np.testing.assert_array_equal(rnd.buffer["observations"], plain.buffer["observations"])
    np.testing.assert_array_equal(rnd.buffer["values"], plain.buffer["values"])
    # The rewards carry coef x the normalised RND reward of each step's next observation...
    next_obs = np.stack(rnd.next_obs)
    expected = coef * RND(next_obs.shape[-1], config.seed, gamma=config.ppo.gamma).rewards(
        next_obs)
    assert expected.min() > 0
    added = rnd.buffer["rewards"].astype(np.float64) - plain.buffer["rewards"]
    scale = float(np.abs(plain.buffer["rewards"]).max()) + 1.0
    np.testing.assert_allclose(added, expected, rtol=1e-5, atol=1e-6 * scale)
    assert agent.last_intrinsic == pytest.approx(expected.mean(), rel=1e-5)
    # ... before GAE: the advantages move by the bonus's own discounted sum
    shift = _gae_of(expected, plain.buffer["episode_starts"], plain.buffer["last_dones"],
                    config.ppo.gamma, config.ppo.gae_lambda)
    moved = rnd.buffer["advantages"].astype(np.float64) - plain.buffer["advantages"]
    scale = float(np.abs(plain.buffer["advantages"]).max()) + 1.0
    np.testing.assert_allclose(moved, shift, rtol=1e-4, atol=1e-5 * scale)


def test_gsde_is_sb3s_own():
    config = _config(**{"ppo.use_sde": True, "ppo.sde_sample_freq": 4})
    agent = make_agent(config, make_vec_env(config))
    assert type(agent) is PPO and agent.use_sde and agent.sde_sample_freq == 4


def test_a_batch_of_another_size_leaves_the_training_sequences_alone():
    config = _config(**{"ppo.noise_beta": 1.0})
    agent, twin = (make_agent(config, make_vec_env(config)) for _ in range(2))
    obs = np.zeros((2, agent.observation_space.shape[0]), dtype=np.float32)
    agent.predict(obs[:1], episode_start=np.array([True]), deterministic=False)  # 1 env
    np.testing.assert_allclose(agent.predict(obs, deterministic=False)[0],
                               twin.predict(obs, deterministic=False)[0])


def test_a_coloured_noise_run_with_rnd_resumes_bit_for_bit(tmp_path):
    import json
    import shutil

    from infantroll.train import resume
    from infantroll.train.provenance import checkpoints

    config = make_config(9, steps=768, checkpoint_every=256).with_overrides(
        {**TINY, "ppo.noise_beta": 1.0, "ppo.intrinsic": "rnd"})
    full = train(config, tmp_path / "full", progress=False)
    cut = tmp_path / "cut"
    shutil.copytree(full, cut)
    (cut / "model.zip").unlink()
    for _, path in checkpoints(cut)[1:]:  # as if killed right after the first checkpoint
        for extra in path.parent.glob(path.stem + "*"):
            extra.unlink()
    meta = json.loads((cut / "meta.json").read_text())
    (cut / "meta.json").write_text(json.dumps({**meta, "status": "running"}))
    resume(cut, progress=False)
    assert json.loads((cut / "meta.json").read_text())["resumed_at"][-1]["exact"]
    for key, value in _weights(full).items():
        assert torch.equal(value, _weights(cut)[key]), key
    pd.testing.assert_frame_equal(
        pd.read_csv(full / "progress.csv").drop(columns=["fps", "wall_s"]),
        pd.read_csv(cut / "progress.csv").drop(columns=["fps", "wall_s"]))


@pytest.mark.parametrize("option", [{"ppo.noise_beta": 1.0}, {"ppo.use_sde": True}])
def test_the_safe_loader_rebuilds_exploration_policies_from_config(tmp_path, option):
    from infantroll.train.policy import load_policy_weights

    config = _config(steps=256, **option)
    run = train(config, tmp_path / "run", progress=False)
    policy = load_policy_weights(config, run / "model.zip")
    model = PPO.load(run / "model.zip", device="cpu")
    obs = np.random.default_rng(0).normal(size=(5, model.observation_space.shape[0]))
    np.testing.assert_array_equal(policy.predict(obs.astype(np.float32), deterministic=True)[0],
                                  model.predict(obs.astype(np.float32), deterministic=True)[0])
