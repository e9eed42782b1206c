"""The PPO agent of ``make_agent``: optimiser and update settings beyond SB3's defaults."""

import numpy as np
from stable_baselines3 import PPO

from infantroll.train import load_config, make_agent, make_config, make_vec_env, train
from infantroll.train.agent import policy_kwargs
from infantroll.train.policy import load_policy_weights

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


def test_log_std_init_sets_the_initial_std_and_default_passes_nothing():
    cfg = make_config(9, steps=256).with_overrides(TINY)
    assert "log_std_init" not in policy_kwargs(cfg)  # `paper`: SB3's own policy, untouched
    assert np.all(make_agent(cfg, make_vec_env(cfg)).policy.log_std.detach().numpy() == 0)
    for extra in ({}, {"ppo.noise_beta": 1.0}, {"ppo.use_sde": True}):
        tuned = cfg.with_overrides({**extra, "ppo.log_std_init": -0.5})
        log_std = make_agent(tuned, make_vec_env(tuned)).policy.log_std.detach().numpy()
        np.testing.assert_allclose(log_std, -0.5)


def test_linear_lr_schedule_falls_to_zero_and_constant_is_sb3s_number(tmp_path):
    cfg = make_config(9, steps=256).with_overrides(TINY)
    plain = make_agent(cfg, make_vec_env(cfg))
    assert plain.learning_rate == cfg.ppo.learning_rate  # `paper`: SB3 gets the number
    tuned = cfg.with_overrides({"ppo.lr_schedule": "linear"})
    model = make_agent(tuned, make_vec_env(tuned))
    lr = tuned.ppo.learning_rate
    assert [model.lr_schedule(x) for x in (1.0, 0.5, 0.0, -0.01)] == [lr, lr / 2, 0.0, 0.0]
    run = train(tuned.with_overrides({"checkpoint_every": 10**6}), tmp_path / "lin",
                progress=False)
    optimiser = PPO.load(run / "model.zip", device="cpu").policy.optimizer
    # SB3 sets the rate from the timesteps done before each update: the updates of this
    # 2-rollout run are at progress 0.5 and 0, so the last one has a rate of 0.
    assert optimiser.param_groups[0]["lr"] == 0.0
