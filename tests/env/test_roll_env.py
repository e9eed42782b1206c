import warnings

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import infantroll  # noqa: F401  (registers the env)
from infantroll.body.pose import posture_quat
from infantroll.env import ENV_ID, RollEnv

#: The checkers' advice that the paper's spaces do not follow, on purpose: the action
#: space is the actuators' asymmetric force range (gymnasium and SB3 advise [-1, 1]) and
#: the observations are unbounded (gymnasium advises finite bounds). Messages start with
#: gymnasium's coloured "WARN:" prefix, hence the leading ".*".
CHECKER_ADVICE = (
    r".*recommend (you to )?us(e|ing) a symmetric and normalized",
    r".*A Box observation space (minimum|maximum) value is -?infinity",
)


@pytest.fixture(scope="module")
def env():
    e = RollEnv(body_age=9)
    yield e
    e.close()


@pytest.mark.parametrize(("body_age", "actuation_age", "start"),
                         [(9, None, "supine"), (1, 1, "prone"), (3, 6, "supine"), (6, 9, "prone")])
def test_env_checkers_pass(body_age, actuation_age, start):
    made = gym.make(ENV_ID, body_age=body_age, actuation_age=actuation_age, start=start)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)  # any other finding fails the test
        for advice in CHECKER_ADVICE:
            warnings.filterwarnings("ignore", message=advice, category=UserWarning)
        gym_check_env(made.unwrapped, skip_render_check=True)
        sb3_check_env(made.unwrapped, warn=True)
    made.close()


def test_spaces_and_layout(env):
    assert env.observation_space.shape == (311,)
    assert env.action_space.shape == (46,)
    np.testing.assert_array_equal(env.action_space.low, env.model.actuator_forcerange[:, 0]
                                  .astype(np.float32))
    sizes = {k: s.stop - s.start for k, s in env.obs_layout.items()}
    assert sizes["actuation"] == 92 and sizes["limits"] == 49 and sizes["qpos"] == 49
    assert sizes["qvel"] == 49 and sizes["torques"] == 66 and sizes["vestibular"] == 6
    assert sizes["proprioception"] == 305
    assert env.obs_layout["qpos"].start == 141
    assert env.frame_skip == 2


def test_observation_blocks_read_the_simulator(env):
    obs, _ = env.reset(seed=3)
    action = env.action_space.sample()
    obs, *_ = env.step(action)
    lay, d = env.obs_layout, env.data
    np.testing.assert_allclose(obs[lay["qpos"]], d.qpos[7:], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(obs[lay["qvel"]], d.qvel[6:], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(obs[lay["ctrl"]], np.clip(action, env.action_space.low,
                                                         env.action_space.high), atol=1e-7)
    np.testing.assert_allclose(obs[lay["motor_torque"]], env.model.actuator_gear[:, 0] * d.ctrl,
                               rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(obs[lay["accelerometer"]], d.sensor("vestibular_acc").data,
                               rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(obs[lay["torques"]][:3], d.sensor("proprio:neck").data,
                               rtol=1e-5, atol=1e-6)
    assert np.isfinite(obs).all()


def test_limit_signal(env):
    env.reset(seed=0)
    q = env.data.qpos[7:]
    q[:] = 0.0
    lo, hi = env.model.jnt_range[1:].T
    q[0] = hi[0]  # exactly at the upper limit -> 1
    q[1] = lo[1] - 0.035  # one threshold beyond the lower limit -> 2
    mujoco.mj_forward(env.model, env.data)
    limits = env.reader.read(np.zeros(46))[env.obs_layout["limits"]]
    assert limits[0] == pytest.approx(1.0, abs=1e-5)
    assert limits[1] == pytest.approx(2.0, abs=1e-5)
    assert limits[2] == 0.0


def test_observations_are_copies_not_constant(env):
    first, _ = env.reset(seed=1)
    second, *_ = env.step(env.action_space.sample())
    assert not np.shares_memory(first, second)
    third, *_ = env.step(env.action_space.sample())
    assert not np.array_equal(second, third)
    snapshot = second.copy()
    env.step(env.action_space.sample())
    np.testing.assert_array_equal(second, snapshot)  # not rewritten behind our back


def _trajectory(env, seed, steps=30):
    obs, _ = env.reset(seed=seed)
    actions = np.random.default_rng(123).uniform(env.action_space.low, env.action_space.high,
                                                 (steps, 46)).astype(np.float32)
    out = [obs]
    for a in actions:
        out.append(env.step(a)[0])
    return np.array(out)


def test_same_seed_same_trajectory_bit_for_bit(env):
    other = RollEnv(body_age=9)
    np.testing.assert_array_equal(_trajectory(env, 7), _trajectory(other, 7))


def test_different_seeds_different_starts(env):
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=2)
    assert not np.array_equal(a[env.obs_layout["qpos"]], b[env.obs_layout["qpos"]])


@pytest.mark.parametrize("start", ["supine", "prone"])
def test_rho_is_zero_after_reset(start):
    e = RollEnv(body_age=6, start=start)
    _, info = e.reset(seed=0)
    assert info["rho"] < 0.01
    assert not info["side_lying"] and not info["rolled_over"]


def _rho_at_roll(env, angle_deg):
    """Rotate the whole body about its long axis by ``angle_deg`` from supine."""
    env.reset(seed=0)
    roll = np.zeros(4)
    mujoco.mju_axisAngle2Quat(roll, np.array([1.0, 0.0, 0.0]), np.deg2rad(angle_deg))
    quat = np.zeros(4)
    mujoco.mju_mulQuat(quat, roll, posture_quat("supine"))
    env.data.qpos[3:7] = quat
    env.data.qpos[7:] = 0.0
    mujoco.mj_kinematics(env.model, env.data)
    return env.roll_progress()[0]


def test_rho_is_monotone_in_roll_angle_and_one_when_prone(env):
    angles = np.linspace(0, 180, 13)
    rhos = [_rho_at_roll(env, a) for a in angles]
    assert rhos[0] == pytest.approx(0.0, abs=1e-9)
    assert rhos[-1] == pytest.approx(1.0, abs=1e-9)
    assert all(a < b for a, b in zip(rhos, rhos[1:]))
    assert _rho_at_roll(env, 90) == pytest.approx(0.5, abs=1e-9)
    env.data.qpos[3:7] = posture_quat("prone")
    mujoco.mj_kinematics(env.model, env.data)
    assert env.roll_progress()[0] == pytest.approx(1.0, abs=1e-9)


def test_reward_is_the_sum_of_its_terms(env):
    env.reset(seed=5)
    for _ in range(20):
        _, reward, _, _, info = env.step(env.action_space.sample())
        terms = info["reward_terms"]
        assert set(terms) == {"success", "progress", "effort"}
        assert reward == pytest.approx(sum(terms.values()), abs=1e-12)
        assert terms["effort"] == pytest.approx(-0.02 * float(np.sum(env.data.ctrl ** 2)))


def test_success_terminates_with_the_success_reward(env):
    env.reset(seed=0)
    env.data.qpos[3:7] = posture_quat("prone")
    env.data.qpos[2] += 0.05
    mujoco.mj_forward(env.model, env.data)
    _, reward, terminated, truncated, info = env.step(np.zeros(46, dtype=np.float32))
    assert terminated and not truncated and info["is_success"] and info["rolled_over"]
    assert info["reward_terms"]["success"] == 500.0
    assert info["reward_terms"]["progress"] == 0.0
    assert reward == pytest.approx(500.0)


def test_episode_truncates_after_500_steps():
    e = RollEnv(body_age=1)
    e.reset(seed=0)
    zero = np.zeros(46, dtype=np.float32)
    for step in range(1, 501):
        _, _, terminated, truncated, _ = e.step(zero)
        assert not terminated
        assert truncated == (step == 500)


def test_divergence_truncates_and_is_counted(env):
    env.reset(seed=0)
    env.data.qvel[:] = np.nan
    _, reward, terminated, truncated, info = env.step(np.zeros(46, dtype=np.float32))
    assert truncated and not terminated and info["diverged"]
    assert info["divergences"] >= 1 and np.isfinite(reward)
    obs, _ = env.reset(seed=0)
    assert np.isfinite(obs).all()


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"start": "sideways"}, "start"), ({"alpha": -0.1}, "alpha"), ({"body_age": 0}, "body_age"),
    ({"actuation_age": 99}, "actuation_age"), ({"ctrl_dt": 0.007}, "ctrl_dt"),
    ({"bogus": 1}, "bogus"), ({"physics": "turbo"}, "physics"),
])
def test_bad_arguments_raise_value_error(kwargs, name):
    with pytest.raises(ValueError, match=name):
        RollEnv(**kwargs)


def test_skipping_sensors_in_inner_substeps_changes_nothing(env):
    """The env evaluates sensors only in the last substep; a plain mj_step must agree."""
    env.reset(seed=11)
    data = mujoco.MjData(env.model)
    data.qpos[:], data.qvel[:], data.time = env.data.qpos, env.data.qvel, env.data.time
    data.qacc_warmstart[:] = env.data.qacc_warmstart
    action = env.action_space.sample()
    obs, *_ = env.step(action)
    data.ctrl[:] = env.data.ctrl
    mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    np.testing.assert_array_equal(env.data.sensordata, data.sensordata)
    np.testing.assert_array_equal(env.data.qpos, data.qpos)


def test_nan_action_counts_as_divergence(env):
    env.reset(seed=0)
    action = np.full(46, np.nan, dtype=np.float32)
    _, reward, terminated, truncated, info = env.step(action)
    assert truncated and not terminated and info["diverged"] and np.isfinite(reward)


def test_get_state_and_set_state_continue_bit_for_bit():
    a, b = RollEnv(max_steps=80), RollEnv(max_steps=80)
    a.reset(seed=3)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (200, *a.action_space.shape)).astype(np.float32)
    for action in actions[:37]:
        a.step(action)
    b.set_state(a.get_state())
    for action in actions[37:]:
        sa, sb = a.step(action), b.step(action)
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4]
        if sa[2] or sa[3]:  # the next reset draws the same jitter from the restored RNG
            np.testing.assert_array_equal(a.reset()[0], b.reset()[0])


# -- milestone tasks (docs/tasks.md) ---------------------------------------------------
def _head_tilt_up(env):
    """The neck's full extension command: the head rises to about 26 deg and stays."""
    from infantroll import constants as C

    action = np.zeros(env.action_space.shape, np.float32)
    i = C.MOTORS.index("head_tilt")
    action[i] = env.action_space.low[i]
    return action


def _head_elevation_sine(env):
    """World z of the head's long axis from its quaternion (not the env's xmat read)."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, env.data.body("head").xquat)
    return mat[8]


def test_head_lift_succeeds_after_exactly_hold_s_above_the_angle():
    env = RollEnv(task="head_lift", start="prone", hold_s=1.0, head_lift_deg=20.0)
    env.reset(seed=0)
    action, target = _head_tilt_up(env), np.sin(np.radians(20.0))
    run, success_step = 0, None
    for t in range(1, 400):
        _, reward, terminated, truncated, info = env.step(action)
        run = run + 1 if _head_elevation_sine(env) >= target else 0
        assert info["hold_s"] == pytest.approx(run * 0.01)
        if terminated:
            success_step = t
            break
        assert run < 100 and not truncated
    assert success_step is not None and run == 100  # 1.0 s = 100 control steps, not 99
    assert info["is_success"] and info["reward_terms"]["success"] == 500.0
    assert reward == pytest.approx(500.0 + info["reward_terms"]["effort"])


def test_head_lift_below_the_angle_never_succeeds():
    env = RollEnv(task="head_lift", start="prone", hold_s=1.0, max_steps=300)
    env.reset(seed=0)
    action = _head_tilt_up(env)
    for _ in range(300):
        _, _, terminated, truncated, info = env.step(action)
        assert info["head_elevation_deg"] < 45.0 and not terminated and info["hold_s"] == 0
    assert truncated and not info["is_success"]


def test_head_lift_progress_is_the_elevation_share_of_the_target():
    env = RollEnv(task="head_lift", start="prone")
    _, info = env.reset(seed=1)
    sine = _head_elevation_sine(env)
    assert info["rho"] == pytest.approx(sine / np.sin(np.radians(45.0)), abs=1e-12)
    assert 0.0 <= info["head_elevation_deg"] < 6.0  # lying prone at rest: about 0 deg


def _sit_condition(env):
    """The sitting condition from geometry: tilt, head height, lowest points of the bodies."""
    from infantroll import constants as C
    from infantroll.body.pose import lowest_point

    m, d = env.model, env.data
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, d.body("chest").xquat)

    def low(bodies):
        return lowest_point(m, d, np.flatnonzero(np.isin(
            m.geom_bodyid, [m.body(b).id for b in bodies])))

    fall = low(C.SIT_FALL_BODIES) < 0  # below the floor plane: in contact with it
    upright = mat[8] >= np.cos(np.radians(30.0)) and d.body("head").xpos[2] >= 0.18
    return upright and not fall and low(C.SIT_HAND_BODIES) >= 0, fall


@pytest.mark.parametrize("seed", [0, 2])
def test_seated_body_without_commands_falls_and_is_terminated_without_success(seed):
    env = RollEnv(task="sit", start="seated", hold_s=10.0, max_steps=1200)
    _, info = env.reset(seed=seed)
    assert info["trunk_tilt_deg"] < 10.0 and info["head_height"] > 0.25  # starts upright
    zero, run = np.zeros(env.action_space.shape, np.float32), 0
    for _ in range(600):
        _, _, terminated, truncated, info = env.step(zero)
        met, fell = _sit_condition(env)
        run = run + 1 if met else 0
        assert info["hold_s"] == pytest.approx(run * 0.01)
        assert info["fell"] == fell
        if terminated:
            break
    assert terminated and not truncated and fell
    assert not info["is_success"] and info["reward_terms"]["success"] == 0.0


def test_seated_body_that_stays_upright_counts_the_hold_to_success():
    env = RollEnv(task="sit", start="seated", hold_s=0.3)
    env.reset(seed=0)
    zero, run, steps = np.zeros(env.action_space.shape, np.float32), 0, 0
    terminated = False
    while not terminated and steps < 200:
        _, _, terminated, _, info = env.step(zero)
        steps += 1
        run = run + 1 if _sit_condition(env)[0] else 0
    assert info["is_success"] and run == 30 and steps == 30  # upright from the first step


def test_milestone_state_round_trip_mid_hold_continues_bit_for_bit():
    a = RollEnv(task="head_lift", start="prone", hold_s=1.0, head_lift_deg=20.0)
    b = RollEnv(task="head_lift", start="prone", hold_s=1.0, head_lift_deg=20.0)
    a.reset(seed=0)
    action = _head_tilt_up(a)
    for _ in range(60):
        info = a.step(action)[4]
    assert 0 < info["hold_s"] < 1.0  # mid-hold
    state = a.get_state()
    assert state["hold"] == round(info["hold_s"] / 0.01)
    b.set_state(state)
    for _ in range(200):
        sa, sb = a.step(action), b.step(action)
        np.testing.assert_array_equal(sa[0], sb[0])
        assert sa[1:4] == sb[1:4] and sa[4]["hold_s"] == sb[4]["hold_s"]
        if sa[2] or sa[3]:
            break
    assert sa[4]["is_success"]


def test_a_state_saved_before_the_hold_counter_continues_with_zero():
    env = RollEnv(task="head_lift", start="prone", hold_s=1.0, head_lift_deg=20.0)
    env.reset(seed=0)
    action = _head_tilt_up(env)
    for _ in range(60):
        env.step(action)
    old = env.get_state()
    del old["hold"]
    env.set_state(old)
    assert env.step(action)[4]["hold_s"] == pytest.approx(0.01)


@pytest.mark.parametrize("env_id", ["infantroll/Roll-v0", "infantroll/RollProne-v0",
                                    "infantroll/HeadLift-v0", "infantroll/Sit-v0"])
def test_every_registered_task_has_roll_v0s_spaces(env_id):
    roll, other = gym.make(ENV_ID, body_age=6), gym.make(env_id, body_age=6)
    assert other.observation_space == roll.observation_space
    assert other.action_space == roll.action_space
    obs, _ = other.reset(seed=0)
    assert obs.shape == roll.observation_space.shape and np.isfinite(obs).all()
    other.step(other.action_space.sample())
