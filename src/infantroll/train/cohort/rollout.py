"""One rollout of every model of a cohort, its timeout bootstraps and GAE.

Per control step only the policy networks run (the actions, :meth:`StackedPolicy.sample
<infantroll.train.cohort.policy.StackedPolicy.sample>`); the values and log-probabilities
of a rollout's steps are computed once, after it. Everything stays on the trainer's
device except the ``(K, N)`` done flags of each step (:func:`host_flags`), which the
episode bookkeeping needs on the host.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import torch

from infantroll.train import sb3_state
from infantroll.train.exploration import next_observations

if TYPE_CHECKING:
    from infantroll.train.cohort.policy import StackedPolicy
    from infantroll.train.cohort.trainer import CohortTrainer

#: A rollout's buffer: ``(n_steps, K, N, ...)`` tensors by name.
Buffer = dict[str, torch.Tensor]


def host_flags(x: Any) -> np.ndarray:
    """The worlds' done flags ``(K, N)`` on the host: episode bookkeeping needs them there.

    This is the one device-to-host copy of a control step on the device path: the metrics
    callback and the timeout bootstrap loop over the worlds whose episodes ended.
    """
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy().astype(bool)
    return np.asarray(x).astype(bool)


def collect(t: CohortTrainer, obs: torch.Tensor, starts: torch.Tensor
            ) -> tuple[Buffer, torch.Tensor, torch.Tensor]:
    """One rollout of every model of ``t`` from ``obs (K, N, obs)`` and ``starts (K, N)``.

    Returns the buffer (``(n_steps, K, N, ...)`` tensors on ``t.device``, with the
    advantages and returns) and where the next rollout starts.
    """
    p, k, n, dev = t.ppo, t.k, t.ppo.n_envs, t.device
    nu = t.low.shape[0]

    def zeros(*shape: int) -> torch.Tensor:
        return torch.zeros((p.n_steps, k, n, *shape), dtype=torch.float32, device=dev)

    # "mean": the actions' means, which rollout_values turns into log-probabilities.
    buf = {"obs": zeros(obs.shape[-1]), "actions": zeros(nu), "rewards": zeros(),
           "starts": zeros(), "mean": zeros(nu)}
    # A coloured-noise member draws from its process (None: no normal draw for it).
    gens = [m.torch_rng if m.noise is None else None for m in t.members]
    coloured = [(j, m.noise) for j, m in enumerate(t.members) if m.noise is not None]
    # RND members' next observations of each step (numpy worlds only: cohort_support).
    seen: dict[int, list[np.ndarray]] = {j: [] for j, m in enumerate(t.members) if m.curious}
    for m in t.members:
        m.schedule_noise()
    eps = torch.empty((k, n, nu), dtype=torch.float32)  # the draws are made on the CPU
    dones = starts
    for step in range(p.n_steps):
        for j, noise in coloured:
            # float64 to float32 as the plain run's torch.as_tensor(eps, dtype=float32).
            eps[j].copy_(torch.from_numpy(noise.sample()))
        actions, mean = t.policy.sample(obs, gens, eps)
        clipped = torch.clamp(actions, t.low, t.high)
        out_obs, rewards, out_dones, infos = t.worlds.step(
            clipped if t.torch_worlds else clipped.numpy())
        new_obs = t.tensor(out_obs, torch.float32)
        dones_host = host_flags(out_dones)
        dones = t.tensor(out_dones, torch.bool)
        for j, noise in coloured:
            noise.reset(dones_host[j])  # as the plain run's callback after each step
        for j, steps in seen.items():
            steps.append(next_observations(out_obs[j], dones_host[j], infos[j]))
        _count_step(t, infos, dones_host)
        buf["rewards"][step] = t.tensor(rewards, torch.float32)
        bootstrap_timeouts(t, buf["rewards"][step], dones_host, infos)
        buf["obs"][step] = obs
        buf["actions"][step] = actions
        buf["starts"][step] = starts
        buf["mean"][step] = mean
        obs, starts = new_obs, dones
        if t.bar is not None:
            t.bar.update(sum(m.num_timesteps for m in t.members), float("nan"))
    for j, steps in seen.items():
        # Before GAE, after the timeout bootstraps, as the plain run's rollout buffer.
        buf["rewards"][:, j] += t.tensor(t.members[j].intrinsic_rewards(steps), torch.float32)
    _returns(t.policy, buf, obs, dones, p.gamma, p.gae_lambda)
    for m in t.members:
        m.metrics.on_rollout_end()
    return buf, obs, starts


def _count_step(t: CohortTrainer, infos: list[list[dict[str, Any]]],
                dones: np.ndarray) -> None:
    """Each member's timesteps and episode metrics after one control step."""
    n = t.ppo.n_envs
    for j, m in enumerate(t.members):
        m.num_timesteps += n
        m.agent.num_timesteps = m.num_timesteps
        m.metrics.update_locals({"infos": infos[j], "dones": dones[j]})
        m.metrics.on_step()
        sb3_state.add_episode_infos(m.agent, infos[j], dones[j])


def _returns(policy: StackedPolicy, buf: Buffer, obs: torch.Tensor, dones: torch.Tensor,
             gamma: float, lam: float) -> None:
    """The rollout's values, log-probabilities, advantages and returns, into ``buf``."""
    buf["values"], buf["log_probs"] = policy.rollout_values(
        buf["obs"], buf["actions"], buf.pop("mean"))
    last_values = policy.values(obs)
    advantages = gae(buf, last_values, dones, gamma, lam)
    buf["advantages"] = advantages
    buf["returns"] = advantages + buf["values"]


def bootstrap_timeouts(t: CohortTrainer, rewards: torch.Tensor, dones: np.ndarray,
                       infos: list[list[dict[str, Any]]]) -> None:
    """SB3: a truncated episode's reward gets ``gamma * V(terminal observation)``.

    ``rewards (K, N)`` is changed in place. The terminal observations come from the
    infos (host arrays, or tensors): they are moved to ``t.device`` in one copy and
    valued there, each alone through ``F.linear`` as SB3 values each.
    """
    ended = []
    for k, i in zip(*np.nonzero(dones), strict=True):
        info = infos[k][i]
        if info.get("terminal_observation") is None or \
                not info.get("TimeLimit.truncated", False):
            continue
        ended.append((int(k), int(i), info["terminal_observation"]))
    if not ended:
        return
    terminal = [obs for _, _, obs in ended]
    if all(isinstance(obs, torch.Tensor) for obs in terminal):
        batch = torch.stack([obs.reshape(-1) for obs in terminal]).to(t.device)
    else:
        batch = t.tensor(np.stack([np.asarray(obs).reshape(-1) for obs in terminal]), None)
    values = torch.cat([t.policy.value_of(k, batch[j: j + 1])[0]
                        for j, (k, _, _) in enumerate(ended)])
    # A non-finite terminal observation (a world that diverged and was not marked as
    # a termination) has no value to bootstrap from: 0, as for a termination, so no
    # NaN enters GAE. On the device, no host sync; the identity wherever it is finite.
    values = torch.where(torch.isfinite(values), values, torch.zeros_like(values))
    ks = torch.tensor([k for k, _, _ in ended], device=t.device)
    iis = torch.tensor([i for _, i, _ in ended], device=t.device)
    rewards[ks, iis] += t.ppo.gamma * values


def gae(buf: Buffer, last_values: torch.Tensor, dones: torch.Tensor, gamma: float,
        lam: float) -> torch.Tensor:
    """The advantages ``(n_steps, K, N)`` of a rollout (generalised advantage estimation).

    SB3's ``RolloutBuffer.compute_returns_and_advantage`` on ``(K, N)`` tensors per step:
    the same float32 operations in the same order as its numpy code.
    """
    advantages = torch.zeros_like(buf["rewards"])
    last: torch.Tensor | int = 0
    steps = buf["rewards"].shape[0]
    for step in reversed(range(steps)):
        if step == steps - 1:
            non_terminal = 1.0 - dones.float()
            next_values = last_values
        else:
            non_terminal = 1.0 - buf["starts"][step + 1]
            next_values = buf["values"][step + 1]
        delta = buf["rewards"][step] + gamma * next_values * non_terminal \
            - buf["values"][step]
        last = delta + gamma * lam * non_terminal * last
        advantages[step] = last
    return advantages
