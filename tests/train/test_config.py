import inspect
from dataclasses import fields

import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.policies import ActorCriticPolicy

from infantroll.env import RollConfig
from infantroll.train import (
    PPO_PRESETS,
    TrainConfig,
    load_config,
    make_agent,
    make_config,
    make_vec_env,
    save_config,
)
from infantroll.train.config import (
    PRESET_VERSIONS,
    PPOConfig,
    SettingError,
    ppo_preset,
    preset_version,
    setting_paths,
    settings,
)


def _defaults(function):
    return {name: p.default for name, p in inspect.signature(function).parameters.items()
            if p.default is not inspect.Parameter.empty}


#: The paper (Appendix, training hyperparameters) selected lr 3e-4, SB3's own default, and
#: "for all other model hyperparameters we used the defaults from the Stable-Baselines3
#: implementation of PPO", on one environment. PPOConfig fields that are no argument of
#: SB3's PPO or policy, with the value that leaves SB3's algorithm as it is:
_SB3_AS_IS = {
    "n_envs": 1,  # one env, as the paper trained (SB3 wraps a single env in a VecEnv of one)
    "noise_beta": 0.0, "noise_schedule": "constant", "noise_beta_to": 0.0,  # white noise
    "intrinsic": "none",  # no curiosity bonus
    "fused_adam": False,  # SB3's Adam (no optimizer_kwargs)
    "lr_schedule": "constant",  # SB3 takes the number itself
}
#: Fields that say where and how fast the same numbers are computed, not which: CPU
#: ("auto" would take a GPU where one is present), torch threads, the batched env and the
#: lean passes (bit-identical: tests/env/test_batched.py, tests/train/test_lean.py), and
#: the RND weight, unused while ``intrinsic`` is "none"; and the physics backend of the
#: worlds (CPU MuJoCo by default; MuJoCo Warp is another simulator, not another learner).
_NOT_THE_ALGORITHM = {"device", "torch_threads", "vec_env", "lean_passes", "intrinsic_coef",
                      "backend", "warp_device"}


def test_paper_preset_is_sb3s_ppo_defaults():
    paper = PPO_PRESETS["paper"]
    ppo, policy = _defaults(PPO.__init__), _defaults(ActorCriticPolicy.__init__)
    unclassified = []
    for f in fields(paper):
        value = getattr(paper, f.name)
        if f.name in _NOT_THE_ALGORITHM:
            continue
        if f.name == "target_kl":  # 0 is how a config says SB3's None (no early stop)
            assert ppo["target_kl"] is None and value == 0
        elif f.name == "net_arch":  # SB3's None: two 64-unit layers for policy and value
            assert policy["net_arch"] is None and value == (64, 64)
        elif f.name in ppo:
            assert value == ppo[f.name], f.name
        elif f.name in policy:
            assert value == policy[f.name], f.name
        elif f.name in _SB3_AS_IS:
            assert value == _SB3_AS_IS[f.name], f.name
        else:
            unclassified.append(f.name)
    assert not unclassified, f"say how these fields relate to SB3's PPO: {unclassified}"


def _attribute(model, name):
    return getattr(model, name) if hasattr(model, name) else getattr(model, f"_{name}")


def test_paper_agent_is_sb3s_default_ppo():
    config = make_config(9, preset="paper", seed=5)
    vec_env = make_vec_env(config)  # nothing is stepped: the two agents can share it
    ours = make_agent(config, vec_env)
    sb3 = PPO("MlpPolicy", vec_env, seed=5, device=config.ppo.device)
    assert type(ours) is PPO and ours.n_envs == 1
    skip = {"policy", "env", "policy_kwargs", "tensorboard_log", "verbose", "seed", "device",
            "_init_setup_model"}
    for name in set(_defaults(PPO.__init__)) - skip:
        a, b = _attribute(ours, name), _attribute(sb3, name)
        if callable(a) and not isinstance(a, type):  # schedules: compare their values
            a, b = [a(x) for x in (1.0, 0.5, 0.0)], [b(x) for x in (1.0, 0.5, 0.0)]
        assert a == b, name
    assert repr(ours.policy) == repr(sb3.policy)  # layers, activations, distribution
    assert ours.policy.optimizer.defaults == sb3.policy.optimizer.defaults
    for a, b in zip(ours.policy.parameters(), sb3.policy.parameters(), strict=True):
        assert torch.equal(a, b)  # same seed, same construction: the same initial weights


def test_fast_collects_the_papers_rollout_per_update():
    assert PPO_PRESETS["fast"].rollout_size == PPO_PRESETS["paper"].rollout_size
    assert PPO_PRESETS["fast"].rollout_size == _defaults(PPO.__init__)["n_steps"]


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


@pytest.mark.parametrize(("key", "value", "message"), [
    ("env.alpha", "abc", "env.alpha='abc' is not allowed; expected a finite number"),
    ("ppo.learning_rate", "abc", "ppo.learning_rate='abc' is not allowed; expected a finite"),
    ("ppo.n_steps", "abc", "ppo.n_steps='abc' is not allowed; expected an integer"),
    ("env.hinge_noise", "abc", "env.hinge_noise='abc' is not allowed"),
    ("env.head_chest_contact", 1, "env.head_chest_contact=1 is not allowed; expected true"),
    ("ppo.net_arch", [0], "ppo.net_arch=[0] is not allowed; expected a non-empty list of "
                          "layer widths >= 1"),
    ("ppo.gamma", 1.5, "ppo.gamma=1.5 is not allowed; expected a number in [0, 1]"),
    ("ppo.lean_passes", "yes", "ppo.lean_passes='yes' is not allowed; expected true"),
])
def test_overrides_are_type_and_range_checked(key, value, message):
    with pytest.raises(ValueError) as err:
        make_config(9).with_overrides({key: value})
    assert str(err.value).startswith(message)


def test_an_unknown_key_lists_the_valid_ones():
    for key in ("foo.bar", "env", "ppo.net_arch.x"):
        with pytest.raises(ValueError, match=rf"unknown setting '{key}'; allowed: .*env\.alpha"):
            make_config(9).with_overrides({key: 1})


def test_set_preset_rebases_the_ppo_settings():
    fast = make_config(9).with_overrides({"preset": "fast"})
    assert fast.preset == "fast" and fast.ppo == PPO_PRESETS["fast"]
    tuned = make_config(9).with_overrides({"ppo.n_steps": 512, "preset": "fast"})
    assert tuned.ppo.n_steps == 512 and tuned.ppo.n_envs == PPO_PRESETS["fast"].n_envs
    with pytest.raises(ValueError, match=r"preset='turbo' is not allowed; expected one of "
                                         r"\['paper', 'fast'\]"):
        make_config(9).with_overrides({"preset": "turbo"})


def test_differences_name_the_dotted_keys():
    a = make_config(9)
    b = a.with_overrides({"total_timesteps": 5000, "env.alpha": 0.04})
    assert a.differences(b) == {"env.alpha": (0.02, 0.04), "total_timesteps": (1_000_000, 5000)}
    assert a.differences(a) == {}


def test_a_corrupt_config_names_its_file(tmp_path):
    path = tmp_path / "config.toml"
    path.write_text("seed = [\n")
    with pytest.raises(ValueError, match=rf"{path} is not valid TOML"):
        load_config(path)
    path.write_text("seed = 'x'\n")
    with pytest.raises(ValueError, match=rf"{path}: seed='x' is not allowed"):
        load_config(path)


def test_env_switches_are_settable_saved_and_off_by_default(tmp_path):
    from infantroll.env import RollConfig

    default = RollConfig()
    assert (default.motor_delay_ms, default.sensor_delay_ms, default.touch,
            default.incline_deg, default.incline_axis) == (0.0, 0.0, "off", 0.0, "lateral")
    cfg = make_config(9).with_overrides({"env.motor_delay_ms": 50, "env.sensor_delay_ms": 20,
                                         "env.touch": "segments", "env.incline_deg": 5,
                                         "env.incline_axis": "sagittal"})
    save_config(tmp_path / "config.toml", cfg)
    assert load_config(tmp_path / "config.toml") == cfg
    with pytest.raises(ValueError, match="touch"):
        make_config(9).with_overrides({"env.touch": "skin"})


def test_exploration_settings_round_trip_and_are_off_by_default(tmp_path):
    default = make_config(9).ppo
    assert not default.coloured_noise and not default.use_sde and default.intrinsic == "none"
    cfg = make_config(9).with_overrides({"ppo.noise_beta": 0.5, "ppo.noise_schedule": "linear",
                                         "ppo.noise_beta_to": 1.0, "ppo.intrinsic": "rnd",
                                         "ppo.intrinsic_coef": 0.5})
    save_config(tmp_path / "config.toml", cfg)
    loaded = load_config(tmp_path / "config.toml").ppo
    assert loaded == cfg.ppo and loaded.noise_beta_range == (0.5, 1.0)
    infant = make_config(9).with_overrides({"ppo.noise_schedule": "infant",
                                            "ppo.noise_beta": 1.5}).ppo
    assert infant.coloured_noise and infant.noise_beta_range == (0.69, 0.88)
    sde = make_config(9).with_overrides({"ppo.use_sde": True, "ppo.sde_sample_freq": 8}).ppo
    assert sde.use_sde and not sde.coloured_noise


@pytest.mark.parametrize("overrides, message", [
    ({"ppo.noise_beta": -0.1}, r"ppo.noise_beta=-0.1 is not allowed; expected a number in \[0, 2"),
    ({"ppo.noise_beta_to": 3}, r"ppo.noise_beta_to=3(.0)? is not allowed"),
    ({"ppo.noise_schedule": "cosine"}, r"ppo.noise_schedule='cosine' .* \['constant', 'linear'"),
    ({"ppo.use_sde": "yes"}, r"ppo.use_sde='yes' is not allowed; expected true or false"),
    ({"ppo.sde_sample_freq": -2}, r"ppo.sde_sample_freq=-2 is not allowed"),
    ({"ppo.sde_sample_freq": "x"}, r"ppo.sde_sample_freq=.x. is not allowed"),
    ({"ppo.use_sde": True, "ppo.noise_beta": 1.0}, r"cannot be combined with coloured noise"),
    ({"ppo.intrinsic": "icm"}, r"ppo.intrinsic='icm' is not allowed; expected one of \['none'"),
    ({"ppo.intrinsic_coef": -1.0}, r"ppo.intrinsic_coef=-1.0 is not allowed"),
])
def test_bad_exploration_values_name_the_value(overrides, message):
    with pytest.raises(ValueError, match=message):
        make_config(9).with_overrides(overrides)


def test_make_config_defaults_are_the_fields_defaults():
    assert make_config() == TrainConfig()
    assert make_config().env.body_age == RollConfig().body_age
    assert (make_config().total_timesteps, make_config().checkpoint_every) == (
        TrainConfig().total_timesteps, TrainConfig().checkpoint_every)


def test_every_setting_has_a_doc_and_a_dotted_path_that_with_overrides_takes():
    rows = settings()
    assert all(row.doc for row in rows), [row.path for row in rows if not row.doc]
    paths = setting_paths()
    assert len(paths) == len(set(paths)) and {"env.alpha", "ppo.noise_beta", "seed",
                                              "growth.body_from"} <= set(paths)
    for row in rows:
        if row.path.startswith("growth."):
            continue  # an age pair is set together (see test_growth)
        value = row.default if row.path != "preset" else "fast"
        assert make_config().with_overrides({row.path: value}) is not None


def test_literal_types_are_the_allowed_values():
    with pytest.raises(ValueError, match=r"ppo.vec_env='subproc' is not allowed; expected one "
                                         r"of \['batched', 'dummy'\]"):
        PPOConfig(vec_env="subproc")
    with pytest.raises(ValueError, match=r"ppo.lr_schedule='cosine'.*\['constant', 'linear'\]"):
        PPOConfig(lr_schedule="cosine")


def test_overriding_the_body_age_moves_an_actuation_age_that_follows_it():
    cfg = TrainConfig().with_overrides({"env.body_age": 6})
    assert (cfg.env.body_age, cfg.env.resolved_actuation_age) == (6.0, 6.0)
    assert cfg.to_dict() == make_config(6).to_dict()
    fixed = make_config(9, 3).with_overrides({"env.body_age": 6})
    assert fixed.env.resolved_actuation_age == 3.0


def test_unknown_keys_have_one_message_everywhere():
    for make in (lambda: TrainConfig.from_dict({"colour": 1}),
                 lambda: TrainConfig.from_dict({"env": {"colour": 1}}),
                 lambda: make_config().with_overrides({"colour": 1}),
                 lambda: RollConfig.from_dict({"colour": 1})):
        with pytest.raises(ValueError, match=r"^unknown setting '(env\.)?colour'; allowed: .*"
                                             r"env\.alpha"):
            make()


#: sha256 of each preset's settings (``asdict`` as sorted JSON) at each version. A preset
#: whose settings change needs a new version in ``PRESET_VERSIONS`` and its hash here
#: (and a CHANGELOG entry). A new field at a default that changes no run's numbers is
#: no new version: then the current version's hash is updated.
PRESET_HASHES = {
    ("paper", 1): "4c192cf967f1c93b98d99f9ac03092680bb528d9ea5891c97f55b230c118cfcd",
    ("fast", 3): "df4a8ec3fa4f0ae797c42126c9801c0ccbb553bbb25590fb0118735a4942d5fd",
}


@pytest.mark.parametrize("name", sorted(PRESET_VERSIONS))
def test_a_preset_whose_settings_change_gets_a_new_version(name):
    import hashlib
    import json
    from dataclasses import asdict

    settings = json.dumps(asdict(ppo_preset(name)), sort_keys=True)
    version = preset_version(name)
    assert (name, version) in PRESET_HASHES, f"record preset {name!r} version {version}'s hash"
    assert hashlib.sha256(settings.encode()).hexdigest() == PRESET_HASHES[name, version], (
        f"preset {name!r}'s settings changed: raise its version in PRESET_VERSIONS "
        "(train/config.py) and record the new hash here")


def test_every_preset_has_a_version_and_runs_record_it(tmp_path):
    import json

    from infantroll.train import prepare_run

    assert set(PRESET_VERSIONS) == set(PPO_PRESETS)
    assert preset_version("fast") == 3 and preset_version("paper") == 1
    with pytest.raises(SettingError, match="preset='slow'"):
        preset_version("slow")
    run = prepare_run(make_config(9, preset="fast", steps=256), tmp_path / "run")
    assert json.loads((run / "meta.json").read_text())["preset_version"] == 3


def test_a_task_override_brings_its_defaults_unless_given():
    from infantroll.train.config import TrainConfig

    lift = TrainConfig().with_overrides({"env.task": "head_lift"})
    assert (lift.env.start, lift.env.hold_s, lift.env.max_steps) == ("prone", 1.0, 500)
    sit = TrainConfig().with_overrides({"env.task": "sit", "env.max_steps": 2000})
    assert (sit.env.start, sit.env.hold_s, sit.env.max_steps) == ("seated", 10.0, 2000)
    assert sit.with_overrides({"env.alpha": 0.1}).env.max_steps == 2000  # the task stays
    with pytest.raises(ValueError, match="env.start='supine' is not allowed with env.task"):
        TrainConfig().with_overrides({"env.task": "head_lift", "env.start": "supine"})
