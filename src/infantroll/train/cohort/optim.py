"""The cohort's optimiser: ``K`` independent Adams on stacked parameters.

:class:`StackedAdam` steps each model with its own step count and learning rate, by
torch's fused kernel (:data:`FUSED_ADAM`) where :func:`fused_adam_check` finds it still
equal to torch's public fused Adam, else by torch's single-tensor algorithm.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch

from infantroll.train.cohort.policy import gradient
from infantroll.train.cohort.support import CohortError

#: A cohort steps Adam with torch's fused kernel whatever ``ppo.fused_adam`` says (see
#: :class:`~infantroll.train.cohort.trainer.CohortTrainer`), where
#: :func:`fused_adam_check` passes (else its unfused single-tensor path); each member's
#: ``meta.json`` records which as ``cohort.adam``.
FUSED_ADAM = True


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
        if bool(active.all()) and uniform:
            self._step_all(step_size[0], bc2_sqrt[0])
        else:
            self._step_each(idx, bool(active.all()), step_size, bc2_sqrt)

    def _step_each(self, idx: np.ndarray, every: bool, step_size: list[float],
                   bc2_sqrt: list[float]) -> None:
        """The unfused step tensor by tensor, of the models ``idx`` (``every``: all).

        ``step_size`` and ``bc2_sqrt``: each stepped model's ``lr / bias_correction1`` and
        ``sqrt(bias_correction2)``.
        """
        beta1, beta2 = self.betas
        uniform = len(set(step_size)) == 1 and len(set(bc2_sqrt)) == 1
        rows = torch.as_tensor(idx, device=self.params[0].device)
        for p, m, v in zip(self.params, self.exp_avg, self.exp_avg_sq, strict=True):
            grad = gradient(p)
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
        grads = [gradient(p) for p in self.params]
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
        grads = [gradient(p) for p in self.params]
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
            optimizer.state[p] = {
                "step": torch.tensor(float(self.steps[k]), dtype=torch.float32),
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
