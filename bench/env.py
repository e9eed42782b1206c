"""Environment speed against its physics: how close env.step gets to mj_step.

Prints, side by side in one run: mj_step/s of the env's own model under random
commands, env.step/s with random actions from the action space (reset every 500
steps, resets included), env.step/s as a fraction of the physics limit
mj_step/s / frame_skip, and the env steps/s of an 8-world BatchedRollEnv under the same
kind of actions. Medians of interleaved repeats.

    python bench/env.py [--steps 5000] [--repeats 3] [--switches]

With ``--switches`` it instead prints env.step/s with each task switch on
(motor / sensor delay 50 ms, touch, incline, prone start, and growth, i.e. a body rebuilt
at every reset) as a ratio to the plain env, all interleaved in one run, plus the
rebuild cost of ``set_ages``.
"""

from __future__ import annotations

import argparse
import statistics
import time

import mujoco
import numpy as np

from infantroll.env import RollConfig, RollEnv
from infantroll.env.batched import BatchedRollEnv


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


#: Variants of ``--switches``: name -> RollEnv settings.
SWITCHES: dict[str, dict[str, object]] = {
    "plain": {},
    "motor_delay_ms=50": {"motor_delay_ms": 50},
    "sensor_delay_ms=50": {"sensor_delay_ms": 50},
    "touch=segments": {"touch": "segments"},
    "incline_deg=10": {"incline_deg": 10},
    "start=prone": {"start": "prone"},
    "growth (rebuild every reset)": {},
}


class _Growing:
    """Alternates the ages 8.75 / 9 months at every reset, so each reset rebuilds."""

    def __init__(self, env: RollEnv) -> None:
        self.env, self._flip = env, False
        self.action_space = env.action_space

    def reset(self, **kwargs: object) -> object:
        self._flip = not self._flip
        age = 8.75 if self._flip else 9.0
        self.env.set_ages(age, age)
        return self.env.reset(**kwargs)

    def step(self, action: np.ndarray) -> object:
        return self.env.step(action)


def switch_rates(steps: int, repeats: int) -> None:
    """Print env.step/s per switch and its ratio to the plain env (medians)."""
    envs = {name: RollEnv(body_age=9, **settings) for name, settings in SWITCHES.items()}
    runners = {name: (_Growing(env) if name.startswith("growth") else env)
               for name, env in envs.items()}
    rates: dict[str, list[float]] = {name: [] for name in envs}
    for _ in range(repeats):
        for name, runner in runners.items():
            rates[name].append(env_rate(runner, steps))  # type: ignore[arg-type]
    plain = statistics.median(rates["plain"])
    print(f"env.step/s, body 9 mo, random actions, reset every 500 steps; median of "
          f"{repeats} interleaved repeats of {steps} steps")
    for name, values in rates.items():
        rate = statistics.median(values)
        print(f"{name:30s} {rate:8.0f} steps/s   {rate / plain:5.2f}x plain")
    env = envs["plain"]
    costs = []
    for i in range(20):
        env.set_ages(3.0 + 0.25 * (i % 2), 3.0 + 0.25 * (i % 2))
        env.reset(seed=i)
        costs.append(env.rebuild_s)
    print(f"set_ages rebuild at reset: median {1000 * statistics.median(costs):.1f} ms "
          "(body grown and compiled in memory, views rebuilt)")


def batched_rate(n_envs: int, steps: int) -> float:
    """Env steps/s of a BatchedRollEnv of ``n_envs`` worlds (random actions, resets)."""
    env = BatchedRollEnv(n_envs, RollConfig(body_age=9))
    env.seed(0)
    env.reset()
    rng = np.random.default_rng(0)
    lo, hi = env.action_space.low, env.action_space.high
    actions = rng.uniform(lo, hi, (steps // n_envs, n_envs, len(lo))).astype(np.float32)
    start = time.perf_counter()
    for action in actions:
        env.step(action)
    return len(actions) * n_envs / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--switches", action="store_true")
    args = parser.parse_args()
    if args.switches:
        switch_rates(args.steps, args.repeats)
        return
    env = RollEnv(body_age=9)
    env.reset(seed=0)
    phys, steps, batched = [], [], []
    for _ in range(args.repeats):
        phys.append(physics_rate(env, args.steps))
        steps.append(env_rate(env, args.steps))
        batched.append(batched_rate(8, args.steps))
    mj = statistics.median(phys)
    es = statistics.median(steps)
    limit = mj / env.frame_skip
    print(f"mj_step/s (env model, random commands): {mj:9.0f}")
    print(f"physics limit mj_step/s / frame_skip:   {limit:9.0f}")
    print(f"env.step/s (random actions, resets):    {es:9.0f}")
    print(f"env.step/s as fraction of the limit:    {es / limit:9.2f}")
    bs = statistics.median(batched)
    print(f"BatchedRollEnv(8) env steps/s:          {bs:9.0f} ({bs / limit:.2f} of the limit)")
    print(f"env.step/s vs MIMo anchor 1,963:        {es / 1963:9.2f}x (anchor measured on "
          "another run of this machine kind; compare only roughly)")


if __name__ == "__main__":
    main()
