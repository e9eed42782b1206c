"""Random network distillation (Burda et al. 2018): a novelty bonus for PPO.

A fixed random network (target) embeds the next observation; a predictor network is
trained to match it. Its error is high on observations unlike those seen so far and falls
on states seen repeatedly. As in the paper, observations are normalised by a running
mean and std (clipped to +-5) and the intrinsic reward is divided by a running std of
the discounted intrinsic return.

No maintained package fits here: ``rllte-core`` (RLeXplore) pins torch, gymnasium and
matplotlib versions that conflict with this project's, and its SB3 callback adds the bonus
to the advantages after GAE rather than to the rewards before it.
"""

from __future__ import annotations

import numpy as np
import torch
from stable_baselines3.common.running_mean_std import RunningMeanStd
from torch import nn


def _mlp(n_in: int, hidden: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, hidden), nn.LeakyReLU(), nn.Linear(hidden, hidden),
                         nn.LeakyReLU(), nn.Linear(hidden, n_out))


class RND(nn.Module):
    """Target and predictor networks with their normalisation statistics.

    Parameters
    ----------
    obs_dim : int
        Observation size.
    seed : int
        Seeds both networks' initialisation (without touching torch's global generator,
        so the PPO agent's own random stream is unchanged).
    gamma : float
        Discount of the intrinsic return whose running std scales the reward.
    hidden, embed : int
        Widths of the hidden layers and of the embedding.
    lr : float
        Predictor learning rate (Adam).
    epochs, batch_size : int
        Predictor updates per :meth:`update` call.
    """

    def __init__(self, obs_dim: int, seed: int, *, gamma: float = 0.99, hidden: int = 128,
                 embed: int = 64, lr: float = 1e-3, epochs: int = 4,
                 batch_size: int = 256) -> None:
        super().__init__()
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            self.target = _mlp(obs_dim, hidden, embed)
            self.predictor = _mlp(obs_dim, hidden, embed)
        for param in self.target.parameters():
            param.requires_grad_(False)
        self.optimizer = torch.optim.Adam(self.predictor.parameters(), lr=lr)
        self.gamma = gamma
        self.epochs = epochs
        self.batch_size = batch_size
        self.obs_rms = RunningMeanStd(shape=(obs_dim,))
        self.return_rms = RunningMeanStd(shape=())
        self._return: np.ndarray | None = None
        self._rng = np.random.default_rng(seed)

    def _normalise(self, obs: np.ndarray) -> torch.Tensor:
        scaled = (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + 1e-8)
        return torch.as_tensor(np.clip(scaled, -5.0, 5.0), dtype=torch.float32)

    def error(self, obs: np.ndarray) -> np.ndarray:
        """Raw prediction error (mean squared, per observation) of ``obs[..., obs_dim]``."""
        flat = obs.reshape(-1, obs.shape[-1])
        with torch.no_grad():
            x = self._normalise(flat)
            err = ((self.predictor(x) - self.target(x)) ** 2).mean(dim=1)
        return err.numpy().reshape(obs.shape[:-1])

    def rewards(self, next_obs: np.ndarray) -> np.ndarray:
        """Normalised intrinsic rewards of a rollout ``(n_steps, n_envs, obs_dim)``.

        Updates the observation statistics first (with this rollout) and the return
        statistics with this rollout's discounted intrinsic returns (non-episodic: novelty
        carries over episode ends, as in the paper); returns ``(n_steps, n_envs)``.
        """
        self.obs_rms.update(next_obs.reshape(-1, next_obs.shape[-1]))
        raw = self.error(next_obs)
        if self._return is None or self._return.shape != raw.shape[1:]:
            self._return = np.zeros(raw.shape[1:])
        returns = np.empty_like(raw)
        for t in range(raw.shape[0]):
            self._return = self._return * self.gamma + raw[t]
            returns[t] = self._return
        self.return_rms.update(returns.reshape(-1))
        return raw / np.sqrt(self.return_rms.var + 1e-8)

    def update(self, next_obs: np.ndarray) -> float:
        """Train the predictor on ``next_obs``; returns the mean loss of the last epoch."""
        x = self._normalise(next_obs.reshape(-1, next_obs.shape[-1]))
        with torch.no_grad():
            y = self.target(x)
        loss_value = float("nan")
        for _ in range(self.epochs):
            order = self._rng.permutation(len(x))
            losses = []
            for start in range(0, len(x), self.batch_size):
                idx = torch.as_tensor(order[start:start + self.batch_size])
                loss = ((self.predictor(x[idx]) - y[idx]) ** 2).mean()
                self.optimizer.zero_grad()
                loss.backward()
                self.optimizer.step()
                losses.append(loss.item())
            loss_value = float(np.mean(losses))
        return loss_value
