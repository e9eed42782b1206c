"""The ``K`` networks of a cohort as stacked tensors: one batched matmul per layer.

:class:`StackedPolicy` holds the weights of ``K`` SB3 ``MlpPolicy`` networks as
``(K, ...)`` tensors and computes, per model, the torch kernels SB3's (lean,
:mod:`infantroll.train.lean`) passes compute, batched over the model axis: the rollout's
per-step action sample, the rollout's values and log-probabilities in one pass after it,
and the update's ``evaluate_actions``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import torch

from infantroll.train.cohort.support import CohortError
from infantroll.train.lean import gaussian_entropy, gaussian_log_prob, tanh_mlp, unsupported


def gradient(p: torch.Tensor) -> torch.Tensor:
    """The gradient of a stacked parameter (raises if ``backward()`` has not run)."""
    if p.grad is None:
        raise CohortError("a stacked parameter has no gradient; call backward() first")
    return p.grad


def _linear(x: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
    """``F.linear`` of every model at once: ``x (K, B, in)``, ``weight (K, out, in)``."""
    if weight.shape[1] == 1:
        # A one-output layer: torch runs F.linear as a matrix-vector product, whose
        # numbers this form of bmm gives (baddbmm's differ in the last bit).
        return torch.bmm(weight, x.transpose(1, 2)).transpose(1, 2) + bias.unsqueeze(1)
    return torch.baddbmm(bias.unsqueeze(1), x, weight.transpose(1, 2))


class StackedPolicy:
    """The weights of ``K`` SB3 ``MlpPolicy`` networks as ``(K, ...)`` tensors on ``device``.

    ``params`` follows ``policy.named_parameters()`` (``names``), which is also the order
    of SB3's gradient clipping. Every pass computes, per model, the torch kernels SB3's
    (lean) passes compute, batched over the model axis.
    """

    def __init__(self, policies: Sequence[Any], device: torch.device | str = "cpu") -> None:
        for k, policy in enumerate(policies):
            # The coloured-noise policy is SB3's network; the rollout makes its draws.
            why = unsupported(policy, coloured=True)
            if why:
                raise CohortError(f"model {k}'s policy is {why}; the cohort trains SB3's "
                                  "MlpPolicy only")
        self.names = [name for name, _ in policies[0].named_parameters()]
        # On ``device`` (stack makes a new tensor: no memory shared with SB3's policies).
        self.params = [torch.stack([dict(p.named_parameters())[name].detach()
                                    for p in policies]).to(device).requires_grad_(True)
                       for name in self.names]
        index = {name: i for i, name in enumerate(self.names)}
        first = policies[0]

        def layers(seq: Any, prefix: str) -> list[tuple[int, int]]:
            found = tanh_mlp(seq)
            assert found is not None
            return [(index[f"{prefix}.{j}.weight"], index[f"{prefix}.{j}.bias"])
                    for j in range(0, 2 * len(found), 2)]

        self._pi = layers(first.mlp_extractor.policy_net, "mlp_extractor.policy_net")
        self._vf = layers(first.mlp_extractor.value_net, "mlp_extractor.value_net")
        self._action = (index["action_net.weight"], index["action_net.bias"])
        self._value = (index["value_net.weight"], index["value_net.bias"])
        self._log_std = index["log_std"]
        self.num_models = len(policies)

    @property
    def log_std(self) -> torch.Tensor:
        """The models' log standard deviations ``(K, nu)`` (SB3's ``policy.log_std``)."""
        return self.params[self._log_std]

    def _mlp(self, features: torch.Tensor, layers: list[tuple[int, int]]) -> torch.Tensor:
        p = self.params
        for w, b in layers:
            features = torch.tanh(_linear(features, p[w], p[b]))
        return features

    def _latents(self, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        features = obs.float()
        return self._mlp(features, self._pi), self._mlp(features, self._vf)

    def _gaussian(self, latent_pi: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        w, b = self._action
        mean = _linear(latent_pi, self.params[w], self.params[b])
        scale = torch.ones_like(mean) * self.params[self._log_std].exp().unsqueeze(1)
        return mean, scale

    def _values_exact(self, latent_vf: torch.Tensor) -> torch.Tensor:
        # Per model, as F.linear computes it for any batch size (bmm matches it only for
        # batches of 8 and more). That matters only on the CPU, whose kernels SB3's
        # numbers are; elsewhere one batched product instead of K kernel launches.
        w, b = self._value
        if self.params[w].device.type != "cpu":
            return _linear(latent_vf, self.params[w], self.params[b])[..., 0]
        return torch.stack([torch.nn.functional.linear(latent_vf[k], self.params[w][k],
                                                       self.params[b][k])[:, 0]
                            for k in range(self.num_models)])

    @torch.no_grad()
    def sample(self, obs: torch.Tensor, generators: Sequence[torch.Generator | None],
               eps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The rollout's per-step pass: sampled actions and their means ``(K, N, nu)``.

        Model ``k``'s standard-normal draw comes from ``generators[k]``, as SB3's rollout
        draws it from torch's global generator, into ``eps[k]`` (``eps``: a ``(K, N, nu)``
        CPU buffer the caller keeps); where ``generators[k]`` is None the caller has put
        model ``k``'s draw (its coloured noise) into ``eps[k]``. The generators are CPU
        ones (they continue a plain run's CPU stream, and their states are what
        checkpoints save), so on another device the draw is copied over: the same
        numbers on every device, at the cost of one small copy per control step. The
        values and log-probabilities, which no action depends on, are left to
        :meth:`rollout_values`, once per rollout.
        """
        w, b = self._action
        mean = _linear(self._mlp(obs.float(), self._pi), self.params[w], self.params[b])
        for k, g in enumerate(generators):
            if g is not None:
                eps[k].normal_(generator=g)
        # The standard deviations broadcast over the worlds: the products of SB3's
        # materialised ``ones * std``, which equals ``std`` exactly, element for element.
        std = self.params[self._log_std].exp().unsqueeze(1)
        return mean + eps.to(mean.device) * std, mean

    @torch.no_grad()
    def rollout_values(self, obs: torch.Tensor, actions: torch.Tensor, mean: torch.Tensor
                       ) -> tuple[torch.Tensor, torch.Tensor]:
        """Values and log-probabilities ``(T, K, N)`` of a whole rollout in one pass.

        ``obs (T, K, N, obs_dim)``, ``actions`` and ``mean`` ``(T, K, N, nu)`` as
        :meth:`sample` gave them. SB3's formulas (``predict_values``, ``Normal.log_prob``),
        batched over the rollout's steps: equal to SB3's per-step numbers up to float
        rounding (a matmul of ``T x N`` rows is not the per-step one in the last bits).
        """
        steps, k, n = obs.shape[:3]
        rows = obs.movedim(1, 0).reshape(k, steps * n, obs.shape[-1])
        latent_vf = self._mlp(rows.float(), self._vf)
        w, b = self._value
        values = _linear(latent_vf, self.params[w], self.params[b])[..., 0]
        values = values.reshape(k, steps, n).movedim(0, 1)
        scale = torch.ones_like(mean) * self.params[self._log_std].exp().view(1, k, 1, -1)
        return values, gaussian_log_prob(actions, mean, scale)

    @torch.no_grad()
    def value_of(self, k: int, obs: torch.Tensor) -> torch.Tensor:
        """Model ``k``'s values of ``obs (B, obs_dim)``, ``(B, 1)``, through ``F.linear``."""
        p, linear = self.params, torch.nn.functional.linear
        latent = obs.float()
        for w, b in self._vf:
            latent = torch.tanh(linear(latent, p[w][k], p[b][k]))
        w, b = self._value
        return linear(latent, p[w][k], p[b][k])

    @torch.no_grad()
    def values(self, obs: torch.Tensor) -> torch.Tensor:
        """State values ``(K, N)`` (SB3's ``predict_values``)."""
        return self._values_exact(self._latents(obs)[1])

    def evaluate(self, obs: torch.Tensor, actions: torch.Tensor
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """SB3's ``evaluate_actions`` of every model: values, log-probs, entropies ``(K, B)``."""
        latent_pi, latent_vf = self._latents(obs)
        mean, scale = self._gaussian(latent_pi)
        log_prob = gaussian_log_prob(actions, mean, scale)
        w, b = self._value
        values = _linear(latent_vf, self.params[w], self.params[b])[..., 0]
        entropy = gaussian_entropy(scale)
        return values, log_prob, entropy

    def clip_grad_norm_(self, max_norm: float) -> torch.Tensor:
        """``torch.nn.utils.clip_grad_norm_`` of each model's own gradients; the norms."""
        k = self.num_models
        grads = [gradient(p) for p in self.params]
        norms = torch.stack([torch.linalg.vector_norm(g.reshape(k, -1), 2, dim=1)
                             for g in grads], dim=1)
        total = torch.linalg.vector_norm(norms, 2, dim=1)
        coef = torch.clamp(max_norm / (total + 1e-6), max=1.0)
        for g in grads:
            g.mul_(coef.view(k, *([1] * (g.dim() - 1))))
        return total

    def copy_into(self, k: int, policy: Any) -> None:
        """Write model ``k``'s weights into an SB3 policy of the same architecture."""
        with torch.no_grad():
            named = dict(policy.named_parameters())
            for name, p in zip(self.names, self.params, strict=True):
                named[name].copy_(p[k])
