"""The task's reward, termination and truncation agree on every back-end.

:func:`step_outcome` is written once; RollEnv calls it on one world's Python numbers,
BatchedRollEnv and CohortWorlds on numpy arrays, the Warp worlds on torch tensors with
per-model settings. On the same random inputs all three give the same numbers: exactly,
because every operation is a float64 comparison, product or sum that IEEE arithmetic
rounds the same way in numpy and torch.
"""

import numpy as np
import pytest
import torch

from infantroll.env.config import RollConfig
from infantroll.env.task import OUTCOME_FIELDS, REWARD_TERMS, roll_progress, step_outcome
from infantroll.env.warp.task import task_settings

# Settings that differ between the models, so that a per-model constant read from the
# wrong model would show.
CONFIGS = [RollConfig(),
           RollConfig(success_rho=0.9, max_steps=40, alpha=0.05, progress_scale=80.0,
                      success_reward=250.0),
           RollConfig(start="prone", max_steps=7, alpha=0.0)]
N = 200
FIELDS = ("success", "truncated", "success_term", "progress_term", "effort_term", "reward")


def _inputs(seed: int) -> dict[str, np.ndarray]:
    """(K, N) random rho, previous rho, effort, divergence flags and step counts.

    Some rho exactly at each model's threshold and some steps exactly at its limit, so
    that the comparisons' edges are exercised.
    """
    rng = np.random.default_rng(seed)
    k = len(CONFIGS)
    rho = rng.uniform(0.0, 1.0, (k, N))
    steps = np.stack([rng.integers(1, c.max_steps + 3, N) for c in CONFIGS])
    for j, c in enumerate(CONFIGS):
        rho[j, :10] = c.success_rho
        steps[j, 10:20] = c.max_steps
    return {"rho": rho, "previous": rng.uniform(0.0, 1.0, (k, N)),
            "effort": rng.uniform(0.0, 20.0, (k, N)), "diverged": rng.random((k, N)) < 0.1,
            "steps": steps.astype(np.int64)}


def _numpy_batched(x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """BatchedRollEnv's call: one model's N worlds as numpy arrays."""
    rows = [step_outcome(c, x["rho"][j], x["previous"][j], x["effort"][j], x["diverged"][j],
                         x["steps"][j]) for j, c in enumerate(CONFIGS)]
    return {f: np.stack([np.asarray(getattr(r, f)) for r in rows]) for f in FIELDS}


def _numpy_one_world(x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """RollEnv's call: one world's Python floats, bool and int."""
    out = {f: np.empty(x["rho"].shape, dtype=bool if f in ("success", "truncated") else float)
           for f in FIELDS}
    for j, c in enumerate(CONFIGS):
        for i in range(N):
            r = step_outcome(c, float(x["rho"][j, i]), float(x["previous"][j, i]),
                             float(x["effort"][j, i]), bool(x["diverged"][j, i]),
                             int(x["steps"][j, i]))
            for f in FIELDS:
                out[f][j, i] = getattr(r, f)
    return out


def _torch(x: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """WarpWorlds' call: all models' worlds as (K, N) tensors, per-model (K, 1) settings."""
    _, settings = task_settings(CONFIGS, torch.device("cpu"))
    t = {name: torch.as_tensor(v) for name, v in x.items()}
    r = step_outcome(settings, t["rho"], t["previous"], t["effort"], t["diverged"],
                     t["steps"], xp=torch)
    return {f: getattr(r, f).numpy() for f in FIELDS}


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_numpy_and_torch_give_the_same_reward_termination_and_truncation(seed):
    x = _inputs(seed)
    batched, one, torched = _numpy_batched(x), _numpy_one_world(x), _torch(x)
    for f in FIELDS:
        np.testing.assert_array_equal(one[f], batched[f], err_msg=f)
        np.testing.assert_array_equal(torched[f], batched[f], err_msg=f)
        assert torched[f].dtype == batched[f].dtype, f
    # every branch taken: successes, time limits, divergences, plain steps
    assert batched["success"].any() and (batched["truncated"] & ~x["diverged"]).any()
    assert (batched["truncated"] & x["diverged"]).any()
    assert (~batched["success"] & ~batched["truncated"]).any()


def test_torch_settings_hold_every_outcome_field_per_model():
    sign, settings = task_settings(CONFIGS, torch.device("cpu"))
    assert sign.flatten().tolist() == [-1.0, -1.0, 1.0]
    for name in OUTCOME_FIELDS:
        value = getattr(settings, name)
        assert value.shape == (len(CONFIGS), 1), name
        assert value.flatten().tolist() == [getattr(c, name) for c in CONFIGS], name
        assert value.dtype == (torch.int64 if name == "max_steps" else torch.float64), name
    assert REWARD_TERMS == ("success", "progress", "effort")  # the order the terms sum in


def test_roll_progress_agrees_on_numpy_and_torch():
    rng = np.random.default_rng(5)
    pelvis, torso = rng.uniform(-1, 1, (2, 3, N))
    sign, _ = task_settings(CONFIGS, torch.device("cpu"))
    got = roll_progress(sign, torch.as_tensor(pelvis), torch.as_tensor(torso))
    for j, c in enumerate(CONFIGS):
        want = roll_progress(-1.0 if c.start == "supine" else 1.0, pelvis[j], torso[j])
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g[j].numpy(), w)


# -- milestone rules -------------------------------------------------------------------
def test_head_lift_rule_is_the_elevation_share_and_the_angle_threshold():
    from infantroll.env.task import head_lift_rule

    sines = np.sin(np.radians([-10.0, 0.0, 30.0, 45.0, 60.0]))
    p, met = head_lift_rule(45.0, sines)
    np.testing.assert_allclose(p, [0.0, 0.0, 0.5 / np.sin(np.radians(45.0)), 1.0, 1.0])
    assert met.tolist() == [False, False, False, True, True]
    # one world as Python floats: the same numbers as the array's elements
    for sine, pi in zip(sines, p, strict=True):
        assert head_lift_rule(45.0, float(sine))[0] == pi


def test_sit_rule_needs_upright_head_up_and_no_support():
    from infantroll.env.task import SIT_MAX_TILT_DEG, SIT_MIN_HEAD_HEIGHT, sit_rule

    up = np.cos(np.radians([0.0, SIT_MAX_TILT_DEG + 1, 10.0, 10.0, 10.0, 95.0]))
    head = np.array([0.3, 0.3, SIT_MIN_HEAD_HEIGHT - 0.01, 0.3, 0.3, 0.05])
    fall = np.array([False, False, False, False, False, True])
    hand = np.array([False, False, False, True, False, False])
    p, met, fell = sit_rule(up, head, fall, hand)
    assert met.tolist() == [True, False, False, False, True, False]
    assert fell.tolist() == fall.tolist()
    np.testing.assert_allclose(p, np.maximum(up, 0.0))


def test_hold_counts_consecutive_steps_and_restarts():
    from infantroll.env.task import next_hold

    hold, seen = 0, []
    for met in [True, True, False, True, True, True]:
        hold = int(next_hold(hold, met))
        seen.append(hold)
    assert seen == [1, 2, 0, 1, 2, 3]


def test_outcome_with_hold_and_fall():
    config = RollConfig(task="sit", start="seated", hold_s=0.03, max_steps=10)
    held = np.array([True, False, False, False, True])
    fell = np.array([False, True, False, False, True])
    diverged = np.array([False, False, False, True, False])
    steps = np.array([3, 4, 10, 2, 5])
    p, prev = np.full(5, 0.9), np.full(5, 1.0)
    out = step_outcome(config, p, prev, np.zeros(5), diverged, steps, held=held, fell=fell)
    assert out.success.tolist() == [True, False, False, False, True]
    assert out.failed.tolist() == [False, True, False, False, False]  # success wins
    assert out.truncated.tolist() == [False, False, True, True, False]
    assert out.terminated.tolist() == [True, True, False, False, True]
    np.testing.assert_allclose(out.success_term, [500.0, 0, 0, 0, 500.0])
    np.testing.assert_allclose(out.progress_term, [0, -10.0, -10.0, 0, 0])


def test_roll_with_its_hold_gives_the_roll_rules_numbers():
    from infantroll.env.task import next_hold

    x = _inputs(3)
    for j, config in enumerate(CONFIGS):
        args = (x["rho"][j], x["previous"][j], x["effort"][j], x["diverged"][j],
                x["steps"][j])
        plain = step_outcome(config, *args)
        held = next_hold(np.zeros(N, np.int64), x["rho"][j] >= config.success_rho) >= 1
        with_hold = step_outcome(config, *args, held=held)
        for name in FIELDS:
            np.testing.assert_array_equal(getattr(plain, name), getattr(with_hold, name))
