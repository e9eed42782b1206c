"""Cohort training: K PPO models learn in lockstep in one process, each its preset's learner.

A cohort is ``K`` run configurations that share every PPO setting and the budget (they
differ in seed, and may differ in the task, e.g. the body age). Each model keeps what a
plain run has: its own policy and value networks, Adam state, rollout buffer, RNG
streams, seed and run folder (``config.toml``, ``progress.csv`` with the same columns,
checkpoints, ``meta.json``, ``model.zip``). What is batched:

* the physics of all ``K x N`` worlds: one :class:`~infantroll.env.cohort.CohortWorlds`
  step per control step (a thread pool of native ``mj_step`` calls);
* the policy passes: the ``K`` networks are stacked tensors, one batched matmul per
  layer for all models (:class:`StackedPolicy`), forward and backward; per control step
  only the policy network runs (the actions), the values and log-probabilities of a
  rollout's steps are computed once, after it;
* the update: per-model minibatches are gathered into ``(K, batch, ...)`` tensors and one
  loss of all models is differentiated; advantage normalisation, the losses, gradient
  clipping (each model's own norm), Adam (:class:`StackedAdam`, torch's fused kernel,
  per-model step counts) and SB3's KL early stop act per model. A model whose stop
  fired is masked (no gradient, no Adam step, no further minibatch permutations) while
  the others finish the update.

Per model, the random streams are the ones a plain run draws from, each in its own
generator: the policy is initialised by the model's own SB3 ``PPO`` object (built by
:func:`infantroll.train.make_agent`, which seeds everything with the model's seed),
actions are sampled from a ``torch.Generator`` that continues torch's global stream from
there, minibatch permutations come from a ``numpy.random.RandomState`` seeded as SB3
seeds numpy's global one, and world ``i`` is reset with ``seed + i``. So with ``K = 1`` the
rollout (actions, observations, rewards) is a plain run's bit for bit, and the weights
after an update equal its weights up to float rounding in the rollout's batched values,
the batched matmuls' backward, the gradient norm and the fused Adam
(``tests/train/test_cohort.py``; ``docs/cohort.md``).

The trainer's tensors (stacked weights, Adam moments, rollout buffer, GAE, minibatches)
live on one device, the worlds' (:func:`trainer_device`): the Warp device with
``ppo.backend = "warp"``, whose worlds hand over observations, rewards and dones as
torch tensors there; the CPU with CPU MuJoCo's numpy worlds, where the same code gives
the numbers of the earlier numpy trainer bit for bit. The RNGs, the episode bookkeeping
and every SB3 object stay on the host (:class:`CohortTrainer`).

Checkpoints are plain ones: each model's ``step_<t>.zip`` is its SB3 ``PPO`` object with
the model's weights and Adam state put back, and its state files hold its worlds, its
generators (in the fields where a plain run keeps torch's and numpy's global states)
and its episode counters. A cohort checkpoint at step ``t`` is the set of its members'
step-``t`` checkpoints; :func:`resume_cohort` continues from the newest step that every
member has complete, and ``infantroll train --resume DIR/seed<N>`` continues one member
alone, exactly, as a plain run.
"""

from __future__ import annotations

import contextlib
import functools
import math
import random
import time
import warnings
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import torch

from infantroll.atomic import atomic_write_bytes
from infantroll.runfolder import CONFIG_FILE, MODEL_FILE, PROGRESS_FILE, RunFolder
from infantroll.train.agent import agent_class, make_agent
from infantroll.train.config import PPOConfig, TrainConfig, load_config

#: Run folders of a cohort: ``DIR/seed<N>``.
MEMBER_DIR = "seed{seed}"
#: A cohort steps Adam with torch's fused kernel whatever ``ppo.fused_adam`` says (see
#: :class:`CohortTrainer`), where :func:`fused_adam_check` passes (else its unfused
#: single-tensor path); each member's ``meta.json`` records which as ``cohort.adam``.
FUSED_ADAM = True
#: Stacked groups a cohort is split into, each advanced by its own thread (see ``_run``).
DEFAULT_GROUPS = 1


class CohortError(ValueError):
    """A cohort cannot be trained as asked (members differ, folders missing, ...)."""


# -- what the cohort path implements ---------------------------------------------------
#: PPO fields the cohort trainer implements at every value: it reads them (the update's
#: hyperparameters, the network, the schedules, the worlds' backend) or they cannot change
#: a cohort's numbers (``lean_passes`` times SB3's passes, which the cohort does not use;
#: ``fused_adam``: a cohort steps Adam fused either way, see :data:`FUSED_ADAM`). A PPO
#: field on neither this list nor :data:`COHORT_PPO_CONDITIONS` (a field added later) is
#: supported only at its default, so that the cohort never silently ignores it.
COHORT_PPO_FIELDS = frozenset({
    "learning_rate", "n_envs", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
    "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "net_arch", "torch_threads",
    "target_kl", "fused_adam", "log_std_init", "lr_schedule", "lean_passes", "backend",
    "warp_device"})


def _coloured(p: PPOConfig) -> str | None:
    return "coloured noise" if p.coloured_noise else None


def _sde(p: PPOConfig) -> str | None:
    return "gSDE (ppo.use_sde)" if p.use_sde else None


def _intrinsic(p: PPOConfig) -> str | None:
    return "ppo.intrinsic" if p.intrinsic != "none" else None


def _dummy(p: PPOConfig) -> str | None:
    return "ppo.vec_env='dummy'" if p.vec_env != "batched" else None


def _device(p: PPOConfig) -> str | None:
    # CPU MuJoCo worlds hand over numpy arrays: that cohort trains on the CPU (a Warp
    # cohort's ppo.device is checked against its warp_device in cohort_support).
    return "ppo.device other than cpu" if p.device != "cpu" and p.backend != "warp" else None


#: PPO fields the cohort implements only at some values: each field's check gives the
#: reason it does not (None: this value is implemented). Fields that only matter together
#: with another share its check (``sde_sample_freq`` without gSDE changes nothing).
COHORT_PPO_CONDITIONS: Mapping[str, Callable[[PPOConfig], str | None]] = MappingProxyType({
    "noise_beta": _coloured, "noise_schedule": _coloured, "noise_beta_to": _coloured,
    "use_sde": _sde, "sde_sample_freq": _sde,
    "intrinsic": _intrinsic, "intrinsic_coef": _intrinsic,
    "vec_env": _dummy, "device": _device})


def cohort_ppo_support(p: PPOConfig) -> list[str]:
    """The PPO settings of ``p`` the cohort trainer does not implement (empty: none).

    An allow-list: :data:`COHORT_PPO_FIELDS` at any value, :data:`COHORT_PPO_CONDITIONS`
    where their checks pass, and any other field of ``p`` (one the cohort was not written
    for) only at its default.
    """
    default = type(p)()
    reasons: list[str] = []
    for f in fields(p):
        if f.name in COHORT_PPO_FIELDS:
            continue
        check = COHORT_PPO_CONDITIONS.get(f.name)
        if check is not None:
            why = check(p)
        elif getattr(p, f.name) != getattr(default, f.name):
            why = f"ppo.{f.name}={getattr(p, f.name)!r} (not implemented by the cohort trainer)"
        else:
            why = None
        if why and why not in reasons:
            reasons.append(why)
    return reasons


def cohort_support(configs: Sequence[TrainConfig]) -> str | None:
    """None if :func:`train_cohort` implements these configs together, else why not.

    Implemented: plain SB3 ``MlpPolicy`` PPO (white Gaussian noise, no gSDE, no RND, no
    growth) on the batched env, every PPO setting and the budget the same for all models;
    the PPO settings by an allow-list (:func:`cohort_ppo_support`).
    """
    from infantroll.env.cohort import cohort_env_support

    if not configs:
        return "the cohort is empty"
    first = configs[0]
    for k, c in enumerate(configs):
        p = c.ppo
        unsupported = (["growth"] if c.growth.enabled else []) + cohort_ppo_support(p)
        if unsupported:
            return f"model {k} (seed {c.seed}) uses {', '.join(unsupported)}"
        if p.backend == "warp" and p.device not in ("cpu", p.warp_device):
            return (f"model {k} (seed {c.seed}) has ppo.device={p.device!r}, but a Warp "
                    f"cohort trains on its Warp device ppo.warp_device={p.warp_device!r}; "
                    f"set ppo.device to 'cpu' (the default) or {p.warp_device!r}")
        if p != first.ppo or c.preset != first.preset:
            return f"model {k} (seed {c.seed}) has other PPO settings than model 0"
        if (c.total_timesteps, c.checkpoint_every) != (first.total_timesteps,
                                                       first.checkpoint_every):
            return f"model {k} (seed {c.seed}) has another budget or checkpoint interval"
    return cohort_env_support([c.env for c in configs])


def check_ready(configs: Sequence[TrainConfig]) -> None:
    """Raise one line if this machine cannot run these configs' physics backend.

    For ``ppo.backend = "warp"``: the ``gpu`` extra installed, MuJoCo Warp fitting the
    installed MuJoCo, and the CUDA device asked for present
    (:func:`infantroll.env.warp.check_ready`). Called before any run folder is made, so
    a refusal leaves nothing behind.
    """
    devices = sorted({c.ppo.warp_device for c in configs if c.ppo.backend == "warp"})
    if devices:
        from infantroll.env.warp import check_ready as check_warp

        for device in devices:
            check_warp(device)


def trainer_device(worlds: Any) -> torch.device:
    """The device a cohort trainer keeps its tensors on: ``worlds.device`` or the CPU.

    Worlds whose ``device`` is a ``torch.device`` (:class:`~infantroll.env.warp.WarpWorlds`)
    hand over torch tensors there; any other worlds (CPU MuJoCo's
    :class:`~infantroll.env.cohort.CohortWorlds`) hand over numpy arrays, used on the CPU.
    """
    return worlds.device if hands_tensors(worlds) else torch.device("cpu")


def hands_tensors(worlds: Any) -> bool:
    """Whether ``worlds`` take and return torch tensors (a ``torch.device`` attribute)."""
    return isinstance(getattr(worlds, "device", None), torch.device)


def _on_cpu(config: TrainConfig) -> TrainConfig:
    """``config`` with ``ppo.device = "cpu"``: the SB3 objects of a cohort live on the CPU."""
    if config.ppo.device == "cpu":
        return config
    return replace(config, ppo=replace(config.ppo, device="cpu"))


# -- the K networks as stacked tensors --------------------------------------------------
def _host(x: torch.Tensor) -> np.ndarray:
    """A numpy copy of a trainer tensor for the host (state files, SB3, the KL stop).

    A fresh array on every device (on the CPU ``.numpy()`` alone would share memory).
    """
    return x.detach().cpu().numpy().copy()


def _host_flags(x: Any) -> np.ndarray:
    """The worlds' done flags ``(K, N)`` on the host: episode bookkeeping needs them there.

    This is the one device-to-host copy of a control step on the device path: the metrics
    callback and the timeout bootstrap loop over the worlds whose episodes ended.
    """
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().numpy().astype(bool)
    return np.asarray(x).astype(bool)


def _grad(p: torch.Tensor) -> torch.Tensor:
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


#: log(sqrt(2 pi)) and 0.5 + 0.5 log(2 pi), as torch's Normal computes them.
_LOG_SQRT_2PI = math.log(math.sqrt(2 * math.pi))
_ENTROPY_CONST = 0.5 + 0.5 * math.log(2 * math.pi)


class StackedPolicy:
    """The weights of ``K`` SB3 ``MlpPolicy`` networks as ``(K, ...)`` tensors on ``device``.

    ``params`` follows ``policy.named_parameters()`` (``names``), which is also the order
    of SB3's gradient clipping. Every pass computes, per model, the torch kernels SB3's
    (lean) passes compute, batched over the model axis.
    """

    def __init__(self, policies: Sequence[Any], device: torch.device | str = "cpu") -> None:
        from infantroll.train.lean import _tanh_mlp, unsupported

        for k, policy in enumerate(policies):
            why = unsupported(policy)
            if why:
                raise CohortError(f"model {k}'s policy is {why}; the cohort trains SB3's "
                                  "plain MlpPolicy only")
        self.names = [name for name, _ in policies[0].named_parameters()]
        # On ``device`` (stack makes a new tensor: no memory shared with SB3's policies).
        self.params = [torch.stack([dict(p.named_parameters())[name].detach()
                                    for p in policies]).to(device).requires_grad_(True)
                       for name in self.names]
        index = {name: i for i, name in enumerate(self.names)}
        first = policies[0]

        def layers(seq: Any, prefix: str) -> list[tuple[int, int]]:
            found = _tanh_mlp(seq)
            assert found is not None
            return [(index[f"{prefix}.{j}.weight"], index[f"{prefix}.{j}.bias"])
                    for j in range(0, 2 * len(found), 2)]

        self._pi = layers(first.mlp_extractor.policy_net, "mlp_extractor.policy_net")
        self._vf = layers(first.mlp_extractor.value_net, "mlp_extractor.value_net")
        self._action = (index["action_net.weight"], index["action_net.bias"])
        self._value = (index["value_net.weight"], index["value_net.bias"])
        self._log_std = index["log_std"]
        self.num_models = len(policies)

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
    def sample(self, obs: torch.Tensor, generators: Sequence[torch.Generator],
               eps: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The rollout's per-step pass: sampled actions and their means ``(K, N, nu)``.

        Model ``k``'s standard-normal draw comes from ``generators[k]``, as SB3's rollout
        draws it from torch's global generator, into ``eps[k]`` (``eps``: a ``(K, N, nu)``
        CPU buffer the caller keeps). The generators are CPU ones (they continue a plain
        run's CPU stream, and their states are what checkpoints save), so on another
        device the draw is copied over: the same numbers on every device, at the cost of
        one small copy per control step. The values and log-probabilities, which no
        action depends on, are left to :meth:`rollout_values`, once per rollout.
        """
        w, b = self._action
        mean = _linear(self._mlp(obs.float(), self._pi), self.params[w], self.params[b])
        for k, g in enumerate(generators):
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
        return values, self._log_prob(actions, mean, scale)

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

    @staticmethod
    def _log_prob(actions: torch.Tensor, mean: torch.Tensor,
                  scale: torch.Tensor) -> torch.Tensor:
        var = scale**2
        log_scale = scale.log()
        per_dim = -((actions - mean) ** 2) / (2 * var) - log_scale - _LOG_SQRT_2PI
        return per_dim.sum(dim=-1)

    def evaluate(self, obs: torch.Tensor, actions: torch.Tensor
                 ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """SB3's ``evaluate_actions`` of every model: values, log-probs, entropies ``(K, B)``."""
        latent_pi, latent_vf = self._latents(obs)
        mean, scale = self._gaussian(latent_pi)
        log_prob = self._log_prob(actions, mean, scale)
        w, b = self._value
        values = _linear(latent_vf, self.params[w], self.params[b])[..., 0]
        entropy = (_ENTROPY_CONST + torch.log(scale)).sum(dim=-1)
        return values, log_prob, entropy

    def clip_grad_norm_(self, max_norm: float) -> torch.Tensor:
        """``torch.nn.utils.clip_grad_norm_`` of each model's own gradients; the norms."""
        k = self.num_models
        grads = [_grad(p) for p in self.params]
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


@dataclass
class StackedAdam:
    """``K`` independent ``torch.optim.Adam`` (no weight decay, no amsgrad) on stacked params.

    Per element it computes what torch's single-tensor Adam computes (``lerp_``,
    ``mul_().addcmul_()``, ``sqrt() / bias_correction2_sqrt + eps``, ``addcdiv_``), with
    each model's own step count and learning rate; a masked model's weights, moments and
    step count stay as they were. torch's fused CPU kernel (``ppo.fused_adam``) is the same
    algorithm with fused multiply-adds, so its roundings differ.

    ``fused=True`` runs that kernel instead (``torch._fused_adam_``, what
    ``torch.optim.Adam(fused=True)`` calls): per element the numbers of ``K`` fused torch
    Adams, in one pass over each stacked tensor rather than seven.
    """

    params: list[torch.Tensor]
    betas: tuple[float, float] = (0.9, 0.999)
    eps: float = 1e-5
    fused: bool = False
    steps: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    exp_avg: list[torch.Tensor] = field(default_factory=list)
    exp_avg_sq: list[torch.Tensor] = field(default_factory=list)

    def __post_init__(self) -> None:
        k = self.params[0].shape[0]
        if not len(self.steps):
            self.steps = np.zeros(k, dtype=np.int64)
        if not self.exp_avg:
            self.exp_avg = [torch.zeros_like(p, memory_format=torch.preserve_format)
                            for p in self.params]
            self.exp_avg_sq = [torch.zeros_like(p, memory_format=torch.preserve_format)
                               for p in self.params]

    def zero_grad(self) -> None:
        """Drop every gradient (``set_to_none``, as torch's optimizers do)."""
        for p in self.params:
            p.grad = None

    @torch.no_grad()
    def step(self, lrs: Sequence[float], active: np.ndarray) -> None:
        """One Adam step of the models where ``active`` is True (``lrs``: one per model)."""
        active = np.asarray(active, dtype=bool)
        if not active.any():
            return
        self.steps[active] += 1
        idx = np.flatnonzero(active)
        if self.fused:
            self._step_fused(lrs, idx)
            return
        beta1, beta2 = self.betas
        step_size, bc2_sqrt = [], []
        for k in idx:
            step = float(self.steps[k])
            step_size.append(lrs[int(k)] / (1 - beta1**step))
            bc2_sqrt.append((1 - beta2**step) ** 0.5)  # as torch: ** 0.5, not sqrt
        uniform = len(set(step_size)) == 1 and len(set(bc2_sqrt)) == 1
        every = bool(active.all())
        if every and uniform:
            self._step_all(step_size[0], bc2_sqrt[0])
            return
        rows = torch.as_tensor(idx, device=self.params[0].device)
        for p, m, v in zip(self.params, self.exp_avg, self.exp_avg_sq, strict=True):
            grad = _grad(p)
            if every:
                pp, mm, vv, gg = p, m, v, grad
            else:
                pp, mm, vv, gg = p[rows], m[rows], v[rows], grad[rows]
            mm.lerp_(gg, 1 - beta1)
            vv.mul_(beta2).addcmul_(gg, gg, value=1 - beta2)
            shape = (len(idx), *([1] * (p.dim() - 1)))
            if uniform:
                denom = (vv.sqrt() / bc2_sqrt[0]).add_(self.eps)
                pp.addcdiv_(mm, denom, value=-step_size[0])
            else:
                denom = (vv.sqrt() / torch.tensor(bc2_sqrt, dtype=p.dtype, device=p.device
                                                  ).view(shape)).add_(self.eps)
                # addcdiv_'s order of operations: param + (value * t1) / t2
                pp.add_(torch.tensor([-s for s in step_size], dtype=p.dtype, device=p.device
                                     ).view(shape) * mm / denom)
            if not every:
                p[rows] = pp
                m[rows] = mm
                v[rows] = vv

    def _step_fused(self, lrs: Sequence[float], idx: np.ndarray) -> None:
        """The fused kernel, in place, on each run of consecutive active models.

        The kernel takes one step count and learning rate per tensor, so a run is models
        that share both; it works on views of the stacked tensors. Models that differ
        (after a KL stop masked some) are stepped apart, the masked ones not at all.
        """
        beta1, beta2 = self.betas
        device = self.params[0].device
        grads = [_grad(p) for p in self.params]
        runs: list[tuple[int, int, int, float]] = []  # (first, end, step, lr)
        for k in map(int, idx):
            key = (int(self.steps[k]), float(lrs[k]))
            if runs and runs[-1][1] == k and runs[-1][2:] == key:
                runs[-1] = (runs[-1][0], k + 1, *key)
            else:
                runs.append((k, k + 1, *key))
        for first, end, step, lr in runs:
            state_step = torch.tensor(float(step), dtype=torch.float32, device=device)
            params, grad, avg, avg_sq = ([t[first:end] for t in group] for group in
                                         (self.params, grads, self.exp_avg, self.exp_avg_sq))
            torch._fused_adam_(params, grad, avg, avg_sq, [], [state_step] * len(params),
                               lr=lr, beta1=beta1, beta2=beta2, weight_decay=0.0,
                               eps=self.eps, amsgrad=False, maximize=False)

    def _step_all(self, step_size: float, bc2_sqrt: float) -> None:
        """The step when every model is active at the same step count and learning rate.

        The same per-tensor kernels as the loop in :meth:`step`, issued as ``torch._foreach``
        calls: on CPU these run each tensor's ordinary kernel (same numbers, bit for bit)
        with one Python call per operation instead of one per operation and parameter.
        """
        beta1, beta2 = self.betas
        grads = [_grad(p) for p in self.params]
        torch._foreach_lerp_(self.exp_avg, grads, 1 - beta1)
        torch._foreach_mul_(self.exp_avg_sq, beta2)
        torch._foreach_addcmul_(self.exp_avg_sq, grads, grads, value=1 - beta2)
        denom = torch._foreach_sqrt(self.exp_avg_sq)
        torch._foreach_div_(denom, bc2_sqrt)
        torch._foreach_add_(denom, self.eps)
        torch._foreach_addcdiv_(self.params, self.exp_avg, denom, value=-step_size)

    def load_from(self, k: int, optimizer: torch.optim.Optimizer,
                  params: Sequence[torch.nn.Parameter]) -> None:
        """Take model ``k``'s state from a torch Adam over ``params`` (in ``self.params`` order)."""
        steps = set()
        with torch.no_grad():
            for j, p in enumerate(params):
                state = optimizer.state.get(p, {})
                if not state:
                    steps.add(0)
                    continue
                steps.add(int(float(state["step"])))
                self.exp_avg[j][k] = state["exp_avg"]
                self.exp_avg_sq[j][k] = state["exp_avg_sq"]
        if len(steps) != 1:
            raise CohortError(f"model {k}'s Adam state has differing step counts {steps}")
        self.steps[k] = steps.pop()

    def store_into(self, k: int, optimizer: torch.optim.Optimizer,
                   params: Sequence[torch.nn.Parameter]) -> None:
        """Put model ``k``'s state into a torch Adam over ``params`` (for saving).

        The moments are copied to the device of ``params`` (the CPU, for SB3's objects).
        """
        if self.steps[k] == 0:
            return
        for j, p in enumerate(params):
            step_dtype = torch.float32
            optimizer.state[p] = {
                "step": torch.tensor(float(self.steps[k]), dtype=step_dtype),
                "exp_avg": self.exp_avg[j][k].detach().to(p.device, copy=True),
                "exp_avg_sq": self.exp_avg_sq[j][k].detach().to(p.device, copy=True)}


@functools.cache
def fused_adam_check(device: str = "cpu") -> str | None:
    """None if :class:`StackedAdam`'s fused path is torch's public fused Adam on ``device``.

    :class:`StackedAdam` calls torch's private kernel ``torch._fused_adam_`` (what
    ``torch.optim.Adam(fused=True)`` runs; on the CPU since torch 2.4), whose name and
    arguments torch may change without notice. So once per process and device type, a
    few steps of small stacked tensors (two models, shapes that exercise the vector loops
    and their tails) run through both, and must agree bit for bit in weights and moments.
    Returns why not (one line) where they differ or either is missing; the cohort then
    steps Adam by the unfused path (:class:`CohortTrainer`). About 0.3 s (2 loaded cores).
    """
    try:
        gen = torch.Generator().manual_seed(0)
        shapes = [(2, 5, 3), (2, 3), (2, 40, 7)]
        start = [torch.randn(s, generator=gen).to(device) for s in shapes]
        grads = [[torch.randn(s, generator=gen).to(device) for s in shapes] for _ in range(3)]
        stacked = [t.clone().requires_grad_(True) for t in start]
        public = [torch.nn.Parameter(t.clone()) for t in start]
        ours = StackedAdam(stacked, eps=1e-5, fused=True)
        theirs = torch.optim.Adam(public, lr=1e-3, eps=1e-5, fused=True)
        for step in grads:
            for mine, other, g in zip(stacked, public, step, strict=True):
                mine.grad, other.grad = g.clone(), g.clone()
            ours.step([1e-3, 1e-3], np.ones(2, dtype=bool))
            theirs.step()
        same = all(torch.equal(a, b) for a, b in zip(stacked, public, strict=True))
        same &= all(torch.equal(m, theirs.state[q]["exp_avg"]) and
                    torch.equal(v, theirs.state[q]["exp_avg_sq"])
                    for m, v, q in zip(ours.exp_avg, ours.exp_avg_sq, public, strict=True))
    except Exception as err:  # noqa: BLE001 - a missing or changed kernel, any failure
        return (f"torch {torch.__version__}'s fused Adam kernel is not usable on {device} "
                f"({type(err).__name__}: {str(err).splitlines()[0] if str(err) else ''})")
    if not same:
        return (f"torch {torch.__version__}'s private torch._fused_adam_ no longer equals "
                f"torch.optim.Adam(fused=True) on {device}")
    return None


# -- one member of the cohort ---------------------------------------------------------------
@dataclass
class Member:
    """What the cohort keeps per model besides its stacked weights and Adam state."""

    config: TrainConfig
    run_dir: Path
    agent: Any  # its SB3 PPO object: initial weights, saving, loading
    torch_rng: torch.Generator
    numpy_rng: np.random.RandomState
    log: Any
    metrics: Any
    bar: Any
    meta: dict[str, Any]
    num_timesteps: int = 0
    n_updates: int = 0
    last_obs: Any = None  # (N, obs_dim) tensor on the trainer's device: next rollout's start
    last_starts: Any = None  # (N,) bool tensor: whether each world's episode starts there


def _numpy_state(rs: np.random.RandomState) -> dict[str, Any]:
    name, keys, pos, has_gauss, gauss = rs.get_state()
    return {"name": name, "keys": keys, "pos": int(pos), "has_gauss": int(has_gauss),
            "gauss": float(gauss)}


def _rng_of(member: Member) -> dict[str, Any]:
    """The member's generators in :func:`infantroll.train.state.rng_state`'s format."""
    version, internal, gauss_next = random.getstate()
    return {"torch": member.torch_rng.get_state().numpy().copy(),
            "numpy": _numpy_state(member.numpy_rng),
            "python": {"version": version, "internal": np.array(internal, dtype=np.int64),
                       "gauss_next": gauss_next}}


def _generators_from(torch_state: Any, numpy_state: Any) -> tuple[torch.Generator,
                                                                  np.random.RandomState]:
    gen = torch.Generator()
    gen.set_state(torch.as_tensor(np.asarray(torch_state, dtype=np.uint8)))
    rs = np.random.RandomState()
    if isinstance(numpy_state, dict):
        n = numpy_state
        numpy_state = (n["name"], np.asarray(n["keys"], dtype=np.uint32), n["pos"],
                       n["has_gauss"], n["gauss"])
    rs.set_state(numpy_state)
    return gen, rs


# -- the trainer ----------------------------------------------------------------------------
class CohortTrainer:
    """``K`` PPO learners in lockstep (see the module docstring).

    ``CohortTrainer(members_configs, run_dirs, worlds=None)`` builds (or, for run folders
    with checkpoints, loads) every member; :meth:`learn` trains all to the budget and
    writes their run folders. ``worlds`` may be any object with
    :class:`~infantroll.env.cohort.CohortWorlds`' interface whose ``envs[k]`` is an SB3
    ``VecEnv`` for model ``k``'s PPO object.

    The trainer's tensors (stacked weights, Adam moments, rollout buffer, GAE, minibatches)
    live on :attr:`device` (:func:`trainer_device`): the Warp device for
    ``ppo.backend = "warp"``, whose worlds hand over observations, rewards and dones as
    torch tensors there, which the policies read without a host copy; the CPU otherwise.
    ``ppo.device`` does not move a Warp cohort (it may be ``"cpu"`` or ``ppo.warp_device``;
    :func:`cohort_support`). What stays on the host: the per-model RNGs (CPU generators),
    the episode infos and metrics (with the ``(K, N)`` done flags each step, the one
    per-step device-to-host copy), the truncated episodes' terminal observations (the
    infos carry them; their values are computed on the device), and every SB3 object,
    checkpoint and saved model (weights and moments are copied to the CPU when saved).
    """

    def __init__(self, configs: Sequence[TrainConfig], run_dirs: Sequence[Path], *,
                 trust: bool = True, progress: bool = False, worlds: Any = None,
                 threads: int | None = None, cohort: dict[str, Any] | None = None) -> None:
        from infantroll.env.cohort import CohortWorlds

        reason = cohort_support(configs)
        if reason:
            raise CohortError(reason)
        self.configs = list(configs)
        self.ppo = self.configs[0].ppo
        self.total_timesteps = self.configs[0].total_timesteps
        torch.set_num_threads(self.ppo.torch_threads)
        n = self.ppo.n_envs
        if worlds is None and self.ppo.backend == "warp":
            from infantroll.env.warp import WarpWorlds

            worlds = WarpWorlds([c.env for c in self.configs], n, device=self.ppo.warp_device)
        self.worlds = worlds if worlds is not None else CohortWorlds(
            [c.env for c in self.configs], n, threads=threads)
        self.device = trainer_device(self.worlds)
        # Torch worlds take the commands as device tensors; numpy worlds as arrays.
        self._torch_worlds = hands_tensors(self.worlds)
        self.k = len(self.configs)
        self.progress = progress
        #: Adam through torch's fused kernel (:data:`FUSED_ADAM`) where that kernel still
        #: is torch's public fused Adam here; else the unfused path, with a warning.
        self.fused_adam = FUSED_ADAM
        if FUSED_ADAM and (why := fused_adam_check(self.device.type)):
            warnings.warn(f"cohort training: {why}; stepping Adam unfused (torch's "
                          "single-tensor algorithm, the same up to rounding)", stacklevel=2)
            self.fused_adam = False
        self.members: list[Member] = []
        self._cohort = cohort or {"seeds": [c.seed for c in self.configs], "groups": 1,
                                  "group": 0}
        self.start = self._build_members([Path(d) for d in run_dirs], trust=trust)
        policies = [m.agent.policy for m in self.members]
        self.policy = StackedPolicy(policies, self.device)
        optimizer = policies[0].optimizer
        group = optimizer.param_groups[0]
        if group.get("weight_decay", 0) or group.get("amsgrad", False):
            raise CohortError("the cohort's Adam has no weight decay or amsgrad")
        # Torch's fused kernel for every preset: for `fast` it is the preset's own Adam;
        # for `paper` (SB3's single-tensor Adam) the same algorithm up to rounding, in one
        # pass over each stacked tensor instead of seven (a third of the unfused update).
        self.adam = StackedAdam(self.policy.params, betas=tuple(group["betas"]),
                                eps=float(group["eps"]), fused=self.fused_adam)
        for k, m in enumerate(policies):
            named = dict(m.named_parameters())
            self.adam.load_from(k, m.optimizer, [named[name] for name in self.policy.names])
        space = self.worlds.action_space
        self._low = torch.as_tensor(space.low, device=self.device)
        self._high = torch.as_tensor(space.high, device=self.device)
        self._check_rollout_pass()

    # -- members ---------------------------------------------------------------------------
    def _build_members(self, run_dirs: list[Path], *, trust: bool) -> int:
        from infantroll.train import provenance
        from infantroll.train import state as exact
        from infantroll.train.callbacks import EpisodeMetricsCallback
        from infantroll.train.progress import ProgressLog, TrainingProgressBar

        starts = []
        common = _common_checkpoint(run_dirs)
        for k, (config, run_dir) in enumerate(zip(self.configs, run_dirs, strict=True)):
            env = self.worlds.envs[k]
            meta = provenance.read_meta(run_dir)
            checkpoint = None
            if common is not None:
                checkpoint = RunFolder(run_dir).checkpoint(common)
                if not trust:
                    provenance.check_trusted(run_dir, checkpoint, meta)
                agent = agent_class(config).load(checkpoint, env=env, device="cpu")
                if not exact.has_state(checkpoint.with_suffix("")):
                    raise CohortError(f"{checkpoint} has no resume state; continue it with "
                                      f"`infantroll train --resume {run_dir}`")
                saved = exact.load_state(checkpoint.with_suffix(""))
                gen, rs = _generators_from(saved["rng"]["torch"], saved["rng"]["numpy"])
            else:
                agent = make_agent(_on_cpu(config), env)
                # make_agent seeded torch's and numpy's global generators with the seed
                # and drew the initial weights: the model's streams continue from here.
                gen, rs = _generators_from(torch.get_rng_state().numpy(),
                                           np.random.get_state())
            start = int(agent.num_timesteps)
            log = ProgressLog.load(run_dir / PROGRESS_FILE, up_to=start)
            bar = TrainingProgressBar(config.total_timesteps, start, enabled=False)
            metrics = EpisodeMetricsCallback(log, bar, n_envs=config.ppo.n_envs)
            from stable_baselines3.common.logger import Logger

            agent.set_logger(Logger(folder=None, output_formats=[]))
            metrics.init_callback(agent)
            member = Member(config, run_dir, agent, gen, rs, log, metrics, bar, meta,
                            num_timesteps=start, n_updates=int(agent._n_updates))
            if checkpoint is not None:
                exact.set_vec_env_state(env, saved["vec_env"])
                metrics.set_state(saved["metrics"])
                member.last_obs = torch.tensor(np.asarray(saved["last_obs"], dtype=np.float32),
                                               device=self.device)
                member.last_starts = torch.tensor(np.asarray(saved["last_episode_starts"],
                                                             dtype=bool), device=self.device)
            meta.update(status="running", started=meta.get("started", provenance.now()))
            meta.setdefault("resumed_at", [])
            if start:
                meta["resumed_at"].append({"timesteps": start, "time": provenance.now(),
                                           "exact": True,
                                           "checkpoint": getattr(checkpoint, "name", None)})
            meta["cohort"] = {**self._cohort, "size": len(self._cohort["seeds"]),
                              "group_size": self.k, "index_in_group": k,
                              "adam": "fused" if self.fused_adam else "single-tensor",
                              "values": "per rollout"}
            provenance.write_meta(run_dir, meta)
            self.members.append(member)
            starts.append(start)
        if len(set(starts)) != 1:
            raise CohortError(f"members start at different timesteps {starts}")
        return starts[0]

    def _check_rollout_pass(self) -> None:
        """Warn if the stacked rollout pass samples other actions than SB3's own.

        Only on the CPU: SB3's pass is the CPU's kernels, which another device's kernels
        need not match in the last bits.
        """
        from infantroll.train.agent import policy_kwargs

        if self.device.type != "cpu":
            return
        rng = torch.get_rng_state()
        try:
            obs = torch.randn((self.k, self.ppo.n_envs, *self.worlds.observation_space.shape),
                              generator=torch.Generator().manual_seed(0))
            gens = [torch.Generator().manual_seed(k) for k in range(self.k)]
            eps = torch.empty((self.k, self.ppo.n_envs, self._low.shape[0]))
            got, _ = self.policy.sample(obs, gens, eps)
            same = True
            for k, m in enumerate(self.members):
                policy = type(m.agent.policy)(m.agent.observation_space, m.agent.action_space,
                                              lambda _: 0.0, **policy_kwargs(m.config))
                self.policy.copy_into(k, policy)
                torch.manual_seed(k)
                with torch.no_grad():
                    want, _, _ = policy(obs[k])
                same &= torch.equal(got[k], want.reshape(got[k].shape))
        finally:
            torch.set_rng_state(rng)
        if not same:
            warnings.warn("infantroll.train.cohort: the stacked rollout pass samples other "
                          "actions than SB3's in the last bits with this torch version; "
                          "every model is still its preset's learner, equal to a plain run "
                          "only up to rounding", stacklevel=3)

    # -- rollouts --------------------------------------------------------------------------
    def _tensor(self, x: Any, dtype: torch.dtype | None) -> torch.Tensor:
        """A worlds' output as a tensor on :attr:`device` (no copy where it is one already)."""
        return torch.as_tensor(x, dtype=dtype, device=self.device)

    def _collect(self, obs: torch.Tensor, starts: torch.Tensor
                 ) -> tuple[dict[str, torch.Tensor], torch.Tensor, torch.Tensor]:
        """One rollout of every model from ``obs (K, N, obs)`` and ``starts (K, N)`` bool.

        Returns the buffer (``(n_steps, K, N, ...)`` tensors on :attr:`device`, with the
        advantages and returns) and where the next rollout starts.
        """
        p, k, n, dev = self.ppo, self.k, self.ppo.n_envs, self.device
        dim = obs.shape[-1]
        nu = self._low.shape[0]

        def zeros(*shape: int) -> torch.Tensor:
            return torch.zeros((p.n_steps, k, n, *shape), dtype=torch.float32, device=dev)

        # "mean": the actions' means, which rollout_values turns into log-probabilities.
        buf = {"obs": zeros(dim), "actions": zeros(nu), "rewards": zeros(), "starts": zeros(),
               "mean": zeros(nu)}
        gens = [m.torch_rng for m in self.members]
        eps = torch.empty((k, n, nu), dtype=torch.float32)  # the draws are made on the CPU
        dones = starts
        for step in range(p.n_steps):
            actions, mean = self.policy.sample(obs, gens, eps)
            clipped = torch.clamp(actions, self._low, self._high)
            out_obs, rewards, out_dones, infos = self.worlds.step(
                clipped if self._torch_worlds else clipped.numpy())
            new_obs = self._tensor(out_obs, torch.float32)
            dones_host = _host_flags(out_dones)
            dones = self._tensor(out_dones, torch.bool)
            for j, m in enumerate(self.members):
                m.num_timesteps += n
                m.agent.num_timesteps = m.num_timesteps
                m.metrics.update_locals({"infos": infos[j], "dones": dones_host[j]})
                m.metrics.on_step()
            buf["rewards"][step] = self._tensor(rewards, torch.float32)
            self._bootstrap_timeouts(buf["rewards"][step], dones_host, infos)
            buf["obs"][step] = obs
            buf["actions"][step] = actions
            buf["starts"][step] = starts
            buf["mean"][step] = mean
            obs, starts = new_obs, dones
            if self._bar is not None:
                self._bar.update(sum(m.num_timesteps for m in self.members),
                                 float("nan"))
        buf["values"], buf["log_probs"] = self.policy.rollout_values(
            buf["obs"], buf["actions"], buf.pop("mean"))
        last_values = self.policy.values(obs)
        advantages = self._gae(buf, last_values, dones)
        buf["advantages"] = advantages
        buf["returns"] = advantages + buf["values"]
        for m in self.members:
            m.metrics.on_rollout_end()
        return buf, obs, starts

    def _bootstrap_timeouts(self, rewards: torch.Tensor, dones: np.ndarray,
                            infos: list[list[dict[str, Any]]]) -> None:
        """SB3: a truncated episode's reward gets ``gamma * V(terminal observation)``.

        ``rewards (K, N)`` is changed in place. The terminal observations come from the
        infos (host arrays, or tensors): they are moved to :attr:`device` in one copy and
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
        terminal = [t for _, _, t in ended]
        if all(isinstance(t, torch.Tensor) for t in terminal):
            batch = torch.stack([t.reshape(-1) for t in terminal]).to(self.device)
        else:
            batch = self._tensor(np.stack([np.asarray(t).reshape(-1) for t in terminal]), None)
        values = torch.cat([self.policy.value_of(k, batch[j: j + 1])[0]
                            for j, (k, _, _) in enumerate(ended)])
        # A non-finite terminal observation (a world that diverged and was not marked as
        # a termination) has no value to bootstrap from: 0, as for a termination, so no
        # NaN enters GAE. On the device, no host sync; the identity wherever it is finite.
        values = torch.where(torch.isfinite(values), values, torch.zeros_like(values))
        ks = torch.tensor([k for k, _, _ in ended], device=self.device)
        iis = torch.tensor([i for _, i, _ in ended], device=self.device)
        rewards[ks, iis] += self.ppo.gamma * values

    def _gae(self, buf: dict[str, torch.Tensor], last_values: torch.Tensor,
             dones: torch.Tensor) -> torch.Tensor:
        # SB3's RolloutBuffer.compute_returns_and_advantage, on (K, N) tensors per step
        # (the same float32 operations in the same order as its numpy code).
        gamma, lam = self.ppo.gamma, self.ppo.gae_lambda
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

    # -- the update -------------------------------------------------------------------------
    def _schedules(self) -> tuple[list[float], float]:
        """Each model's learning rate and the clip range of this update (SB3's schedules)."""
        progress = [1.0 - float(m.num_timesteps) / float(self.total_timesteps)
                    for m in self.members]
        lrs = [m.agent.lr_schedule(r) for m, r in zip(self.members, progress, strict=True)]
        clip = {m.agent.clip_range(r) for m, r in zip(self.members, progress, strict=True)}
        if len(clip) != 1:
            raise CohortError(f"members have different clip ranges {sorted(clip)}")
        for m, lr, r in zip(self.members, lrs, progress, strict=True):
            m.agent._current_progress_remaining = r
            for group in m.agent.policy.optimizer.param_groups:
                group["lr"] = lr
        return lrs, clip.pop()

    def _update(self, buf: dict[str, torch.Tensor]) -> None:
        """PPO's epochs of minibatch updates of every model, on :attr:`device`.

        Host-side: the permutations (each model's numpy RandomState, copied to the device
        once per epoch) and, with ``ppo.target_kl``, each minibatch's ``(K,)`` KL values,
        which decide SB3's early stop.
        """
        p, k = self.ppo, self.k
        lrs, clip_range = self._schedules()

        def flat(name: str) -> torch.Tensor:
            # SB3's swap_and_flatten, per model: (steps, K, N, ...) -> (K, N * steps, ...)
            arr = buf[name].movedim(0, 2)
            return arr.reshape(k, -1, *arr.shape[3:]).contiguous()

        data = {name: flat(name) for name in ("obs", "actions", "log_probs",
                                              "advantages", "returns")}
        size = data["obs"].shape[1]
        rows = torch.arange(k, device=self.device).unsqueeze(1)
        stopped = np.zeros(k, dtype=bool)
        mask = torch.ones(k, dtype=torch.float32, device=self.device)
        target = p.target_kl or None
        for _ in range(p.n_epochs):
            perms = np.zeros((k, size), dtype=np.int64)
            for j, m in enumerate(self.members):
                if not stopped[j]:
                    perms[j] = m.numpy_rng.permutation(size)
                    m.n_updates += 1
            perms_t = torch.as_tensor(perms, device=self.device)
            for start in range(0, size, p.batch_size):
                idx = perms_t[:, start: start + p.batch_size]
                loss, kl = self._losses(data, rows, idx, clip_range)
                if target is not None:  # SB3: the minibatch that crosses it is not applied
                    now = ~stopped & (_host(kl) > 1.5 * target)
                    if now.any():
                        stopped |= now
                        mask = torch.as_tensor(~stopped, dtype=loss.dtype, device=self.device)
                active = ~stopped
                if not active.any():
                    break
                self.adam.zero_grad()
                total = (loss * mask).sum()
                total.backward()  # type: ignore[no-untyped-call]
                self.policy.clip_grad_norm_(p.max_grad_norm)
                self.adam.step(lrs, active)
            if stopped.all():
                break
        for m in self.members:
            m.agent._n_updates = m.n_updates

    def _losses(self, data: dict[str, torch.Tensor], rows: torch.Tensor, idx: torch.Tensor,
                clip_range: float) -> tuple[torch.Tensor, torch.Tensor]:
        """Each model's PPO loss ``(K,)`` on its minibatch ``idx`` and its approximate KL."""
        p = self.ppo
        values, log_prob, entropy = self.policy.evaluate(data["obs"][rows, idx],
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
        return loss, kl

    # -- saving -----------------------------------------------------------------------------
    def _sync_agent(self, k: int) -> Any:
        m = self.members[k]
        agent = m.agent
        self.policy.copy_into(k, agent.policy)
        named = dict(agent.policy.named_parameters())
        self.adam.store_into(k, agent.policy.optimizer, [named[n] for n in self.policy.names])
        agent.num_timesteps = m.num_timesteps
        agent._n_updates = m.n_updates
        agent._last_obs = _host(m.last_obs)
        agent._last_episode_starts = _host(m.last_starts)
        return agent

    def _checkpoint(self, steps: int) -> None:
        from infantroll.train import provenance
        from infantroll.train import state as exact

        for k, m in enumerate(self.members):
            agent = self._sync_agent(k)
            path = RunFolder(m.run_dir).checkpoint(steps)
            state = {"num_timesteps": int(m.num_timesteps),
                     "last_obs": _host(m.last_obs),
                     "last_episode_starts": _host(m.last_starts),
                     "rng": _rng_of(m), "vec_env": exact.vec_env_state(self.worlds.envs[k]),
                     "metrics": m.metrics.get_state(), "exploration": {}}
            exact.save_state(path.with_suffix(""), state)
            payload = provenance.model_bytes(agent)
            m.log.save()
            provenance.record_hash(m.run_dir, m.meta, path, payload)
            atomic_write_bytes(path, payload)
            provenance.prune_checkpoints(m.run_dir)
            m.meta["timesteps"] = steps
            provenance.write_meta(m.run_dir, m.meta)

    def _finish(self, wall: float, cpu: float) -> None:
        from infantroll.train import provenance

        for k, m in enumerate(self.members):
            payload = provenance.model_bytes(self._sync_agent(k))
            provenance.record_hash(m.run_dir, m.meta, m.run_dir / MODEL_FILE, payload)
            atomic_write_bytes(m.run_dir / MODEL_FILE, payload)
            m.log.save()
            m.meta.update(status="finished", finished=provenance.now(),
                          timesteps=int(m.num_timesteps),
                          wall_s_last_session=round(time.perf_counter() - wall, 3),
                          cpu_s_last_session=round(time.process_time() - cpu, 3))
            provenance.write_meta(m.run_dir, m.meta)

    # -- the loop ---------------------------------------------------------------------------
    def learn(self) -> list[Path]:
        """Train every member to the budget; returns the run folders."""
        from infantroll.train.progress import TrainingProgressBar

        wall, cpu = time.perf_counter(), time.process_time()
        if self.start == 0:
            obs = self._tensor(self.worlds.reset(), torch.float32)
            starts = torch.ones((self.k, self.ppo.n_envs), dtype=torch.bool, device=self.device)
            for j, m in enumerate(self.members):
                m.last_obs, m.last_starts = obs[j].clone(), starts[j].clone()
        else:
            obs = torch.stack([m.last_obs for m in self.members])
            starts = torch.stack([m.last_starts for m in self.members])
        every = self.configs[0].checkpoint_every
        next_checkpoint = None
        bar = TrainingProgressBar(self.k * self.total_timesteps, self.k * self.start,
                                  enabled=self.progress)
        self._bar = bar if self.progress else None
        with bar:
            while self.members[0].num_timesteps < self.total_timesteps:
                steps = self.members[0].num_timesteps
                # As CheckpointCallback: at the start of the rollout after the update
                # that crossed a multiple of ``checkpoint_every``.
                if next_checkpoint is None:
                    next_checkpoint = (steps // every + 1) * every
                elif steps >= next_checkpoint:
                    self._checkpoint(steps)
                    next_checkpoint = (steps // every + 1) * every
                buf, obs, starts = self._collect(obs, starts)
                for j, m in enumerate(self.members):
                    m.last_obs, m.last_starts = obs[j].clone(), starts[j].clone()
                self._update(buf)
        self._finish(wall, cpu)
        return [m.run_dir for m in self.members]

    def close(self) -> None:
        """Release the worlds' threads."""
        close = getattr(self.worlds, "close", None)
        if callable(close):
            close()


# -- entry points --------------------------------------------------------------------------
def _common_checkpoint(run_dirs: Sequence[Path]) -> int | None:
    """The newest step at which every member has a complete checkpoint (None: fresh)."""
    from infantroll.train import provenance
    from infantroll.train import state as exact

    sets = []
    for d in run_dirs:
        sets.append({s for s, path in provenance.checkpoints(d)
                     if provenance.readable(path) and exact.has_state(path.with_suffix(""))})
    if not any(sets):
        return None
    common = set.intersection(*sets)
    if not common:
        raise CohortError("the members share no complete checkpoint; resume each alone "
                          "with `infantroll train --resume DIR/seed<N>`")
    return max(common)


def cohort_configs(config: TrainConfig, k: int) -> list[TrainConfig]:
    """``config`` with seeds ``config.seed`` .. ``config.seed + k - 1``."""
    if int(k) != k or k < 1:
        raise CohortError(f"--cohort {k!r} is not allowed; expected an integer >= 1")
    return [replace(config, seed=config.seed + j) for j in range(int(k))]


def member_dirs(out: Path, configs: Sequence[TrainConfig]) -> list[Path]:
    """``out/seed<N>`` of each member."""
    return [Path(out) / MEMBER_DIR.format(seed=c.seed) for c in configs]


def train_cohort(configs: Sequence[TrainConfig], out: Path | str, *, overwrite: bool = False,
                 progress: bool = True, groups: int | None = None) -> list[Path]:
    """Train ``configs`` as one cohort into ``out/seed<N>``; returns the run folders.

    Configs the cohort does not implement (:func:`cohort_support`) are trained one after
    the other by :func:`infantroll.train.run.train`, with a warning saying why.
    """
    configs = list(configs)
    seeds = [c.seed for c in configs]
    if len(set(seeds)) != len(seeds):
        raise CohortError(f"seeds {seeds} repeat; each member needs its own seed<N> folder")
    return train_members(configs, member_dirs(Path(out), configs), overwrite=overwrite,
                         progress=progress, groups=groups)


def train_members(configs: Sequence[TrainConfig], run_dirs: Sequence[Path | str], *,
                  overwrite: bool = False, progress: bool = True,
                  groups: int | None = None) -> list[Path]:
    """Train fresh run folders ``run_dirs`` (one per config) as one cohort.

    Each folder's writer lock is held for the whole training. Unsupported configs
    (:func:`cohort_support`) are trained one after the other by
    :func:`infantroll.train.run.train`, with a warning saying why.
    """
    from infantroll.train import run
    from infantroll.train.lock import run_lock

    configs, dirs = list(configs), [Path(d) for d in run_dirs]
    check_ready(configs)  # before any folder or lock file is made
    reason = cohort_support(configs)
    if reason and any(c.ppo.backend == "warp" for c in configs):
        # No fallback: the one-model trainer has no Warp worlds.
        raise CohortError(f"ppo.backend='warp' needs cohort training, which cannot train "
                          f"these configs: {reason}")
    if reason:
        warnings.warn(f"cohort training: {reason}; training each model on its own "
                      "(same results, slower)", stacklevel=2)
        return [run.train(c, d, overwrite=overwrite, progress=progress)
                for c, d in zip(configs, dirs, strict=True)]
    groups = _warp_groups(configs, groups)
    with contextlib.ExitStack() as stack:
        for d in dirs:
            stack.enter_context(run_lock(d))
        for c, d in zip(configs, dirs, strict=True):
            run.prepare_run(c, d, overwrite=overwrite)
        return _run(configs, dirs, progress=progress, trust=True, groups=groups)


def resume_cohort(run_dirs: Sequence[Path | str], *, progress: bool = True,
                  trust: bool = False) -> list[Path]:
    """Continue an interrupted cohort from the newest checkpoint all members share, exactly."""
    from infantroll.train import provenance
    from infantroll.train.lock import run_lock

    dirs = [Path(d) for d in run_dirs]
    for d in dirs:
        if not (d / CONFIG_FILE).is_file():
            raise CohortError(f"{d} is not a run folder (no {CONFIG_FILE})")
    check_ready([load_config(d / CONFIG_FILE) for d in dirs])  # before the locks are taken
    with contextlib.ExitStack() as stack:
        for d in dirs:
            stack.enter_context(run_lock(d))
        configs = [load_config(d / CONFIG_FILE) for d in dirs]
        if all(provenance.run_status(d).finished for d in dirs):
            raise CohortError(f"every member of {dirs[0].parent} is already finished")
        reason = cohort_support(configs)
        if reason:
            raise CohortError(f"{reason}; resume each with `infantroll train --resume DIR`")
        saved = provenance.read_meta(dirs[0]).get("cohort", {})
        return _run(configs, dirs, progress=progress, trust=trust,
                    groups=int(saved.get("groups", DEFAULT_GROUPS)))


def cohort_members(out: Path | str) -> list[Path]:
    """The member run folders ``out/seed<N>`` of a cohort folder, by seed."""
    found = [d for d in Path(out).glob("seed*") if (d / "config.toml").is_file()
             and d.name.removeprefix("seed").isdigit()]
    if not found:
        raise CohortError(f"{out} holds no cohort member folders (seed<N>/config.toml)")
    return sorted(found, key=lambda d: int(d.name.removeprefix("seed")))


def _warp_groups(configs: Sequence[TrainConfig], groups: int | None) -> int | None:
    """``groups`` as asked; a Warp cohort is one group (all its worlds in one device call)."""
    if not configs or configs[0].ppo.backend != "warp":
        return groups
    if groups not in (None, 1):
        raise CohortError(f"groups={groups!r}: ppo.backend='warp' trains a cohort as one "
                          "group (all its worlds in one batched device call)")
    return 1


def _run(configs: list[TrainConfig], dirs: list[Path], *, progress: bool, trust: bool,
         groups: int | None) -> list[Path]:
    """Train the cohort as ``groups`` stacked groups, each in its own thread.

    A model's numbers depend (in the last bits) on how many models share its stacked
    tensors, never on the others' values, so the grouping is part of the run: fixed by
    ``groups`` (default :data:`DEFAULT_GROUPS`), recorded in ``meta.json`` and reused on
    resume, whatever the machine. The groups' threads overlap: MuJoCo's ``mj_step`` and
    torch's kernels release the GIL.
    """
    groups = _warp_groups(configs, groups)
    groups = min(DEFAULT_GROUPS if groups is None else int(groups), len(configs))
    if groups < 1:
        raise CohortError(f"groups={groups!r} is not allowed; expected an integer >= 1")
    bounds = np.linspace(0, len(configs), groups + 1).round().astype(int)
    # The members' folder names let an interrupted experiment form the cohort again.
    info = {"seeds": [c.seed for c in configs], "groups": groups,
            "members": [d.name for d in dirs]}
    validate = torch.distributions.Distribution._validate_args
    torch.distributions.Distribution.set_default_validate_args(False)
    trainers: list[CohortTrainer] = []
    try:
        # Built one after the other: make_agent seeds torch's and numpy's global RNGs.
        for g in range(groups):
            part = slice(bounds[g], bounds[g + 1])
            # One group: its physics alone is threaded; several: one thread per group.
            trainers.append(CohortTrainer(configs[part], dirs[part], trust=trust,
                                          progress=progress and g == 0,
                                          threads=None if groups == 1 else 1,
                                          cohort={**info, "group": g}))
        if groups == 1:
            return trainers[0].learn()
        with ThreadPoolExecutor(groups) as pool:
            done = list(pool.map(CohortTrainer.learn, trainers))
        return [d for part in done for d in part]
    finally:
        for trainer in trainers:
            trainer.close()
        torch.distributions.Distribution.set_default_validate_args(validate)
