"""PPO's update of every model of a cohort: epochs of minibatches, one loss of all models.

Per-model minibatches are gathered into ``(K, batch, ...)`` tensors and one loss of all
models is differentiated; advantage normalisation, the losses, gradient clipping (each
model's own norm), Adam (per-model step counts) and SB3's KL early stop act per model.
A model whose stop fired is masked (no gradient, no Adam step, no further minibatch
permutations) while the others finish the update.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from infantroll.torchutil import host
from infantroll.train import sb3_state
from infantroll.train.cohort.logs import UpdateLog
from infantroll.train.cohort.support import CohortError

if TYPE_CHECKING:
    from infantroll.train.cohort.members import Member
    from infantroll.train.cohort.policy import StackedPolicy
    from infantroll.train.cohort.rollout import Buffer
    from infantroll.train.cohort.trainer import CohortTrainer
    from infantroll.train.config import PPOConfig


def schedules(members: list[Member], total_timesteps: int) -> tuple[list[float], float]:
    """Each model's learning rate and the clip range of this update (SB3's schedules).

    Also sets each member's SB3 progress and optimizer learning rate, as SB3's update does.
    """
    progress = [1.0 - float(m.num_timesteps) / float(total_timesteps) for m in members]
    lrs = [m.agent.lr_schedule(r) for m, r in zip(members, progress, strict=True)]
    clip = {m.agent.clip_range(r) for m, r in zip(members, progress, strict=True)}
    if len(clip) != 1:
        raise CohortError(f"members have different clip ranges {sorted(clip)}")
    for m, lr, r in zip(members, lrs, progress, strict=True):
        sb3_state.set_progress_remaining(m.agent, r)
        for group in m.agent.policy.optimizer.param_groups:
            group["lr"] = lr
    return lrs, clip.pop()


def _flatten(buf: Buffer, k: int) -> Buffer:
    """SB3's ``swap_and_flatten``, per model: ``(steps, K, N, ...)`` -> ``(K, N * steps, ...)``."""
    data = {}
    for name in ("obs", "actions", "log_probs", "advantages", "returns"):
        arr = buf[name].movedim(0, 2)
        data[name] = arr.reshape(k, -1, *arr.shape[3:]).contiguous()
    return data


def _permutations(members: list[Member], stopped: np.ndarray, size: int,
                  device: torch.device) -> torch.Tensor:
    """An epoch's minibatch order ``(K, size)``, from each running model's numpy stream."""
    perms = np.zeros((len(members), size), dtype=np.int64)
    for j, m in enumerate(members):
        if not stopped[j]:
            perms[j] = m.numpy_rng.permutation(size)
            m.n_updates += 1
    return torch.as_tensor(perms, device=device)


def update(t: CohortTrainer, buf: Buffer) -> None:
    """PPO's epochs of minibatch updates of every model of ``t``, on ``t.device``.

    Host-side: the permutations (each model's numpy RandomState, copied to the device
    once per epoch) and, with ``ppo.target_kl``, each minibatch's ``(K,)`` KL values,
    which decide SB3's early stop.
    """
    p, k = t.ppo, t.k
    lrs, clip_range = schedules(t.members, t.total_timesteps)
    data = _flatten(buf, k)
    size = data["obs"].shape[1]
    rows = torch.arange(k, device=t.device).unsqueeze(1)
    stopped = np.zeros(k, dtype=bool)
    mask = torch.ones(k, dtype=torch.float32, device=t.device)
    target = p.target_kl or None
    log = UpdateLog(k, t.device)
    for epoch in range(p.n_epochs):
        perms = _permutations(t.members, stopped, size, t.device)
        for start in range(0, size, p.batch_size):
            idx = perms[:, start: start + p.batch_size]
            loss, parts = losses(t.policy, p, data, rows, idx, clip_range)
            log.minibatch(epoch, ~stopped, loss, parts)
            kl = parts["kl"]
            if target is not None:  # SB3: the minibatch that crosses it is not applied
                now = ~stopped & (host(kl) > 1.5 * target)
                if now.any():
                    stopped |= now
                    mask = torch.as_tensor(~stopped, dtype=loss.dtype, device=t.device)
            active = ~stopped
            if not active.any():
                break
            t.adam.zero_grad()
            total = (loss * mask).sum()
            total.backward()  # type: ignore[no-untyped-call]
            t.policy.clip_grad_norm_(p.max_grad_norm)
            t.adam.step(lrs, active)
        if stopped.all():
            break
    for m in t.members:
        sb3_state.set_n_updates(m.agent, m.n_updates)
    log.record(t.members, buf, lrs, clip_range, t.policy.log_std)


def losses(policy: StackedPolicy, p: PPOConfig, data: Buffer, rows: torch.Tensor,
           idx: torch.Tensor, clip_range: float
           ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Each model's PPO loss ``(K,)`` on its minibatch ``idx``, and what SB3 logs of it.

    The second item holds ``(K,)`` tensors without gradient: the approximate KL
    (``kl``, which SB3's early stop reads) and the terms :class:`~.logs.UpdateLog`
    averages (``pg``, ``value``, ``entropy``, ``clip``: the clip fraction).
    """
    values, log_prob, entropy = policy.evaluate(data["obs"][rows, idx],
                                                data["actions"][rows, idx])
    adv = data["advantages"][rows, idx]
    if adv.shape[1] > 1:  # SB3 normalises the advantages per minibatch
        adv = (adv - adv.mean(dim=1, keepdim=True)) / (adv.std(dim=1, keepdim=True) + 1e-8)
    old_log_prob = data["log_probs"][rows, idx]
    ratio = torch.exp(log_prob - old_log_prob)
    loss_1 = adv * ratio
    loss_2 = adv * torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
    policy_loss = -torch.min(loss_1, loss_2).mean(dim=1)
    value_loss = ((data["returns"][rows, idx] - values) ** 2).mean(dim=1)  # F.mse_loss
    entropy_loss = -torch.mean(entropy, dim=1)
    loss = policy_loss + p.ent_coef * entropy_loss + p.vf_coef * value_loss
    with torch.no_grad():
        log_ratio = log_prob - old_log_prob
        kl = torch.mean((torch.exp(log_ratio) - 1) - log_ratio, dim=1)
        clip = torch.mean((torch.abs(ratio - 1) > clip_range).float(), dim=1)
    return loss, {"kl": kl, "pg": policy_loss.detach(), "value": value_loss.detach(),
                  "entropy": entropy_loss.detach(), "clip": clip}
