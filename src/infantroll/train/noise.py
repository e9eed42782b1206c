"""Coloured exploration noise: per-env 1/f^beta sequences and the exponent's schedule.

The sequences come from ``colorednoise`` (Gaussian, unit variance, power spectrum
proportional to 1/f^beta along time). Each environment draws a fresh sequence at the
start of each of its episodes, from its own generator seeded by the run's seed, so a run
is reproducible and the envs' noises are independent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import colorednoise
import numpy as np


@dataclass(frozen=True)
class NoiseSchedule:
    """The noise exponent as a linear function of training progress.

    ``beta_at(t)`` goes from ``start`` at timestep 0 to ``end`` at ``total_timesteps`` (the
    run's budget) and stays at ``end`` after it; ``start == end`` is a constant exponent.
    """

    start: float
    end: float
    total_timesteps: int

    def beta_at(self, timesteps: int) -> float:
        """Exponent after ``timesteps`` of training."""
        fraction = min(max(timesteps / self.total_timesteps, 0.0), 1.0)
        return float(self.start + (self.end - self.start) * fraction)


class ColoredNoiseProcess:
    """Unit-variance 1/f^beta noise, one sequence per env and episode.

    Parameters
    ----------
    beta : float
        Spectral exponent (0 white, 1 pink, 2 red); changing :attr:`beta` affects the
        sequences drawn from then on.
    action_dim : int
        Independent noise channels per env.
    length : int
        Samples per sequence (the episode limit); an env that uses them all before its
        episode ends continues with a fresh sequence.
    seed : int
        Env ``i`` draws from ``SeedSequence(seed, spawn_key=(i,))``.
    n_envs : int
        Number of envs (:meth:`resize` changes it).
    """

    def __init__(self, beta: float, action_dim: int, length: int, seed: int,
                 n_envs: int = 1) -> None:
        self.beta = float(beta)
        self.action_dim = int(action_dim)
        self.length = int(length)
        self.seed = int(seed)
        self._rngs: list[np.random.Generator] = []
        self._seqs = np.zeros((0, self.action_dim, self.length))
        self._pos = np.zeros(0, dtype=np.int64)
        self.resize(n_envs)

    @property
    def n_envs(self) -> int:
        """Number of envs served."""
        return len(self._rngs)

    def resize(self, n_envs: int) -> None:
        """Serve ``n_envs`` envs; every env starts afresh from its seeded generator."""
        self._rngs = [np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(i,)))
                      for i in range(int(n_envs))]
        self._seqs = np.zeros((n_envs, self.action_dim, self.length))
        # A position at ``length`` means "draw a fresh sequence before the next sample".
        self._pos = np.full(n_envs, self.length, dtype=np.int64)

    def get_state(self) -> dict[str, Any]:
        """Generators, current sequences and positions (plain numbers and arrays)."""
        return {"beta": self.beta, "rngs": [_plain(r.bit_generator.state) for r in self._rngs],
                "seqs": self._seqs.copy(), "pos": self._pos.copy()}

    def set_state(self, state: dict[str, Any]) -> None:
        """Continue exactly from a :meth:`get_state` of a process of the same shape."""
        seqs = np.asarray(state["seqs"], dtype=float)
        if seqs.shape != self._seqs.shape:
            raise ValueError(f"saved noise of shape {seqs.shape}, this process has "
                             f"{self._seqs.shape}")
        self.beta = float(state["beta"])
        for rng, saved in zip(self._rngs, state["rngs"], strict=True):
            rng.bit_generator.state = saved
        self._seqs = seqs.copy()
        self._pos = np.asarray(state["pos"], dtype=np.int64).copy()

    def reset(self, episode_starts: np.ndarray | None = None) -> None:
        """Start fresh sequences for the envs flagged in ``episode_starts`` (None: all)."""
        if episode_starts is None:
            self._pos[:] = self.length
            return
        mask = np.asarray(episode_starts, dtype=bool).reshape(-1)
        if mask.shape[0] != self.n_envs:
            raise ValueError(f"episode_starts has {mask.shape[0]} flags for {self.n_envs} envs")
        self._pos[mask] = self.length

    def _draw(self, env: int) -> None:
        self._seqs[env] = colorednoise.powerlaw_psd_gaussian(
            self.beta, (self.action_dim, self.length), random_state=self._rngs[env])
        self._pos[env] = 0

    def sample(self) -> np.ndarray:
        """The next sample of every env's sequence, shape ``(n_envs, action_dim)``."""
        for env in np.flatnonzero(self._pos >= self.length):
            self._draw(int(env))
        out = self._seqs[np.arange(self.n_envs), :, self._pos]
        self._pos += 1
        return out


def _plain(value: Any) -> Any:
    # numpy's bit-generator state is a nested dict of ints and strings; keep it that way
    # (no numpy scalars), so it can be stored without pickling.
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value.item() if isinstance(value, np.generic) else value
