"""Each member's TensorBoard log: the scalars SB3's ``PPO`` logs, computed per model.

A plain run's ``tb/ppo_<n>`` gets, after each rollout, SB3's ``rollout/ep_rew_mean``,
``rollout/ep_len_mean``, ``rollout/success_rate`` and ``time/fps``, the episode metrics
callback's scalars and the previous update's ``train/*`` values, all at the rollout's
timesteps. A member logs the same through its own SB3 object's logger
(:func:`~infantroll.train.sb3_state.start_logging`): its episodes from its own worlds'
infos and its ``train/*`` values from its own minibatches.

:class:`UpdateLog` gathers an update's diagnostics as ``(K,)`` tensors, one set per
minibatch for all models at once, and turns them into SB3's numbers at the update's
end with one copy to the host (:func:`to_host`). It only reads tensors the update computed (under
``no_grad``) and draws no random numbers, so no trained number depends on it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch
from stable_baselines3.common.utils import explained_variance

from infantroll.torchutil import host
from infantroll.train import sb3_state

if TYPE_CHECKING:
    from infantroll.train.cohort.members import Member
    from infantroll.train.cohort.rollout import Buffer

#: The minibatch values SB3 averages over an update, by the tag they are logged under.
AVERAGED = {"pg": "train/policy_gradient_loss", "value": "train/value_loss",
            "entropy": "train/entropy_loss", "clip": "train/clip_fraction"}


def start(members: list[Member]) -> None:
    """Open every member's TensorBoard log in its run folder, as its ``learn`` would."""
    from infantroll.runfolder import TB_DIR

    for m in members:
        m.agent.num_timesteps = m.num_timesteps
        sb3_state.start_logging(m.agent, str(m.run_dir / TB_DIR), fresh=m.num_timesteps == 0)
        m.metrics.init_callback(m.agent)  # its scalars into the new logger, as in learn()


def dump_rollout(members: list[Member], iteration: int) -> None:
    """After a rollout: each member's SB3 rollout scalars, and everything recorded since.

    As SB3's ``learn``, before the update: the previous update's ``train/*`` values are
    written at this rollout's timesteps.
    """
    for m in members:
        m.agent.dump_logs(iteration)


class UpdateLog:
    """One update's ``train/*`` values of every model, as SB3's ``PPO.train`` logs them.

    SB3 averages the policy-gradient, value and entropy losses and the clip fraction over
    every minibatch it evaluated (across epochs, including one whose KL stopped the
    update), ``approx_kl`` over the minibatches of its last epoch, and logs the last
    minibatch's ``loss``. Here a model stopped by its KL is counted no further.
    """

    def __init__(self, k: int, device: torch.device) -> None:
        self.k = k
        self._rows: dict[str, list[torch.Tensor]] = {name: [] for name in (*AVERAGED, "kl")}
        self._counted: list[np.ndarray] = []  # (K,) which models each minibatch counts for
        self._epoch: list[int] = []  # the epoch of each minibatch
        self._loss = torch.zeros(k, device=device)

    @torch.no_grad()
    def minibatch(self, epoch: int, counted: np.ndarray, loss: torch.Tensor,
                  parts: dict[str, torch.Tensor]) -> None:
        """A minibatch's ``(K,)`` values (``parts``: :data:`AVERAGED`'s and ``kl``)."""
        for name, rows in self._rows.items():
            rows.append(parts[name].detach())
        self._counted.append(counted.copy())
        self._epoch.append(epoch)
        mask = torch.as_tensor(counted, device=loss.device)
        self._loss = torch.where(mask, loss.detach(), self._loss)

    def record(self, members: list[Member], buf: Buffer, lrs: list[float],
               clip_range: float, log_std: torch.Tensor) -> None:
        """Record each member's ``train/*`` values of this update in its logger."""
        counted = np.stack(self._counted)  # (M, K)
        names = list(self._rows)
        with torch.no_grad():
            *stacked, loss, std, values, returns = to_host(
                [torch.stack(self._rows[name]) for name in names]
                + [self._loss, torch.exp(log_std.detach()).mean(dim=1), buf["values"],
                   buf["returns"]])
        per_minibatch = dict(zip(names, stacked, strict=True))
        epochs = np.asarray(self._epoch)
        ev = [explained_variance(values[:, j].reshape(-1), returns[:, j].reshape(-1))
              for j in range(self.k)]
        for j, m in enumerate(members):
            rows = counted[:, j]
            last = rows & (epochs == epochs[rows].max())  # the model's last epoch
            logger = m.agent.logger
            logger.record("train/learning_rate", lrs[j])
            for name, tag in AVERAGED.items():
                logger.record(tag, np.mean(per_minibatch[name][rows, j].astype(np.float64)))
            logger.record("train/approx_kl", np.mean(per_minibatch["kl"][last, j]))
            logger.record("train/loss", float(loss[j]))
            logger.record("train/explained_variance", ev[j])
            logger.record("train/std", float(std[j]))
            logger.record("train/n_updates", m.n_updates, exclude="tensorboard")
            logger.record("train/clip_range", clip_range)


def to_host(tensors: list[torch.Tensor]) -> list[np.ndarray]:
    """Host copies of float32 ``tensors`` in one transfer (one sync on a device)."""
    flat = host(torch.cat([t.reshape(-1).float() for t in tensors]))
    out, start = [], 0
    for t in tensors:
        out.append(flat[start: start + t.numel()].reshape(t.shape))
        start += t.numel()
    return out
