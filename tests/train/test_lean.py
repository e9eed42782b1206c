import numpy as np
import pytest
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

from infantroll.train import make_agent, make_config, make_vec_env
from infantroll.train.lean import install, unsupported

TINY = {"ppo.n_steps": 64, "ppo.batch_size": 32, "ppo.n_epochs": 2, "env.max_steps": 60,
        "ppo.n_envs": 2}


pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _agent(seed=0, **over):
    config = make_config(9, seed=seed, steps=256).with_overrides({**TINY, **over})
    return make_agent(config, make_vec_env(config))


def _obs(policy, rows, seed=0):
    dim = policy.observation_space.shape[0]
    return torch.as_tensor(np.random.default_rng(seed).normal(size=(rows, dim)))


def _perturbed(policy):
    # Away from SB3's init (log_std = 0, zero biases), so every term of the formulas counts.
    with torch.no_grad():
        for i, p in enumerate(policy.parameters()):
            p.add_(0.1 * torch.randn(p.shape, generator=torch.Generator().manual_seed(i)))
    return policy


def test_plain_mlp_policy_is_served_and_exploration_policies_are_not():
    assert unsupported(_agent().policy) is None
    assert unsupported(_agent(**{"ppo.use_sde": True}).policy) is not None
    assert "plain ActorCriticPolicy" in unsupported(_agent(**{"ppo.noise_beta": 1.0}).policy)
    coloured = _agent(**{"ppo.noise_beta": 1.0}).policy
    assert install(coloured) is False
    assert "forward" not in vars(coloured)


@pytest.mark.parametrize("rows", [1, 8, 256])
def test_forward_gives_sb3s_actions_values_and_log_probs_bit_for_bit(rows):
    policy = _perturbed(_agent().policy)
    obs = _obs(policy, rows)
    torch.manual_seed(5)
    with torch.no_grad():
        want = ActorCriticPolicy.forward(policy, obs)
    assert install(policy)
    torch.manual_seed(5)
    with torch.no_grad():
        got = policy(obs)
    for a, b in zip(want, got, strict=True):
        assert a.shape == b.shape and a.dtype == b.dtype
        assert torch.equal(a, b)
    # Deterministic actions (evaluation) go to SB3's own method.
    with torch.no_grad():
        assert torch.equal(policy(obs, deterministic=True)[0],
                           ActorCriticPolicy.forward(policy, obs, deterministic=True)[0])


def _grads(policy, obs, actions, method):
    policy.zero_grad()
    values, log_prob, entropy = method(obs, actions)
    # PPO's loss shape: every output reaches the weights.
    loss = -(torch.exp(log_prob - log_prob.detach()) * obs[:, 0].float()).mean() \
        - 0.01 * entropy.mean() + 0.5 * (values.flatten() - 1.0).pow(2).mean()
    loss.backward()
    return (values, log_prob, entropy), [p.grad.clone() for p in policy.parameters()]


def test_evaluate_actions_gives_sb3s_outputs_and_gradients_bit_for_bit():
    policy = _perturbed(_agent().policy)
    obs = _obs(policy, 64)
    actions = torch.as_tensor(np.random.default_rng(1).normal(
        size=(64, policy.action_space.shape[0])), dtype=torch.float32)
    want = _grads(policy, obs, actions,
                  lambda o, a: ActorCriticPolicy.evaluate_actions(policy, o, a))
    assert install(policy)
    got = _grads(policy, obs, actions, policy.evaluate_actions)
    for a, b in zip(want[0], got[0], strict=True):
        assert torch.equal(a, b)
    assert all(torch.equal(a, b) for a, b in zip(want[1], got[1], strict=True))


def test_training_with_the_lean_passes_is_bit_identical_to_sb3():
    weights = []
    for lean in (False, True):
        agent = _agent(seed=3)
        if lean:
            assert install(agent.policy)
        agent.learn(256)  # two rollouts, two updates
        weights.append(agent.policy.state_dict())
    assert weights[0].keys() == weights[1].keys()
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])


def test_install_is_idempotent_and_follows_loaded_weights():
    source, target = _perturbed(_agent(seed=1).policy), _agent(seed=2).policy
    assert install(target) and install(target)
    target.load_state_dict(source.state_dict())  # in place, as SB3's loader does
    obs = _obs(source, 4)
    torch.manual_seed(0)
    with torch.no_grad():
        want = ActorCriticPolicy.forward(source, obs)
    torch.manual_seed(0)
    with torch.no_grad():
        got = target(obs)
    assert all(torch.equal(a, b) for a, b in zip(want, got, strict=True))


def test_install_refuses_passes_that_disagree_with_sb3_and_keeps_the_rng(monkeypatch):
    import infantroll.train.lean as lean

    policy = _agent().policy
    torch.manual_seed(11)
    before = torch.get_rng_state()
    monkeypatch.setattr(lean, "_ENTROPY_CONST", lean._ENTROPY_CONST + 1e-6)
    with pytest.warns(UserWarning, match="differ from this SB3"):
        assert install(policy) is False
    assert "forward" not in vars(policy) and "evaluate_actions" not in vars(policy)
    assert torch.equal(torch.get_rng_state(), before)
    monkeypatch.undo()
    assert install(policy)
    assert torch.equal(torch.get_rng_state(), before)


@pytest.mark.parametrize("preset", ["paper", "fast"])  # fast: fused Adam and the KL stop
def test_a_run_with_lean_passes_equals_one_without(tmp_path, preset):
    import zipfile

    import pandas as pd

    from infantroll.train import train

    weights, logs = [], []
    for lean in (True, False):
        config = make_config(9, preset=preset, seed=4, steps=256).with_overrides(
            {**TINY, "ppo.lean_passes": lean})
        run = train(config, tmp_path / str(lean), progress=False)
        with zipfile.ZipFile(run / "model.zip") as archive:
            weights.append(torch.load(archive.open("policy.pth"), weights_only=True))
        logs.append(pd.read_csv(run / "progress.csv").drop(columns=["fps", "wall_s"]))
    assert all(torch.equal(weights[0][k], weights[1][k]) for k in weights[0])
    pd.testing.assert_frame_equal(logs[0], logs[1])
