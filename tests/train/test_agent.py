"""The PPO agent of ``make_agent``: optimiser and update settings beyond SB3's defaults."""

import numpy as np
from stable_baselines3 import PPO

from infantroll.train import load_config, make_agent, make_config, make_vec_env, train
from infantroll.train.run import load_policy_weights

TINY = {"ppo.n_steps": 128, "ppo.batch_size": 64, "env.max_steps": 60}


def _weights(run):
    model = PPO.load(run / "model.zip", device="cpu")
    return [p.detach().numpy() for p in model.policy.parameters()]


def _one_update(fused):
    cfg = make_config(9, preset="paper", seed=3, steps=256).with_overrides(
        {**TINY, "ppo.fused_adam": fused})
    model = make_agent(cfg, make_vec_env(cfg))
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(128)  # one rollout, one update (2 minibatches x 10 epochs)
    return model, before


def test_fused_adam_is_the_same_optimiser_up_to_rounding(tmp_path):
    (plain, start), (fused, _) = _one_update(False), _one_update(True)
    assert fused.policy.optimizer.defaults["fused"] is True
    assert not plain.policy.optimizer.defaults.get("fused")
    # SB3's own Adam setting is kept (any optimizer_kwargs would drop it otherwise).
    assert fused.policy.optimizer.defaults["eps"] == plain.policy.optimizer.defaults["eps"]
    # The same rollout (same initial weights and seeds), so only the optimiser differs:
    # after 20 Adam steps the two are apart by rounding alone, a tiny part of the update.
    total = 0.0
    for a, b, a0 in zip(plain.policy.parameters(), fused.policy.parameters(), start,
                        strict=True):
        a, b = a.detach(), b.detach()
        update, apart = float((a - a0).norm()), float((a - b).norm())
        assert apart < 1e-4 * update
        total += apart
    assert total > 0  # but not bit-identical, which is why `paper` keeps SB3's optimiser
    cfg = make_config(9, steps=256, checkpoint_every=10**6).with_overrides(
        {**TINY, "ppo.fused_adam": True})
    run = train(cfg, tmp_path / "fused", progress=False)
    assert PPO.load(run / "model.zip", device="cpu").policy.optimizer.defaults["fused"]
    policy = load_policy_weights(load_config(run / "config.toml"), run / "model.zip")
    for a, b in zip(_weights(run), policy.parameters(), strict=True):
        np.testing.assert_array_equal(a, b.detach().numpy())


def test_target_kl_is_sb3s_early_stop_and_off_by_default():
    cfg = make_config(9, steps=256).with_overrides(TINY)
    assert make_agent(cfg, make_vec_env(cfg)).target_kl is None
    tuned = cfg.with_overrides({"ppo.target_kl": 0.2})
    assert make_agent(tuned, make_vec_env(tuned)).target_kl == 0.2
