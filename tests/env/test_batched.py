import mujoco
import numpy as np
import pytest
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import DummyVecEnv

from infantroll.env import RollConfig, RollEnv
from infantroll.env.batched import BatchedRollEnv, WorldArrays, batched_support
from infantroll.env.task import STATE_SPEC

# Short episodes so that resets (success, truncation) happen within a few hundred steps.
CONFIG = RollConfig(max_steps=40, success_rho=0.006, side_lying_rho=0.003)
N = 3


def _actions(rng, steps):
    acts = rng.uniform(-1.3, 1.3, (steps, N, 46)).astype(np.float32)  # beyond the limits too
    acts[::7] = 1.0  # bang-bang steps roll the body enough to reach success_rho
    acts[23, 1, 5] = np.nan  # a poisoned action: the episode ends as diverged
    return acts


def _dummy(config=CONFIG):
    return DummyVecEnv([lambda: Monitor(RollEnv(**config.to_dict()))] * N)


#: The info keys of an ended episode that RollEnv and the batched env must agree on.
END_KEYS = ("TimeLimit.truncated", "is_success", "diverged")


def _step_both(ref, env, action, keys=END_KEYS):
    """One step of the RollEnv reference and the batched env, compared bit for bit.

    Returns the reference's infos of the episodes that ended in this step.
    """
    o1, r1, d1, i1 = ref.step(action)
    o2, r2, d2, i2 = env.step(action)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    assert r1.dtype == r2.dtype and o1.dtype == o2.dtype
    np.testing.assert_array_equal(d1, d2)
    ended = []
    for a, b in zip(i1, i2, strict=True):
        if "terminal_observation" not in a:
            assert b == {}  # minimal infos between episode ends
            continue
        np.testing.assert_array_equal(a["terminal_observation"], b["terminal_observation"])
        for key in keys:
            assert a[key] == b[key], key
        assert (a["episode"]["r"], a["episode"]["l"]) == (b["episode"]["r"],
                                                          b["episode"]["l"])
        ended.append(a)
    return ended


def test_same_seeds_and_actions_give_identical_outputs_across_resets():
    ref, env = _dummy(), BatchedRollEnv(N, CONFIG)
    ref.seed(11)
    env.seed(11)
    np.testing.assert_array_equal(ref.reset(), env.reset())
    ends = {"success": 0, "truncated": 0, "diverged": 0}
    for action in _actions(np.random.default_rng(0), 150):
        for a in _step_both(ref, env, action):
            ends["success" if a["is_success"] else
                 "diverged" if a["diverged"] else "truncated"] += 1
    assert all(ends.values()), ends  # both kinds of episode end were hit


def test_state_round_trip_continues_identically():
    env = BatchedRollEnv(N, CONFIG)
    env.seed(3)
    env.reset()
    acts = _actions(np.random.default_rng(1), 90)
    for action in acts[:50]:
        env.step(action)
    state = env.get_state()
    for value in state.values():  # plain data only: no pickles needed to store it
        assert isinstance(value, int | float | str | np.ndarray)
        assert not isinstance(value, np.ndarray) or value.dtype != object
    first = [env.step(a)[:3] for a in acts[50:]]
    other = BatchedRollEnv(N, CONFIG)
    other.set_state(state)
    again = [other.step(a)[:3] for a in acts[50:]]
    for x, y in zip(first, again, strict=True):
        for a, b in zip(x, y, strict=True):
            np.testing.assert_array_equal(a, b)


def test_set_ages_ends_every_episode_and_rebuilds_after_the_next_step():
    env = BatchedRollEnv(2, CONFIG)
    spaces = (env.observation_space, env.action_space)
    env.seed(0)
    env.reset()
    mass = env.model.body_subtreemass[1]
    env.set_ages(3.0, 1.0)
    assert env.model.body_subtreemass[1] == mass  # nothing changes before the next step
    obs, _, dones, infos = env.step(np.zeros((2, 46), dtype=np.float32))
    assert dones.all() and all(i["TimeLimit.truncated"] for i in infos)
    assert all(i["body_age"] == 9.0 for i in infos)  # the episodes that ended: old body
    assert env.model.body_subtreemass[1] < mass
    assert (env.config.body_age, env.config.resolved_actuation_age) == (3.0, 1.0)
    assert (env.observation_space, env.action_space) == spaces
    assert obs.shape == (2, spaces[0].shape[0])
    fresh = RollEnv(**RollConfig(**{**CONFIG.to_dict(), "body_age": 3.0,
                                    "actuation_age": 1.0}).to_dict())
    np.testing.assert_array_equal(env.model.actuator_gear, fresh.model.actuator_gear)
    env.set_ages(3.0, 1.0)  # the same ages: nothing pending
    assert not env.step(np.zeros((2, 46), dtype=np.float32))[2].any()
    env.set_ages(6.0, 6.0)  # an explicit reset applies them too
    env.reset()
    assert env.config.body_age == 6.0
    with pytest.raises(ValueError, match="body_age"):
        env.set_ages(99.0)


def test_unknown_switches_are_refused():
    assert batched_support(CONFIG) is None
    assert "env.incline_deg" in batched_support(RollConfig(incline_deg=5.0))
    with pytest.raises(ValueError, match="env.incline_deg"):
        BatchedRollEnv(1, RollConfig(incline_deg=5.0))
    with pytest.raises(ValueError, match="n_envs"):
        BatchedRollEnv(0, CONFIG)


def test_shared_arrays_hold_the_env_state_and_step_it_as_before():
    """BatchedRollEnv.share: the env keeps its per-world arrays in a caller's batch (as
    CohortWorlds does), with its current values, and steps exactly as an unshared env."""
    alone, shared = BatchedRollEnv(3, CONFIG), BatchedRollEnv(3, CONFIG)
    for env in (alone, shared):
        env.seed(7)
        env.reset()
    batch = WorldArrays.stack([shared.arrays, BatchedRollEnv(3, CONFIG).arrays])
    shared.share(batch.row(0))
    np.testing.assert_array_equal(batch.obs[0], alone.arrays.obs)
    rng = np.random.default_rng(1)
    for _ in range(5):
        actions = rng.uniform(-1, 1, (3, alone.model.nu)).astype(np.float32)
        want, got = alone.step(actions), shared.step(actions)
        for w, g in zip(want[:3], got[:3], strict=True):
            np.testing.assert_array_equal(g, w)
    assert np.shares_memory(shared.arrays.rho, batch.rho)
    np.testing.assert_array_equal(batch.steps[0], alone.arrays.steps)
    np.testing.assert_array_equal(batch.episode_return[0], alone.arrays.episode_return)
    with pytest.raises(ValueError, match=r"shared ctrl is float64 \(2, "):
        shared.share(WorldArrays.zeros(2, alone.model.nu, alone.observation_space.shape[0]))


#: Milestone tasks set up so that short runs hit every kind of episode end they have.
TASK_CONFIGS = {
    "head_lift": RollConfig(task="head_lift", start="prone", head_lift_deg=5.0, hold_s=0.05,
                            max_steps=40),
    "sit": RollConfig(task="sit", start="seated", hold_s=0.7, max_steps=75),
}
#: Steps of each task's run, and every how many steps it acts (zero commands between).
TASK_RUNS = {"head_lift": (160, 3), "sit": (240, 1)}


@pytest.mark.parametrize("task", sorted(TASK_CONFIGS))
def test_every_task_gives_rollenvs_outputs_bit_for_bit(task):
    config = TASK_CONFIGS[task]
    ref, env = _dummy(config), BatchedRollEnv(N, config)
    ref.seed(5)
    env.seed(5)
    np.testing.assert_array_equal(ref.reset(), env.reset())
    ends = {"success": 0, "truncated": 0, "fell": 0}
    rng = np.random.default_rng(2)
    steps, every = TASK_RUNS[task]
    for step in range(steps):
        action = rng.uniform(-1.0, 1.0, (N, 46)).astype(np.float32) * (step % every == 0)
        for a in _step_both(ref, env, action):
            ends["success" if a["is_success"] else "truncated" if a["TimeLimit.truncated"]
                 else "fell"] += 1
    expected = {"success", "truncated"} | ({"fell"} if task == "sit" else set())
    assert {k for k, v in ends.items() if v} == expected, ends


def test_hold_counter_is_part_of_the_state_and_defaults_to_zero():
    config = TASK_CONFIGS["sit"]
    env = BatchedRollEnv(N, config)
    env.seed(1)
    env.reset()
    zero = np.zeros((N, 46), np.float32)
    for _ in range(12):  # mid-hold: the seated bodies are still upright
        env.step(zero)
    state = env.get_state()
    assert (state["hold"] > 0).all()
    first = [env.step(zero)[:3] for _ in range(40)]
    other = BatchedRollEnv(N, config)
    other.set_state(state)
    for expected in first:
        for a, b in zip(expected, other.step(zero)[:3], strict=True):
            np.testing.assert_array_equal(a, b)
    old = dict(state)
    del old["hold"]
    other.set_state(old)
    assert (other.arrays.hold == 0).all()


#: MuJoCo's native delay buffers and touch sensors, each alone and both delays together.
#: A sensor delay of 15 ms, not a whole number of 10 ms control steps, reads the sample of
#: an inner physics substep (evaluated there, as RollEnv does: ``every_substep``).
SWITCHES = {
    "motor": {"motor_delay_ms": 10.0},
    "sensor": {"sensor_delay_ms": 10.0},
    "sensor-15": {"sensor_delay_ms": 15.0},
    "motor+sensor": {"motor_delay_ms": 10.0, "sensor_delay_ms": 10.0},
    "touch": {"touch": "segments"},
}


def _switched(name):
    return RollConfig(**{**CONFIG.to_dict(), **SWITCHES[name]})


@pytest.mark.parametrize("name", sorted(SWITCHES))
def test_native_switches_give_rollenvs_outputs_bit_for_bit(name):
    """Observations, rewards, dones, end-of-episode infos and resets over several episodes
    of every kind of end; and each world's MuJoCo state (delay buffers included) equals
    its RollEnv's at the end."""
    config = _switched(name)
    assert batched_support(config) is None
    ref, env = _dummy(config), BatchedRollEnv(N, config)
    assert env.observation_space == ref.observation_space
    assert env.every_substep == name.startswith(("sensor", "motor+sensor"))  # as RollEnv
    ref.seed(13)
    env.seed(13)
    np.testing.assert_array_equal(ref.reset(), env.reset())
    ends = {"success": 0, "truncated": 0, "diverged": 0}
    for action in _actions(np.random.default_rng(4), 150):
        for a in _step_both(ref, env, action, (*END_KEYS, "body_age", "actuation_age")):
            ends["success" if a["is_success"] else
                 "diverged" if a["diverged"] else "truncated"] += 1
    assert all(ends.values()), ends
    mj_state = env.get_state()["mj_state"]
    for i, world in enumerate(ref.envs):
        np.testing.assert_array_equal(mj_state[i], world.unwrapped.get_state()["physics"])


@pytest.mark.parametrize("name", ["motor", "sensor-15", "motor+sensor"])
def test_delay_buffers_are_in_the_state_and_a_fresh_env_continues_exactly(name):
    """The delay buffers (``mjSTATE_HISTORY``) are part of the saved state: a fresh env
    (empty buffers) given a mid-episode state continues bit for bit, as RollEnv does."""
    config = _switched(name)
    env = BatchedRollEnv(N, config)
    assert mujoco.mj_stateSize(env.model, mujoco.mjtState.mjSTATE_HISTORY) > 0
    assert STATE_SPEC & int(mujoco.mjtState.mjSTATE_HISTORY)
    env.seed(3)
    env.reset()
    acts = _actions(np.random.default_rng(1), 60)
    for action in acts[:25]:  # mid-episode (max_steps=40), buffers full of past samples
        env.step(action)
    state = env.get_state()
    singles = []
    for i in range(N):  # each world's RollEnv restored from the batched state
        single = RollEnv(**config.to_dict())
        saved = single.get_state()
        single.set_state({**saved, "physics": state["mj_state"][i], "ctrl": state["ctrl"][i],
                          "steps": int(state["steps"][i]), "rho": float(state["rho"][i])})
        singles.append(single)
    first = [env.step(a)[:3] for a in acts[25:]]
    other = BatchedRollEnv(N, config)
    other.set_state(state)
    for action, want in zip(acts[25:], first, strict=True):
        got = other.step(action)[:3]
        for a, b in zip(want, got, strict=True):
            np.testing.assert_array_equal(a, b)
    for action, (obs, reward, done) in zip(acts[25:], first, strict=True):
        for i, single in enumerate(singles):  # RollEnv agrees until its episode ends
            if single is None:
                continue
            o, r, terminated, truncated, _ = single.step(action[i])
            if terminated or truncated:
                assert done[i]
                singles[i] = None
                continue
            np.testing.assert_array_equal(o, obs[i])
            assert np.float32(r) == reward[i]
