"""Physical effects of the env switches: delays, touch, incline, growth."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from infantroll import constants as C
from infantroll.env import RollConfig, RollEnv


def _rollout(env: RollEnv, steps: int, seed: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Observations and actuator forces under a fixed random action sequence."""
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=seed)
    out, forces = [obs], [env.data.actuator_force.copy()]
    for _ in range(steps):
        action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        out.append(env.step(action)[0])
        forces.append(env.data.actuator_force.copy())
    return np.array(out), np.array(forces)


@pytest.fixture(scope="module")
def plain():
    env = RollEnv(body_age=9, touch="segments")
    yield _rollout(env, 60)
    env.close()


@pytest.mark.parametrize("delay_ms", [10, 50])
def test_observation_is_exactly_sensor_delay_old(plain, delay_ms):
    env = RollEnv(body_age=9, touch="segments", sensor_delay_ms=delay_ms)
    obs, _ = _rollout(env, 60)
    base, _ = plain
    lag = delay_ms // 10  # control steps of 10 ms
    sensed = slice(env.obs_layout["limits"].start, env.observation_space.shape[0])
    # Bit for bit: every sensed block at step k is the undelayed one of step k - lag.
    np.testing.assert_array_equal(obs[lag:, sensed], base[:-lag, sensed])
    # The command block is the policy's own efference copy, never delayed.
    np.testing.assert_array_equal(obs[:, env.obs_layout["actuation"]],
                                  base[:, env.obs_layout["actuation"]])
    assert not np.array_equal(obs[lag:, sensed], base[lag:, sensed])


def test_zero_delay_observation_unchanged(plain):
    env = RollEnv(body_age=9, touch="segments", sensor_delay_ms=0)
    obs, _ = _rollout(env, 60)
    np.testing.assert_array_equal(obs, plain[0])
    assert "sensed_qpos:hip_lean1" not in [env.model.sensor(i).name
                                           for i in range(env.model.nsensor)]


def test_force_responds_exactly_motor_delay_later():
    delay = 0.035  # not a multiple of the control period: 7 physics steps
    env = RollEnv(body_age=9, motor_delay_ms=35)
    env.reset(seed=0)
    model, data = env.model, env.data
    t0 = data.time
    data.ctrl[:] = 0.5  # a held step command
    times, forces = [], []
    for _ in range(12):
        times.append(data.time)
        mujoco.mj_step(model, data)
        forces.append(data.actuator_force.copy())  # computed at the step's start time
    forces = np.array(forces)
    first = next(i for i, f in enumerate(forces) if np.any(f != 0))
    assert times[first] - t0 == pytest.approx(delay, abs=1e-9)
    expected = np.clip(np.full(model.nu, 0.5), *model.actuator_forcerange.T)
    np.testing.assert_array_equal(forces[first], expected)
    assert np.all(forces[:first] == 0)


def test_motor_delay_in_control_steps(plain):
    env = RollEnv(body_age=9, touch="segments", motor_delay_ms=50)
    _, forces = _rollout(env, 60)
    base = plain[1]
    np.testing.assert_array_equal(forces[6:], base[1:-5])  # 5 control steps later


@pytest.mark.parametrize(("name", "value"), [("motor_delay_ms", 7), ("sensor_delay_ms", -5),
                                             ("touch", "skin"), ("incline_deg", 60),
                                             ("incline_axis", "diagonal")])
def test_bad_switch_values_name_the_value(name, value):
    with pytest.raises(ValueError, match=name):
        RollConfig(**{name: value})


def _touch_after_lying(start: str) -> dict[str, float]:
    env = RollEnv(body_age=9, touch="segments", start=start, settle_steps=60)
    obs, _ = env.reset(seed=0)
    block = obs[env.obs_layout["touch"]]
    return dict(zip(C.TOUCH_SEGMENT_NAMES, block.tolist(), strict=True))


def test_touch_back_supine_belly_prone():
    supine, prone = _touch_after_lying("supine"), _touch_after_lying("prone")
    back = [f"{b}_back" for b in C.TRUNK_TOUCH_BODIES]
    belly = [f"{b}_belly" for b in C.TRUNK_TOUCH_BODIES]
    assert sum(supine[s] for s in back) > 10 and sum(supine[s] for s in belly) == 0
    assert sum(prone[s] for s in belly) > 10 and sum(prone[s] for s in back) == 0
    # The floor carries the whole weight: the segments' normal forces add up to it.
    env = RollEnv(body_age=9)
    weight = float(env.model.body_subtreemass[1] * 9.81)
    assert sum(supine.values()) == pytest.approx(weight, rel=0.25)


def _passive(incline_deg: float = 0.0, steps: int = 100) -> tuple[float, float, float]:
    """Zero action: (rho at reset, max rho, left axis on the normal at side-lying)."""
    env = RollEnv(body_age=9, incline_deg=incline_deg)
    _, info = env.reset(seed=0)
    rho0, rho_max, side = info["rho"], 0.0, float("nan")
    normal = np.array([0.0, 0.0, 1.0]) if env._normal is None else env._normal
    for _ in range(steps):
        rho = env.step(np.zeros(46, np.float32))[4]["rho"]
        if rho >= 0.5 > rho_max:
            side = float(normal @ env.lateral_axis())
        rho_max = max(rho_max, rho)
    return rho0, rho_max, side


def test_lateral_incline_rolls_the_infant_downhill_to_its_left():
    rho0_level, rho_level, _ = _passive()
    assert rho_level < 0.01  # on level ground a passive infant stays on its back
    for sign in (1, -1):
        rho0, rho_max, side = _passive(incline_deg=40.0 * sign)
        assert rho0 < 0.01  # after the 0.15 s settle it has barely begun to tip
        # Steep enough, gravity alone rolls it over within a second, downhill: at
        # side-lying its left axis points into the slope for positive degrees.
        assert rho_max > 0.9
        assert np.sign(side) == -sign and abs(side) > 0.8
    # Placed flat on the slope, rho reads as on level ground (no settling here).
    flat = RollEnv(body_age=9, settle_steps=0)
    env = RollEnv(body_age=9, incline_deg=30, settle_steps=0)
    assert env.reset(seed=0)[1]["rho"] == pytest.approx(flat.reset(seed=0)[1]["rho"],
                                                         abs=1e-9)
    floor = env.model.geom(C.FLOOR_GEOM).id
    # The floor normal leans towards +y (the infant's left), so +y is lower.
    assert env.data.geom_xmat[floor].reshape(3, 3)[1, 2] == pytest.approx(0.5, abs=1e-9)


@pytest.mark.parametrize("start", ["supine", "prone"])
def test_sagittal_incline_puts_the_head_up(start):
    level = RollEnv(body_age=9, start=start)
    level.reset(seed=0)
    tilted = RollEnv(body_age=9, start=start, incline_deg=15, incline_axis="sagittal")
    _, info = tilted.reset(seed=0)
    assert info["rho"] < 0.005
    rise = tilted.data.body("head").xpos[2] - level.data.body("head").xpos[2]
    assert rise > 0.03


#: One golden trajectory per MuJoCo version (the physics' rounding is the version's):
#: ``default_env_mujoco-<version>.npz``. The 4.1.0 file was made with the env as it was
#: before the switches existed; each later file with code that passed the earlier
#: version's file, so the chain links every version to that env. Record the installed
#: version's file with ``python tools/record_golden.py``.
GOLDEN_DIR = Path(__file__).parent / "data"
GOLDEN_CASES = {"body9_supine": (9, "supine"), "body3_prone": (3, "prone")}


def golden_path(version: str) -> Path:
    """The golden trajectory file of MuJoCo ``version``."""
    return GOLDEN_DIR / f"default_env_mujoco-{version}.npz"


def golden_series(age: float, start: str) -> tuple[np.ndarray, np.ndarray]:
    """Observations and rewards of 30 uniform random actions (seeds fixed) in the
    default env: every switch off."""
    env = RollEnv(body_age=age, start=start)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=5)
    series, rewards = [obs], []
    for _ in range(30):
        action = rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)
        obs, reward, *_ = env.step(action)
        series.append(obs)
        rewards.append(reward)
    return np.array(series), np.array(rewards)


def test_default_env_steps_exactly_as_before_the_switches():
    """Every switch off: observations and rewards equal, bit for bit, the golden
    trajectory of the installed MuJoCo version (same seeds and actions)."""
    import platform

    path = golden_path(mujoco.__version__)
    if not path.exists():
        # A new MuJoCo release must not turn a fresh install's suite red; say what to do.
        pytest.skip(f"no golden trajectory for mujoco {mujoco.__version__} ({path.name}): "
                    "pass this test on an earlier version, then python tools/record_golden.py")
    golden = np.load(path)
    if str(golden["machine"]) != platform.machine():
        pytest.skip(f"golden trajectory made on {golden['machine']}, not {platform.machine()}")
    for key, (age, start) in GOLDEN_CASES.items():
        series, rewards = golden_series(age, start)
        np.testing.assert_array_equal(series, golden[f"{key}_obs"])
        # The effort term sums squares with numpy, whose SIMD pairwise summation rounds
        # the last bit differently on CPUs of one architecture (seen: 8e-17 on another
        # x86_64 host); the physics and observations above stay bit for bit.
        np.testing.assert_allclose(rewards, golden[f"{key}_reward"], rtol=1e-14, atol=0)
