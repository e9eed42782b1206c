"""Play one episode of a frozen policy and record what the analysis needs, at 100 Hz."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from infantroll.env import RollEnv

Policy = Callable[[np.ndarray], np.ndarray]
Observer = Callable[[RollEnv], None]
#: Evaluation episode ``i`` is reset with seed ``FIRST_EVAL_SEED + i`` (as the authors do).
FIRST_EVAL_SEED = 1000
#: How actions are chosen: the policy's mean (the paper's success rates) or sampled from
#: its Gaussian (the authors' pattern collector).
ACTION_MODES: tuple[str, ...] = ("deterministic", "sampled")


@dataclass(frozen=True)
class EpisodeTrace:
    """One recorded episode; arrays hold ``length + 1`` samples (reset sample first)."""

    seed: int
    rho: np.ndarray
    ctrl: np.ndarray
    sites: np.ndarray
    lateral_axis: np.ndarray
    success: bool
    episode_return: float
    dt: float
    touch: np.ndarray | None = None

    @property
    def length(self) -> int:
        """Control steps taken."""
        return int(self.rho.shape[0] - 1)

    def first_time(self, threshold: float) -> float:
        """Seconds from the first observation to the first sample with rho >= threshold."""
        hits = np.flatnonzero(self.rho >= threshold)
        return float(hits[0] * self.dt) if hits.size else float("nan")


class SampledPolicy:
    """Actions sampled from a PPO policy's Gaussian with its own, reseedable generator.

    SB3's ``predict(deterministic=False)`` draws from torch's global generator, so an
    episode's actions would depend on everything run before it. Here every episode
    reseeds a private generator (:meth:`reseed`, called with the episode seed), so the
    same seed gives the same sampled episode, run after run. Actions are clipped to the
    action space, as ``predict`` does.
    """

    def __init__(self, policy: object) -> None:
        import torch

        self._policy = policy
        self._generator = torch.Generator(device="cpu")
        space = policy.action_space  # type: ignore[attr-defined]
        self._low, self._high, self._shape = space.low, space.high, space.shape
        self._mean = mean_action(policy)

    def reseed(self, seed: int) -> None:
        """Restart the action noise from ``seed``."""
        self._generator.manual_seed(int(seed))

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        """One sampled action for ``obs``."""
        import torch

        policy = self._policy
        with torch.no_grad():
            if self._mean is not None:
                mean = self._mean(obs)
                # DiagGaussianDistribution's scale: ones_like(mean) * exp(log_std)
                std = torch.ones_like(mean) * policy.log_std.exp()  # type: ignore[attr-defined]
            else:
                tensor, _ = policy.obs_to_tensor(obs)  # type: ignore[attr-defined]
                dist = policy.get_distribution(tensor).distribution  # type: ignore[attr-defined]
                mean, std = dist.mean, dist.stddev
            noise = torch.randn(mean.shape, generator=self._generator)
            action = (mean + std * noise).cpu().numpy().reshape(self._shape)
        return np.clip(action, self._low, self._high)


def mean_action(policy: Any) -> Callable[[np.ndarray], Any] | None:
    """``obs -> mean action`` (a (1, nu) tensor) by the modules SB3's ``predict`` runs.

    The same layers on the same (1, obs) float32 tensor, so the same bits as
    ``predict(obs, deterministic=True)`` before its clipping, without its per-call
    checks, value head and distribution object (65 against 215 us per call, side by
    side on a loaded 2-core machine).
    None for a policy whose mean is not the plain Gaussian's (gSDE, squashed output):
    those go through SB3's own calls.
    """
    import torch
    from stable_baselines3.common.distributions import DiagGaussianDistribution

    if not isinstance(getattr(policy, "action_dist", None), DiagGaussianDistribution) \
            or getattr(policy, "squash_output", True):
        return None
    size = int(np.prod(policy.observation_space.shape))

    def mean(obs: np.ndarray) -> Any:
        x = torch.as_tensor(obs, dtype=torch.float32).reshape(1, size)
        features = policy.extract_features(x, policy.pi_features_extractor)
        return policy.action_net(policy.mlp_extractor.forward_actor(features))

    return mean


def load_policy(run_dir: Path, model_path: Path | None = None,
                actions: str = "deterministic") -> Policy:
    """A run's saved policy as a plain ``obs -> action`` function.

    Safe on folders from elsewhere: the network is built from ``run_dir/config.toml``
    and only the weights are read from ``model_path`` (default ``run_dir/model.zip``),
    without unpickling (:func:`infantroll.train.policy.load_policy_weights`).
    ``actions="deterministic"`` returns the mean action, equal to SB3's
    ``PPO.load(...).predict(obs, deterministic=True)``; ``"sampled"`` a
    :class:`SampledPolicy` (reseeded per episode by :func:`run_episode`).
    """
    from infantroll.runfolder import CONFIG_FILE, MODEL_FILE
    from infantroll.train.config import load_config
    from infantroll.train.policy import load_policy_weights

    if actions not in ACTION_MODES:
        raise ValueError(f"actions={actions!r} is not allowed; expected one of "
                         f"{list(ACTION_MODES)}")
    run_dir = Path(run_dir)
    if not (run_dir / CONFIG_FILE).is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder (no {CONFIG_FILE}); "
                                "train one with `infantroll train --out DIR`")
    policy = load_policy_weights(load_config(run_dir / CONFIG_FILE),
                                 Path(model_path) if model_path else run_dir / MODEL_FILE)
    if actions == "sampled":
        return SampledPolicy(policy)
    mean = mean_action(policy)
    if mean is None:
        def predict(obs: np.ndarray) -> np.ndarray:
            action, _ = policy.predict(obs, deterministic=True)
            return action

        return predict
    import torch

    space = policy.action_space

    def act(obs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            action = mean(obs).numpy().reshape(space.shape)
        return np.clip(action, space.low, space.high)  # as predict clips a Box action

    return act


def run_episode(env: RollEnv, policy: Policy, seed: int,
                observer: Observer | None = None) -> EpisodeTrace:
    """Reset with ``seed``, act until the episode ends, and record it.

    ``observer(env)`` is called after the reset and after every step (e.g. to render).
    A policy with a ``reseed`` method (:class:`SampledPolicy`) is reseeded with
    ``seed`` first, so a sampled episode depends only on its seed.
    """
    reseed = getattr(policy, "reseed", None)
    if reseed is not None:
        reseed(seed)
    steps = env.config.max_steps
    rho = np.full(steps + 1, np.nan)
    ctrl = np.zeros((steps + 1, env.model.nu), dtype=np.float32)
    sites = np.full((steps + 1, *env.site_positions().shape), np.nan, dtype=np.float32)
    touch_block = env.obs_layout.get("touch")
    touch = (None if touch_block is None else
             np.full((steps + 1, touch_block.stop - touch_block.start), np.nan, np.float32))
    obs, info = env.reset(seed=seed)
    lateral = env.lateral_axis()
    rho[0], sites[0] = info["rho"], env.site_positions()
    if touch is not None:
        touch[0] = obs[touch_block]
    if observer is not None:
        observer(env)
    total, success, t = 0.0, False, 0
    for t in range(1, steps + 1):
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        rho[t], sites[t], ctrl[t] = info["rho"], env.site_positions(), env.data.ctrl
        if touch is not None:
            touch[t] = obs[touch_block]
        if observer is not None:
            observer(env)
        if terminated or truncated:
            success = bool(info["is_success"])
            break
    n = t + 1
    return EpisodeTrace(seed, rho[:n], ctrl[:n], sites[:n], lateral, success, total,
                        env.config.ctrl_dt, None if touch is None else touch[:n])
