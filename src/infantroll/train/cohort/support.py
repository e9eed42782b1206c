"""What the cohort trainer implements: the PPO allow-lists and the checks before a run.

A cohort trains SB3 ``MlpPolicy`` PPO (white Gaussian or coloured noise, RND on CPU
worlds; no gSDE, no growth) on the batched env, every PPO setting and the budget the
same for all models. :func:`cohort_support` says why a set of configs is not that; the
entry points then train each config alone (:mod:`infantroll.train.run`) or refuse.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import fields
from types import MappingProxyType

from infantroll.train.config import PPOConfig, TrainConfig


class CohortError(ValueError):
    """A cohort cannot be trained as asked (members differ, folders missing, ...)."""


#: PPO fields the cohort trainer implements at every value: it reads them (the update's
#: hyperparameters, the network, the schedules, the worlds' backend, the coloured
#: noise, which its members' own noise processes draw as a plain run's policy does) or
#: they cannot change a cohort's numbers (``lean_passes`` times SB3's passes, which the
#: cohort does not use; ``fused_adam``: a cohort steps Adam fused either way, see
#: :data:`infantroll.train.cohort.optim.FUSED_ADAM`). A PPO field on neither this list
#: nor :data:`COHORT_PPO_CONDITIONS` (a field added later) is supported only at its
#: default, so that the cohort never silently ignores it.
COHORT_PPO_FIELDS = frozenset({
    "learning_rate", "n_envs", "n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda",
    "clip_range", "ent_coef", "vf_coef", "max_grad_norm", "net_arch", "torch_threads",
    "target_kl", "fused_adam", "log_std_init", "lr_schedule", "lean_passes", "backend",
    "warp_device", "noise_beta", "noise_schedule", "noise_beta_to"})


def _sde(p: PPOConfig) -> str | None:
    return "gSDE (ppo.use_sde)" if p.use_sde else None


def _intrinsic(p: PPOConfig) -> str | None:
    # RND trains on the host, on each step's observations: the CPU worlds' numpy arrays.
    if p.intrinsic != "none" and p.backend == "warp":
        return "ppo.intrinsic with ppo.backend='warp'"
    return None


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
    """None if the cohort trainer implements these configs together, else why not.

    Implemented: SB3 ``MlpPolicy`` PPO (white Gaussian noise, or coloured noise with
    its schedule; RND on CPU worlds; no gSDE, no growth) on the batched env, every PPO setting and
    the budget the same for all models; the PPO settings by an allow-list
    (:func:`cohort_ppo_support`).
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
    (:func:`infantroll.env.warp.check_ready`), and the task one the Warp worlds implement
    (the roll: :func:`infantroll.env.warp.task_support`). Called before any run folder is
    made, so a refusal leaves nothing behind.
    """
    devices = sorted({c.ppo.warp_device for c in configs if c.ppo.backend == "warp"})
    if devices:
        from infantroll.env.warp import check_ready as check_warp
        from infantroll.env.warp import task_support

        for c in configs:
            reason = task_support(c.env) if c.ppo.backend == "warp" else None
            if reason:
                raise CohortError(reason)

        for device in devices:
            check_warp(device)
