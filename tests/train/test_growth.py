"""Growth during training: schedule, config, env rebuild, logged ages, resume."""

import numpy as np
import pandas as pd
import pytest

from infantroll.env import RollEnv
from infantroll.runfolder import TRAIN_EPISODES_FILE
from infantroll.train import GrowthConfig, load_config, make_config, resume, save_config, train
from infantroll.train.run import prepare_run

TINY = {"ppo.n_steps": 256, "ppo.batch_size": 64, "env.max_steps": 40}


def test_schedule_moves_in_equal_steps_and_ends_exactly_at_the_final_age():
    g = make_config(9, growth=GrowthConfig(body_from=3, body_to=9)).growth
    ages = [g.ages_at(t, 24_000)[0] for t in range(0, 24_001, 100)]
    assert ages[0] == 3.0 and ages[-1] == 9.0
    steps = np.diff(sorted(set(ages)))
    np.testing.assert_allclose(steps, 0.25)
    assert g.ages_at(12_000, 24_000) == (6.0, 6.0)  # actuation follows the body
    held = GrowthConfig(body_from=3, body_to=9, actuation_from=9, actuation_to=9,
                        until_timesteps=1000, step_months=1.0)
    assert held.ages_at(500, 10**6) == (6.0, 9.0) and held.ages_at(5000, 10**6) == (9.0, 9.0)


def test_growth_config_round_trip_set_and_final_env_ages(tmp_path):
    cfg = make_config(6).with_overrides({"growth.body_from": 3, "growth.body_to": 9,
                                         "growth.step_months": 0.5})
    assert (cfg.env.body_age, cfg.env.resolved_actuation_age) == (9.0, 9.0)  # evaluation age
    save_config(tmp_path / "config.toml", cfg)
    assert load_config(tmp_path / "config.toml") == cfg
    assert not make_config(9).growth.enabled
    assert load_config(tmp_path / "config.toml").growth.step_months == 0.5


@pytest.mark.parametrize(("values", "name"), [
    ({"body_from": 3}, "body_to"), ({"body_from": 3, "body_to": 40}, "body_to"),
    ({"body_from": 3, "body_to": 9, "step_months": 0}, "step_months"),
    ({"body_from": 3, "body_to": 9, "until_timesteps": -1}, "until_timesteps"),
])
def test_bad_growth_values(values, name):
    with pytest.raises(ValueError, match=f"growth.{name}"):
        GrowthConfig(**values)


def test_set_ages_takes_effect_at_the_next_reset_with_identical_spaces():
    env = RollEnv(body_age=3)
    env.reset(seed=0)
    mass3 = float(env.model.body_subtreemass[1])
    spaces = (env.observation_space, env.action_space)
    env.set_ages(9, 6)
    env.step(np.zeros(46, np.float32))
    assert env.model.body_subtreemass[1] == mass3  # not before the reset
    obs, info = env.reset(seed=0)
    assert env.model.body_subtreemass[1] > mass3 + 2  # 6.52 -> 8.96 kg
    assert (info["body_age"], info["actuation_age"]) == (9.0, 6.0)
    assert (env.observation_space, env.action_space) == spaces
    assert obs.shape == spaces[0].shape and env.rebuild_s > 0
    same = RollEnv(body_age=9, actuation_age=6)
    np.testing.assert_array_equal(obs, same.reset(seed=0)[0])  # as if built at that age


@pytest.mark.parametrize("vec_env", ["batched", "dummy"])
@pytest.mark.slow
def test_growth_run_logs_every_episode_age_and_resumes_at_the_right_age(tmp_path, vec_env):
    growth = GrowthConfig(body_from=3, body_to=9, until_timesteps=1024, step_months=1.0)
    cfg = make_config(9, steps=1536, checkpoint_every=768,
                      growth=growth).with_overrides({**TINY, "ppo.vec_env": vec_env})
    run = train(cfg, tmp_path / "grow", progress=False)
    episodes = pd.read_csv(run / TRAIN_EPISODES_FILE)
    assert episodes["body_age"].iloc[0] == 3.0 and episodes["body_age"].iloc[-1] == 9.0
    assert episodes["body_age"].is_monotonic_increasing
    assert set(episodes["body_age"]) <= {3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0}
    progress = pd.read_csv(run / "progress.csv")
    assert progress["body_age"].iloc[0] < progress["body_age"].iloc[-1] == 9.0
    # A run interrupted after its checkpoint at 768 steps resumes at that step's ages:
    # copied with its exact-resume state, it logs the very same later episodes.
    again = prepare_run(cfg, tmp_path / "again")
    from infantroll.runfolder import CHECKPOINT_DIR

    (again / CHECKPOINT_DIR).mkdir()
    for path in (run / CHECKPOINT_DIR).glob("step_000000768*"):
        (again / CHECKPOINT_DIR / path.name).write_bytes(path.read_bytes())
    resume(again, progress=False, trust=True)
    resumed = pd.read_csv(again / TRAIN_EPISODES_FILE)
    later = episodes[episodes["timesteps"] > 768].reset_index(drop=True)
    pd.testing.assert_frame_equal(resumed[["timesteps", "env", "body_age", "actuation_age"]],
                                  later[["timesteps", "env", "body_age", "actuation_age"]])
    # RollEnvs switch at their own resets; the batched env (one shared model) at rollout
    # boundaries, so the episode ending just after 768 ran on the ages asked for at 512.
    asked_at = 700 if vec_env == "dummy" else 768 - 256
    assert resumed["body_age"].iloc[0] >= growth.resolved(cfg.env).ages_at(asked_at, 1536)[0]


class _SharedModelVecEnv:
    """Stands in for a batched VecEnv with its own set_ages (one shared MjModel)."""

    def __init__(self):
        self.calls = []

    def set_ages(self, body, actuation):
        self.calls.append((body, actuation))

    def env_method(self, *args, **kwargs):
        raise AssertionError("a vec env with its own set_ages must not be called per env")


class _PerEnvVecEnv:
    def __init__(self):
        self.calls = []

    def env_method(self, name, *args):
        self.calls.append((name, *args))


def test_callback_uses_the_vec_envs_own_set_ages_only_at_rollout_boundaries():
    from infantroll.train.growth import GrowthCallback, owns_set_ages

    growth = GrowthConfig(body_from=3, body_to=9, until_timesteps=600, step_months=1.0)
    growth = growth.resolved(make_config(9).env)
    batched, per_env = _SharedModelVecEnv(), _PerEnvVecEnv()
    assert owns_set_ages(batched) and not owns_set_ages(per_env)
    for vec_env in (batched, per_env):
        cb = GrowthCallback(growth, 600)
        logger = type("Logger", (), {"record": lambda *a, **k: None})()
        cb.model = type("Model", (), {"get_env": lambda self, e=vec_env: e,
                                      "logger": logger})()
        cb.apply(vec_env, 0)
        for t in (100, 200, 300):
            cb.num_timesteps = t
            cb._on_step()
        cb._on_rollout_end()
    assert batched.calls == [(3.0, 3.0), (6.0, 6.0)]  # start, then the rollout boundary
    assert per_env.calls == [("set_ages", 3.0, 3.0), ("set_ages", 4.0, 4.0),
                             ("set_ages", 5.0, 5.0), ("set_ages", 6.0, 6.0)]


def test_env_state_carries_its_ages_for_an_exact_resume():
    grown = RollEnv(body_age=9, motor_delay_ms=20)
    grown.set_ages(4, 4)
    grown.reset(seed=3)
    for _ in range(5):
        grown.step(np.full(46, 0.3, np.float32))
    grown.set_ages(5, 5)  # pending: takes effect at the next reset
    state = grown.get_state()
    fresh = RollEnv(body_age=9, motor_delay_ms=20)
    fresh.set_state(state)
    assert (fresh.config.body_age, fresh.model.body_subtreemass[1]) == (
        4.0, grown.model.body_subtreemass[1])
    a = grown.step(np.full(46, -0.2, np.float32))[0]
    b = fresh.step(np.full(46, -0.2, np.float32))[0]
    np.testing.assert_array_equal(a, b)  # delay buffers restored too
    assert fresh.reset(seed=4)[1]["body_age"] == 5.0
