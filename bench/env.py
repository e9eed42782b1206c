"""Environment speed against its physics: how close env.step gets to mj_step.

Prints, side by side in one run: mj_step/s of the env's own model under random
commands, env.step/s with random actions from the action space (reset every 500
steps, resets included), and env.step/s as a fraction of the physics limit
mj_step/s / frame_skip. Medians of interleaved repeats.

    python bench/env.py [--steps 5000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from infantroll.env import RollEnv


def physics_rate(env: RollEnv, steps: int) -> float:
    """mj_step/s on a copy of the env's data under random commands held for frame_skip."""
    data = mujoco.MjData(env.model)
    data.qpos[:] = env.data.qpos
    lo, hi = env.model.actuator_forcerange.T
    actions = np.random.default_rng(0).uniform(lo, hi, (steps, env.model.nu))
    start = time.perf_counter()
    for i, action in enumerate(actions):
        if i % 500 == 0:
            data.qpos[:] = env.data.qpos
            data.qvel[:] = 0
        data.ctrl[:] = action
        mujoco.mj_step(env.model, data, nstep=env.frame_skip)
    return steps * env.frame_skip / (time.perf_counter() - start)


def env_rate(env: RollEnv, steps: int) -> float:
    """env.step/s with random actions, resetting every 500 steps (and on episode end)."""
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=0)
    start = time.perf_counter()
    for i, action in enumerate(actions):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated or (i + 1) % 500 == 0:
            env.reset()
    return steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    env = RollEnv(body_age=9)
    env.reset(seed=0)
    phys, steps = [], []
    for _ in range(args.repeats):
        phys.append(physics_rate(env, args.steps))
        steps.append(env_rate(env, args.steps))
    mj = statistics.median(phys)
    es = statistics.median(steps)
    limit = mj / env.frame_skip
    print(f"mj_step/s (env model, random commands): {mj:9.0f}")
    print(f"physics limit mj_step/s / frame_skip:   {limit:9.0f}")
    print(f"env.step/s (random actions, resets):    {es:9.0f}")
    print(f"env.step/s as fraction of the limit:    {es / limit:9.2f}")
    print(f"env.step/s vs MIMo anchor 1,963:        {es / 1963:9.2f}x (anchor measured on "
          "another run of this machine kind; compare only roughly)")


if __name__ == "__main__":
    main()
