"""Leaner, bit-identical forward passes of SB3's MLP actor-critic for PPO's two hot loops.

SB3's ``ActorCriticPolicy.forward`` (called once per rollout step) and
``evaluate_actions`` (once per minibatch) go through ~10 ``nn.Module`` calls and build a
``torch.distributions.Normal`` each time. On a 64x64 network with a batch of 1-256 rows,
that Python overhead costs more than the arithmetic: measured on this machine (one
core, argument validation off as in training; ``bench/policy.py``), SB3's forward for 8
observations took ~280 us, this one ~180 us.

:func:`install` replaces the two methods on one policy instance with functions that run
the same torch kernels on the same tensors in the same order (``F.linear`` and
``torch.tanh`` are what ``nn.Linear`` and ``nn.Tanh`` call; the Gaussian's log density and
entropy are torch's own formulas), so actions, values, log-probabilities, losses and
gradients are bit for bit SB3's and a training run is unchanged
(``tests/train/test_lean.py`` checks all of them, and whole runs). Only the policy
object in memory changes: saved models are SB3's ``MlpPolicy`` as before.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable
from typing import Any

import torch
import torch.nn.functional as F
from torch import nn

#: log(sqrt(2 pi)), as torch's ``Normal.log_prob`` computes it.
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))
#: 0.5 + 0.5 log(2 pi), as torch's ``Normal.entropy`` computes it.
_ENTROPY_CONST = 0.5 + 0.5 * math.log(2 * math.pi)

Layers = list[tuple[torch.Tensor, torch.Tensor]]


def tanh_mlp(seq: nn.Module) -> Layers | None:
    """(weight, bias) of each layer of ``Linear, Tanh, Linear, Tanh, ...``, else None."""
    if not isinstance(seq, nn.Sequential):
        return None
    mods = list(seq)
    layers: Layers = [(m.weight, m.bias) for m in mods[::2]
                      if isinstance(m, nn.Linear) and m.bias is not None]
    if len(mods) % 2 or len(layers) != len(mods[::2]) \
            or not all(type(m) is nn.Tanh for m in mods[1::2]):
        return None
    return layers


def unsupported(policy: Any, *, coloured: bool = False) -> str | None:
    """Why :func:`install` cannot serve ``policy`` (None: it can).

    Served: exactly SB3's ``ActorCriticPolicy`` (``"MlpPolicy"``) on a flat Box
    observation, with the diagonal Gaussian, a shared flatten extractor, tanh hidden
    layers, no gSDE and no squashing. Anything else (the coloured-noise policy, gSDE,
    other activations) keeps SB3's own methods. ``coloured`` also accepts the
    coloured-noise policy (:class:`~infantroll.train.exploration.ColoredNoisePolicy`),
    whose network and Gaussian are SB3's and only whose draws differ: for a caller that
    makes the draws itself (the cohort trainer), never for :func:`install`.
    """
    from gymnasium import spaces
    from stable_baselines3.common.distributions import DiagGaussianDistribution
    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.torch_layers import FlattenExtractor

    from infantroll.train.exploration import ColoredGaussianDistribution, ColoredNoisePolicy

    policies: tuple[type, ...] = (ActorCriticPolicy, ColoredNoisePolicy) if coloured \
        else (ActorCriticPolicy,)
    dists: tuple[type, ...] = (DiagGaussianDistribution, ColoredGaussianDistribution) \
        if coloured else (DiagGaussianDistribution,)
    checks = [
        (type(policy) in policies, "not SB3's plain ActorCriticPolicy"),
        (type(policy.action_dist) in dists, "not a diagonal Gaussian"),
        (not policy.use_sde and not policy.squash_output, "gSDE or squashed actions"),
        (isinstance(policy.observation_space, spaces.Box)
         and len(policy.observation_space.shape) == 1, "not a flat Box observation"),
        (policy.share_features_extractor
         and type(policy.features_extractor) is FlattenExtractor, "not a shared flatten "
         "extractor"),
        (tanh_mlp(policy.mlp_extractor.policy_net) is not None
         and tanh_mlp(policy.mlp_extractor.value_net) is not None, "not a tanh MLP"),
    ]
    return next((why for ok, why in checks if not ok), None)


def _latents(obs: torch.Tensor, pi: Layers, vf: Layers) -> tuple[torch.Tensor, torch.Tensor]:
    # SB3: preprocess_obs (Box -> float), FlattenExtractor (a no-op on 2-D input), then
    # MlpExtractor's actor, then its critic.
    features = obs.float()
    latent_pi = features
    for weight, bias in pi:
        latent_pi = torch.tanh(F.linear(latent_pi, weight, bias))
    latent_vf = features
    for weight, bias in vf:
        latent_vf = torch.tanh(F.linear(latent_vf, weight, bias))
    return latent_pi, latent_vf


def _gaussian(policy: Any, latent_pi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    # DiagGaussianDistribution.proba_distribution, then Normal's broadcast_all.
    mean = F.linear(latent_pi, policy.action_net.weight, policy.action_net.bias)
    scale = torch.ones_like(mean) * policy.log_std.exp()
    # torch leaves broadcast_tensors unannotated
    mean, scale = torch.broadcast_tensors(mean, scale)  # type: ignore[no-untyped-call]
    return mean, scale


def gaussian_log_prob(actions: torch.Tensor, mean: torch.Tensor,
                      scale: torch.Tensor) -> torch.Tensor:
    """Log density as torch's ``Normal.log_prob`` computes it, summed over the last axis.

    SB3's ``sum_independent_dims`` of a diagonal Gaussian; any leading axes (rows, or the
    cohort's models and steps) are kept.
    """
    var = scale**2
    log_scale = scale.log()
    per_dim = -((actions - mean) ** 2) / (2 * var) - log_scale - _LOG_SQRT_2PI
    return per_dim.sum(dim=-1)


def gaussian_entropy(scale: torch.Tensor) -> torch.Tensor:
    """Entropy as torch's ``Normal.entropy`` computes it, summed over the last axis."""
    return (_ENTROPY_CONST + torch.log(scale)).sum(dim=-1)


def _forward(policy: Any, pi: Layers, vf: Layers, original: Callable[..., Any]
             ) -> Callable[..., Any]:
    def forward(obs: torch.Tensor, deterministic: bool = False) -> Any:
        if deterministic or obs.dim() != 2:
            return original(obs, deterministic)
        latent_pi, latent_vf = _latents(obs, pi, vf)
        values = F.linear(latent_vf, policy.value_net.weight, policy.value_net.bias)
        mean, scale = _gaussian(policy, latent_pi)
        # Normal.rsample: standard normal noise from torch's global generator.
        eps = torch.empty(mean.shape, dtype=mean.dtype, device=mean.device).normal_()
        actions = mean + eps * scale
        return actions, values, gaussian_log_prob(actions, mean, scale)

    return forward


def _evaluate_actions(policy: Any, pi: Layers, vf: Layers, original: Callable[..., Any]
                      ) -> Callable[..., Any]:
    def evaluate_actions(obs: torch.Tensor, actions: torch.Tensor) -> Any:
        if obs.dim() != 2 or actions.dim() != 2:
            return original(obs, actions)
        latent_pi, latent_vf = _latents(obs, pi, vf)
        mean, scale = _gaussian(policy, latent_pi)
        log_prob = gaussian_log_prob(actions, mean, scale)
        values = F.linear(latent_vf, policy.value_net.weight, policy.value_net.bias)
        entropy = gaussian_entropy(scale)
        return values, log_prob, entropy

    return evaluate_actions


def install(policy: Any) -> bool:
    """Give ``policy`` the lean ``forward`` and ``evaluate_actions``; False if unsupported.

    The replacements hold the policy's own parameter tensors, which SB3's optimizer
    updates in place, so they stay valid for the whole run. A deterministic forward (and
    any input of another shape) goes to SB3's own method. Idempotent.
    """
    if getattr(policy, "_lean_installed", False):
        return True
    if unsupported(policy) is not None:
        return False
    pi = tanh_mlp(policy.mlp_extractor.policy_net)
    vf = tanh_mlp(policy.mlp_extractor.value_net)
    assert pi is not None and vf is not None
    forward = _forward(policy, pi, vf, policy.forward)
    evaluate = _evaluate_actions(policy, pi, vf, policy.evaluate_actions)
    if not _agrees(policy, forward, evaluate):
        warnings.warn("infantroll.train.lean: the lean policy passes differ from this "
                      "SB3/torch version's own; training uses SB3's (same results, slower)",
                      stacklevel=2)
        return False
    # Instance attributes win over the class's methods, and nn.Module.__call__ looks
    # ``forward`` up on the instance.
    policy.forward = forward
    policy.evaluate_actions = evaluate
    policy._lean_installed = True
    return True


def _agrees(policy: Any, forward: Callable[..., Any], evaluate: Callable[..., Any]) -> bool:
    """Whether both lean passes equal SB3's bit for bit on a random batch of this policy.

    A guard against another SB3 or torch version computing its passes differently; torch's
    global RNG is left as it was, so a run's random stream is untouched.
    """
    rng = torch.get_rng_state()
    try:
        generator = torch.Generator().manual_seed(0)
        obs = torch.randn((4, *policy.observation_space.shape), generator=generator,
                          dtype=torch.float64)
        with torch.no_grad():
            torch.manual_seed(0)
            want = type(policy).forward(policy, obs)
            torch.manual_seed(0)
            got = forward(obs)
            actions = want[0]
            want = (*want, *type(policy).evaluate_actions(policy, obs, actions))
            got = (*got, *evaluate(obs, actions))
        return all(a.shape == b.shape and a.dtype == b.dtype and torch.equal(a, b)
                   for a, b in zip(want, got, strict=True))
    finally:
        torch.set_rng_state(rng)
