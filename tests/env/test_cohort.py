"""CohortWorlds: each model's worlds are exactly a BatchedRollEnv of its config, seeded alike."""

import numpy as np
import pytest

from infantroll.env.batched import BatchedRollEnv
from infantroll.env.cohort import CohortWorlds
from infantroll.env.config import RollConfig

# Two body ages in one cohort; short episodes so that resets happen within the test. With
# the same task, one step serves all worlds; with another task each env steps its own.
SAME_TASK = [RollConfig(body_age=9.0, max_steps=12), RollConfig(body_age=3.0, max_steps=12)]
CONFIGS = [RollConfig(body_age=9.0, max_steps=12), RollConfig(body_age=3.0, max_steps=9)]
SEEDS = [4, 11]


def _actions(rng, k, n, nu):
    return rng.uniform(-1.2, 1.2, (k, n, nu)).astype(np.float32)


def _assert_infos_equal(got, want):
    assert got.keys() == want.keys()
    for key in got:
        if key == "episode":  # the wall-clock time differs
            assert {k: v for k, v in got[key].items() if k != "t"} == \
                {k: v for k, v in want[key].items() if k != "t"}
        elif isinstance(got[key], np.ndarray):
            np.testing.assert_array_equal(got[key], want[key])
        else:
            assert got[key] == want[key], key


def _alone_beside(worlds, configs, n):
    """Each config's own BatchedRollEnv, seeded as ``worlds``; both reset and compared."""
    alone = [BatchedRollEnv(n, c) for c in configs]
    worlds.seed(SEEDS)
    for env, seed in zip(alone, SEEDS, strict=True):
        env.seed(seed)
    obs = worlds.reset()
    assert obs.shape == (len(configs), n, worlds.observation_space.shape[0])
    assert obs.dtype == np.float32
    for k, env in enumerate(alone):
        np.testing.assert_array_equal(obs[k], env.reset())
    return alone


def _step_alongside(worlds, alone, rng, steps):
    """Step ``worlds`` and each model's own env with the same actions, bit for bit.

    Returns the number of episodes that ended.
    """
    k_models, n = len(alone), alone[0].num_envs
    ends = 0
    for _ in range(steps):
        actions = _actions(rng, k_models, n, worlds.action_space.shape[0])
        obs, rewards, dones, infos = worlds.step(actions)
        assert rewards.shape == dones.shape == (k_models, n)
        for k, env in enumerate(alone):
            o, r, d, i = env.step(actions[k])
            np.testing.assert_array_equal(obs[k], o)
            np.testing.assert_array_equal(rewards[k], r)
            np.testing.assert_array_equal(dones[k], d)
            for got, want in zip(infos[k], i, strict=True):
                _assert_infos_equal(got, want)
        ends += int(dones.sum())
    return ends


def _assert_resumes_exactly(worlds, configs, n, rng):
    """From ``worlds``' saved state a fresh CohortWorlds steps on as ``worlds`` does."""
    nu = worlds.action_space.shape[0]
    state = worlds.get_state()
    later = [_actions(rng, len(configs), n, nu) for _ in range(8)]
    want = [worlds.step(a)[:3] for a in later]
    other = CohortWorlds(configs, n, threads=1)
    other.set_state(state)
    for a, expected in zip(later, want, strict=True):
        for got, exp in zip(other.step(a)[:3], expected, strict=True):
            np.testing.assert_array_equal(got, exp)
    other.close()


@pytest.mark.parametrize(("configs", "threads"), [(SAME_TASK, 1), (SAME_TASK, 2),
                                                 (CONFIGS, 2)])
def test_each_model_steps_as_its_own_batched_env_bit_for_bit(configs, threads):
    worlds = CohortWorlds(configs, 3, threads=threads)
    assert (worlds._shared is not None) == (configs is SAME_TASK)
    alone = _alone_beside(worlds, configs, 3)
    ends = _step_alongside(worlds, alone, np.random.default_rng(0), 25)
    assert ends >= 6  # both models' episodes ended and were reset at least once
    worlds.close()


@pytest.mark.parametrize("configs", [SAME_TASK, CONFIGS])
def test_state_round_trip_continues_exactly(configs):
    worlds = CohortWorlds(configs, 2, threads=2)
    worlds.seed(SEEDS)
    worlds.reset()
    rng = np.random.default_rng(1)
    nu = worlds.action_space.shape[0]
    for _ in range(7):
        worlds.step(_actions(rng, 2, 2, nu))
    _assert_resumes_exactly(worlds, configs, 2, rng)


def test_bad_input_is_refused_in_one_line():
    with pytest.raises(ValueError, match="incline_deg"):
        CohortWorlds([RollConfig(incline_deg=5.0)], 1)
    worlds = CohortWorlds(CONFIGS[:1], 1, threads=1)
    with pytest.raises(ValueError, match="expected"):
        worlds.step(np.zeros((2, 1, worlds.action_space.shape[0])))


@pytest.mark.parametrize("task", ["head_lift", "sit"])
def test_milestone_tasks_step_as_their_batched_envs_bit_for_bit(task):
    start = {"head_lift": "prone", "sit": "seated"}[task]
    configs = [RollConfig(body_age=9.0, task=task, start=start, hold_s=0.05, max_steps=20,
                          head_lift_deg=5.0),
               RollConfig(body_age=3.0, task=task, start=start, hold_s=0.05, max_steps=20,
                          head_lift_deg=5.0)]
    worlds = CohortWorlds(configs, 2, threads=2)
    assert worlds._shared is not None  # one task step over both models' worlds
    alone = _alone_beside(worlds, configs, 2)
    assert _step_alongside(worlds, alone, np.random.default_rng(1), 30) >= 4
    worlds.close()


#: MuJoCo's native delay buffers and touch sensors; two body ages each, one task step.
NATIVE = {
    "motor": {"motor_delay_ms": 10.0},
    "sensor": {"sensor_delay_ms": 15.0},
    "motor+sensor": {"motor_delay_ms": 10.0, "sensor_delay_ms": 10.0},
    "touch": {"touch": "segments"},
}


@pytest.mark.parametrize("name", sorted(NATIVE))
def test_native_switches_step_as_their_batched_envs_and_resume_exactly(name):
    configs = [RollConfig(body_age=age, max_steps=12, **NATIVE[name]) for age in (9.0, 3.0)]
    worlds = CohortWorlds(configs, 2, threads=2)
    assert worlds._shared is not None
    sensed = [share.every_substep for shares in worlds._plan for share in shares]
    assert sensed == [name in ("sensor", "motor+sensor")] * len(sensed)  # as RollEnv
    alone = _alone_beside(worlds, configs, 2)
    rng, nu = np.random.default_rng(2), worlds.action_space.shape[0]
    assert _step_alongside(worlds, alone, rng, 30) >= 4
    for _ in range(5):  # mid-episode: the delay buffers hold past samples
        worlds.step(_actions(rng, 2, 2, nu))
    _assert_resumes_exactly(worlds, configs, 2, rng)
    worlds.close()
