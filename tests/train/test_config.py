import pytest

from infantroll.train import PPO_PRESETS, TrainConfig, load_config, make_config, save_config


def test_presets():
    assert PPO_PRESETS["paper"].rollout_size == 2048 == PPO_PRESETS["fast"].rollout_size
    assert PPO_PRESETS["paper"].learning_rate == 3e-4 and PPO_PRESETS["paper"].batch_size == 64
    assert PPO_PRESETS["fast"].n_envs > 1 and PPO_PRESETS["fast"].batch_size > 64


def test_toml_round_trip(tmp_path):
    cfg = make_config(6, 3, preset="fast", seed=4, steps=5000, alpha=0.04, start="prone")
    save_config(tmp_path / "config.toml", cfg)
    loaded = load_config(tmp_path / "config.toml")
    assert loaded.to_dict() == cfg.to_dict()
    assert loaded.env.resolved_actuation_age == 3 and loaded.env.alpha == 0.04


def test_overrides_and_unknown_keys():
    cfg = make_config(9).with_overrides({"env.alpha": 0.06, "ppo.learning_rate": 1e-4})
    assert cfg.env.alpha == 0.06 and cfg.ppo.learning_rate == 1e-4
    with pytest.raises(ValueError, match="env.nope"):
        make_config(9).with_overrides({"env.nope": 1})
    with pytest.raises(ValueError, match="colour"):
        TrainConfig.from_dict({"colour": "red"})
    with pytest.raises(ValueError, match="ppo.momentum"):
        TrainConfig.from_dict({"ppo": {"momentum": 0.9}})


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"steps": 0}, "steps"), ({"steps": -5}, "steps"), ({"preset": "turbo"}, "preset"),
    ({"seed": -1}, "seed"), ({"checkpoint_every": 0}, "checkpoint_every"),
])
def test_bad_values_raise(kwargs, name):
    with pytest.raises(ValueError, match=name):
        make_config(9, **kwargs)


def test_batch_must_divide_rollout():
    with pytest.raises(ValueError, match="batch_size"):
        make_config(9).with_overrides({"ppo.batch_size": 300})
