"""The policy's two hot passes, SB3's against :mod:`infantroll.train.lean`, side by side.

Times SB3's ``ActorCriticPolicy.forward`` (a rollout step, batch = ``n_envs``) and
``evaluate_actions`` with a backward pass (a minibatch) against the lean ones on the same
policy, alternating in each repeat; one torch thread, argument validation off as in
training. Prints microseconds per call (median over repeats) and the ratio.

    python bench/policy.py [--batch 8] [--minibatch 256] [--calls 500] [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable

import numpy as np
import torch
from stable_baselines3.common.policies import ActorCriticPolicy

from infantroll.train import make_agent, make_config, make_vec_env
from infantroll.train.lean import install


def _time(call: Callable[[], object], calls: int) -> float:
    start = time.perf_counter()
    for _ in range(calls):
        call()
    return (time.perf_counter() - start) / calls * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--batch", type=int, default=8, help="rollout batch (n_envs)")
    parser.add_argument("--minibatch", type=int, default=256)
    parser.add_argument("--calls", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.distributions.Distribution.set_default_validate_args(False)
    config = make_config(9, preset="fast")
    policy = make_agent(config, make_vec_env(config)).policy
    sb3 = {"forward": lambda o: ActorCriticPolicy.forward(policy, o),
           "evaluate": lambda o, a: ActorCriticPolicy.evaluate_actions(policy, o, a)}
    assert install(policy)
    lean = {"forward": policy.forward, "evaluate": policy.evaluate_actions}
    rng = np.random.default_rng(0)
    dim, nu = policy.observation_space.shape[0], policy.action_space.shape[0]
    obs = torch.as_tensor(rng.normal(size=(args.batch, dim)))
    mb_obs = torch.as_tensor(rng.normal(size=(args.minibatch, dim)), dtype=torch.float32)
    mb_act = torch.as_tensor(rng.normal(size=(args.minibatch, nu)), dtype=torch.float32)

    def rollout(passes: dict[str, Callable[..., object]]) -> Callable[[], object]:
        def call() -> object:
            with torch.no_grad():
                return passes["forward"](obs)
        return call

    def update(passes: dict[str, Callable[..., object]]) -> Callable[[], object]:
        def call() -> None:
            values, log_prob, entropy = passes["evaluate"](mb_obs, mb_act)
            (values.mean() + log_prob.mean() + entropy.mean()).backward()
            policy.zero_grad()
        return call

    results: dict[str, list[float]] = {}
    for _ in range(args.repeats):
        for name, make, calls in (("forward", rollout, args.calls),
                                  ("evaluate_actions + backward", update, args.calls // 5)):
            for who, passes in (("SB3", sb3), ("lean", lean)):
                results.setdefault(f"{name}|{who}", []).append(_time(make(passes), calls))
    print(f"one torch thread; rollout batch {args.batch}, minibatch {args.minibatch}; "
          f"median of {args.repeats} repeats")
    print(f"{'pass':30s} {'SB3 us':>8s} {'lean us':>8s} {'SB3 / lean':>10s}")
    for name in ("forward", "evaluate_actions + backward"):
        a = statistics.median(results[f"{name}|SB3"])
        b = statistics.median(results[f"{name}|lean"])
        print(f"{name:30s} {a:8.0f} {b:8.0f} {a / b:9.2f}x")


if __name__ == "__main__":
    main()
