"""Typed training settings: PPO presets and the run configuration saved as ``config.toml``."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import tomli_w

from infantroll.body.growth import check_age
from infantroll.env.config import RollConfig
from infantroll.typed import check_fields

NOISE_SCHEDULES: tuple[str, ...] = ("constant", "linear", "infant")
#: Exponent of infants' end-effector velocity spectra, 8 weeks -> 30 weeks (López et al.
#: 2026, arXiv 2606.16590): the ``infant`` noise schedule.
INFANT_NOISE_BETA: tuple[float, float] = (0.69, 0.88)
#: Largest allowed noise exponent (2 = Brownian / red noise).
MAX_NOISE_BETA = 2.0
INTRINSIC_REWARDS: tuple[str, ...] = ("none", "rnd")
#: Allowed values of ``PPOConfig.vec_env``.
VEC_ENVS = ("batched", "dummy")
#: Allowed values of ``PPOConfig.lr_schedule``.
LR_SCHEDULES: tuple[str, ...] = ("constant", "linear")


@dataclass(frozen=True)
class PPOConfig:
    """Stable-Baselines3 PPO settings (SB3 defaults unless a preset says otherwise).

    ``n_envs`` environments are stepped in one process; a rollout is
    ``n_envs * n_steps`` timesteps. ``vec_env`` is how: ``"batched"``
    (:class:`infantroll.env.batched.BatchedRollEnv`, N worlds of one model, bit-identical
    to the DummyVecEnv path and faster) or ``"dummy"`` (SB3 ``DummyVecEnv`` of
    ``Monitor``-wrapped ``RollEnv``; also the fallback for settings the batched env lacks).

    Exploration (all off by default, which is SB3's white Gaussian noise):

    ``noise_beta``, ``noise_schedule``, ``noise_beta_to``
        Coloured action noise (:mod:`infantroll.train.exploration`): the Gaussian's
        standard-normal draw comes from a per-env, per-episode 1/f^beta sequence of unit
        variance (0 = white, 1 = pink). ``constant`` keeps ``noise_beta``; ``linear`` goes
        from ``noise_beta`` to ``noise_beta_to`` over the run's ``total_timesteps``;
        ``infant`` is the published infant schedule 0.69 -> 0.88 (López et al. 2026) and
        ignores both values.
    ``use_sde``, ``sde_sample_freq``
        SB3's generalised state-dependent exploration (gSDE); -1 resamples once per rollout.
    ``intrinsic``, ``intrinsic_coef``
        ``"rnd"``: random network distillation; ``intrinsic_coef`` times the normalised
        intrinsic reward is added to the extrinsic reward before advantages are computed.

    ``target_kl``
        SB3's early stop of an update: the epochs end at the first minibatch whose
        approximate KL divergence from the rollout's policy exceeds 1.5 x ``target_kl``
        (0 = off, SB3's ``None``: every epoch runs).
    ``lr_schedule``
        ``constant`` (SB3's default) keeps ``learning_rate``; ``linear`` scales it by the
        fraction of ``total_timesteps`` still to go when an update starts, down to 0 for
        the update after the last rollout (SB3's ``LinearSchedule``; a resumed run goes
        on along the same line).
    ``log_std_init``
        Initial log standard deviation of the Gaussian policy (SB3's ``log_std_init``; 0
        = SB3's default, a standard deviation of 1 on every action in [-1, 1]).
    ``fused_adam``
        Adam through torch's fused CPU kernel (``torch.optim.Adam(fused=True)``): one
        kernel per update instead of ~10 tensor operations per weight tensor. The same
        algorithm with a different floating-point rounding, so weights drift apart from
        the unfused run's by rounding; off by default (``paper`` stays SB3's optimizer).
    ``lean_passes``
        Run the policy's rollout forward pass and its per-minibatch ``evaluate_actions``
        through :mod:`infantroll.train.lean`: SB3's numbers bit for bit (checked on the
        policy before each run uses them) with less Python per call. On by default, as it
        changes no result; ``false`` is SB3's own methods, for timing the difference.
    """

    learning_rate: float = 3e-4
    n_envs: int = 1
    n_steps: int = 2048
    batch_size: int = 64
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    net_arch: tuple[int, ...] = (64, 64)
    torch_threads: int = 1
    device: str = "cpu"
    noise_beta: float = 0.0
    noise_schedule: Literal["constant", "linear", "infant"] = "constant"
    noise_beta_to: float = 0.0
    use_sde: bool = False
    sde_sample_freq: int = -1
    intrinsic: Literal["none", "rnd"] = "none"
    intrinsic_coef: float = 1.0
    vec_env: Literal["batched", "dummy"] = "batched"
    target_kl: float = 0.0
    fused_adam: bool = False
    log_std_init: float = 0.0
    lr_schedule: Literal["constant", "linear"] = "constant"
    lean_passes: bool = True

    def __post_init__(self) -> None:
        check_fields(self, "ppo.")  # types first, so the range checks compare numbers
        for name in ("n_envs", "n_steps", "batch_size", "n_epochs", "torch_threads"):
            value = getattr(self, name)
            if value < 1:
                raise ValueError(f"ppo.{name}={value!r} is not allowed; expected an integer >= 1")
        if not self.net_arch or min(self.net_arch) < 1:
            raise ValueError(f"ppo.net_arch={list(self.net_arch)!r} is not allowed; expected a "
                             "non-empty list of layer widths >= 1 (e.g. [64, 64])")
        _positive(self, "learning_rate", "clip_range", "max_grad_norm")
        _non_negative(self, "ent_coef", "vf_coef", "target_kl")
        for name in ("gamma", "gae_lambda"):
            if not 0 <= getattr(self, name) <= 1:
                raise ValueError(f"ppo.{name}={getattr(self, name)!r} is not allowed; "
                                 "expected a number in [0, 1]")
        if not -5 <= self.log_std_init <= 2:
            raise ValueError(f"ppo.log_std_init={self.log_std_init!r} is not allowed; expected "
                             "a number in [-5, 2] (a standard deviation of 0.007 to 7.4)")
        if self.lr_schedule not in LR_SCHEDULES:
            raise ValueError(f"ppo.lr_schedule={self.lr_schedule!r} is not allowed; expected "
                             f"one of {list(LR_SCHEDULES)}")
        if self.vec_env not in VEC_ENVS:
            raise ValueError(f"ppo.vec_env={self.vec_env!r} is not allowed; expected one of "
                             f"{list(VEC_ENVS)}")
        if (self.n_envs * self.n_steps) % self.batch_size:
            raise ValueError(
                f"ppo.batch_size={self.batch_size} must divide the rollout "
                f"n_envs*n_steps={self.n_envs * self.n_steps}")
        self._check_exploration()

    def _check_exploration(self) -> None:
        for name in ("noise_beta", "noise_beta_to"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float) \
                    or not 0 <= value <= MAX_NOISE_BETA:
                raise ValueError(f"ppo.{name}={value!r} is not allowed; expected a number in "
                                 f"[0, {MAX_NOISE_BETA:g}]")
        if self.noise_schedule not in NOISE_SCHEDULES:
            raise ValueError(f"ppo.noise_schedule={self.noise_schedule!r} is not allowed; "
                             f"expected one of {list(NOISE_SCHEDULES)}")
        if not isinstance(self.use_sde, bool):
            raise ValueError(f"ppo.use_sde={self.use_sde!r} is not allowed; expected true or "
                             "false")
        freq = self.sde_sample_freq
        if isinstance(freq, bool) or not isinstance(freq, int) or freq < -1:
            raise ValueError(f"ppo.sde_sample_freq={freq!r} is not allowed; expected an "
                             "integer >= -1 (-1: once per rollout)")
        if self.use_sde and self.coloured_noise:
            raise ValueError(f"ppo.use_sde=True cannot be combined with coloured noise "
                             f"(ppo.noise_beta={self.noise_beta!r}, ppo.noise_schedule="
                             f"{self.noise_schedule!r}); gSDE brings its own noise")
        if self.intrinsic not in INTRINSIC_REWARDS:
            raise ValueError(f"ppo.intrinsic={self.intrinsic!r} is not allowed; expected one "
                             f"of {list(INTRINSIC_REWARDS)}")
        coef = self.intrinsic_coef
        if isinstance(coef, bool) or not isinstance(coef, int | float) \
                or not math.isfinite(coef) or coef < 0:
            raise ValueError(f"ppo.intrinsic_coef={coef!r} is not allowed; expected a finite "
                             "number >= 0")
        for name in ("noise_beta", "noise_beta_to", "intrinsic_coef"):
            object.__setattr__(self, name, float(getattr(self, name)))  # TOML may give ints

    @property
    def coloured_noise(self) -> bool:
        """Whether actions are sampled with coloured (not white) Gaussian noise."""
        if self.noise_schedule == "infant":
            return True
        if self.noise_schedule == "linear":
            return self.noise_beta != 0 or self.noise_beta_to != 0
        return self.noise_beta != 0

    @property
    def noise_beta_range(self) -> tuple[float, float]:
        """(start, end) exponent of the noise schedule over the run."""
        if self.noise_schedule == "infant":
            return INFANT_NOISE_BETA
        if self.noise_schedule == "linear":
            return float(self.noise_beta), float(self.noise_beta_to)
        return float(self.noise_beta), float(self.noise_beta)

    @property
    def exploration(self) -> str:
        """Short label of the exploration method (``white``, ``pink``, ``infant``, ...).

        ``beta<b>`` is a constant exponent other than 0 and 1, ``beta<a>-<b>`` a linear
        schedule; ``gsde``, ``rnd``; combinations are joined by ``+``.
        """
        start, end = self.noise_beta_range
        if self.noise_schedule == "infant":
            parts = ["infant"]
        elif start != end:
            parts = [f"beta{start:g}-{end:g}"]
        else:
            parts = [{0.0: "white", 1.0: "pink"}.get(start, f"beta{start:g}")]
        if self.use_sde:
            parts = ["gsde"]
        if self.intrinsic != "none":
            parts = [p for p in parts if p != "white"] + [self.intrinsic]
        return "+".join(parts)

    @property
    def rollout_size(self) -> int:
        """Timesteps collected between two updates."""
        return self.n_envs * self.n_steps


def _positive(config: PPOConfig, *names: str) -> None:
    for name in names:
        if not getattr(config, name) > 0:
            raise ValueError(f"ppo.{name}={getattr(config, name)!r} is not allowed; expected "
                             "a number > 0")


def _non_negative(config: PPOConfig, *names: str) -> None:
    for name in names:
        if not getattr(config, name) >= 0:
            raise ValueError(f"ppo.{name}={getattr(config, name)!r} is not allowed; expected "
                             "a number >= 0")


#: ``paper``: SB3 defaults, lr 3e-4, one env (the paper's set-up). ``fast``: eight worlds
#: in one process with the same 2048-step rollout, a 4x larger minibatch (a quarter of
#: the per-minibatch update cost), torch's fused Adam, and lr 1.2e-3 with SB3's KL early
#: stop (``target_kl`` 0.4): Adam moves each weight about ``lr`` per step, so fewer,
#: larger steps need a larger lr, and the early stop ends an update once the policy has
#: moved as far as a KL of 0.6 from the rollout's, which keeps the larger lr from running
#: away. Measured against ``paper`` in the README (9-month body, seeds 0-32): 3 of 33
#: seeds without 70 % training success by 1e6 steps against ``paper``'s 0 of 34 (Fisher
#: p = 0.11; not shown to differ, not shown equal), median first 70 % 406k against 397k.
#: Until 2026-12-17 ``fast`` was lr 1.8e-3 with ``target_kl`` 0.6, which missed on 6 of
#: 25 (Fisher p = 0.004 against ``paper``); runs keep the values they trained with in
#: ``config.toml``.
PPO_PRESETS: Mapping[str, PPOConfig] = MappingProxyType({
    "paper": PPOConfig(),
    "fast": PPOConfig(n_envs=8, n_steps=256, batch_size=256, learning_rate=1.2e-3,
                      target_kl=0.4, fused_adam=True),
})


def ppo_preset(name: str) -> PPOConfig:
    """PPO settings of a named preset."""
    try:
        return PPO_PRESETS[name]
    except KeyError:
        raise ValueError(f"preset={name!r} is not a PPO preset; allowed: "
                         f"{sorted(PPO_PRESETS)}") from None


@dataclass(frozen=True)
class GrowthConfig:
    """Growth during training: body and actuation ages rise linearly with timesteps.

    Off while every age is None (the default). A pair left None is resolved when the
    run's :class:`TrainConfig` is made: unset actuation ages follow the body's
    (``actuation_from = body_from``, ...), an unset body pair holds the env's body age.
    The env's ages in ``config.toml`` are then the final ages, which is what an
    evaluation uses by default.

    Attributes
    ----------
    body_from, body_to, actuation_from, actuation_to
        Months at timestep 0 and at ``until_timesteps``.
    until_timesteps
        Timestep at which the final ages are reached (0: the end of the run).
    step_months
        Largest age change between two rebuilds; the ages move in equal increments of
        at most this size, so a 3 -> 9 month run grows in 24 steps of 0.25 month.
    """

    body_from: float | None = None
    body_to: float | None = None
    actuation_from: float | None = None
    actuation_to: float | None = None
    until_timesteps: int = 0
    step_months: float = 0.25

    def __post_init__(self) -> None:
        check_fields(self, "growth.")  # types first, so the range checks compare numbers
        for a, b in (("body_from", "body_to"), ("actuation_from", "actuation_to")):
            first, second = getattr(self, a), getattr(self, b)
            if (first is None) != (second is None):
                raise ValueError(f"growth.{a}={first!r} and growth.{b}={second!r}: set both "
                                 "or neither")
            for name, value in ((a, first), (b, second)):
                if value is not None:
                    if isinstance(value, bool):
                        raise ValueError(f"growth.{name}={value!r} is not a number of months")
                    object.__setattr__(self, name, check_age(value, f"growth.{name}"))
        if (isinstance(self.until_timesteps, bool) or int(self.until_timesteps)
                != self.until_timesteps or self.until_timesteps < 0):
            raise ValueError(f"growth.until_timesteps={self.until_timesteps!r} is not allowed; "
                             "expected an integer >= 0 (0: the whole run)")
        if isinstance(self.step_months, bool) or not (0 < self.step_months <= 24):
            raise ValueError(f"growth.step_months={self.step_months!r} is not allowed; "
                             "expected months in (0, 24]")

    @property
    def enabled(self) -> bool:
        """True if any age grows (a pair is set)."""
        return self.body_from is not None or self.actuation_from is not None

    def resolved(self, env: RollConfig) -> GrowthConfig:
        """Every pair filled in (see the class docstring)."""
        body_from, body_to = ((env.body_age, env.body_age) if self.body_from is None
                              else (self.body_from, self.body_to))
        act_from, act_to = ((body_from, body_to) if self.actuation_from is None
                            else (self.actuation_from, self.actuation_to))
        return replace(self, body_from=body_from, body_to=body_to, actuation_from=act_from,
                       actuation_to=act_to)

    def ages_at(self, timesteps: int, total_timesteps: int) -> tuple[float, float]:
        """The (body, actuation) ages in effect at ``timesteps``.

        They move in equal increments of at most :attr:`step_months` and reach the
        final ages exactly when growth ends.
        """
        until = self.until_timesteps or total_timesteps
        frac = min(1.0, max(0.0, timesteps / until))

        def age(start: float | None, end: float | None) -> float:
            assert start is not None and end is not None, "resolve() the growth first"
            n = max(1, math.ceil(abs(end - start) / self.step_months - 1e-9))
            k = n if frac >= 1.0 else math.floor(frac * n)
            return end if k == n else start + (end - start) * k / n

        return age(self.body_from, self.body_to), age(self.actuation_from, self.actuation_to)

    def to_dict(self) -> dict[str, Any]:
        """TOML-ready dict (None ages left out)."""
        return {k: v for k, v in asdict(self).items() if v is not None}


@dataclass(frozen=True)
class TrainConfig:
    """One training run: task, learner, seed, budget and (optional) growth."""

    env: RollConfig = field(default_factory=RollConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    preset: str = "paper"
    seed: int = 0
    total_timesteps: int = 1_000_000
    checkpoint_every: int = 100_000
    growth: GrowthConfig = field(default_factory=GrowthConfig)

    def __post_init__(self) -> None:
        check_fields(self)
        ppo_preset(self.preset)
        if self.growth.enabled:
            growth = self.growth.resolved(self.env)
            object.__setattr__(self, "growth", growth)
            # The env section holds the final ages: what the policy ends up trained on.
            object.__setattr__(self, "env", replace(self.env, body_age=growth.body_to,
                                                    actuation_age=growth.actuation_to))
        if int(self.total_timesteps) != self.total_timesteps or self.total_timesteps <= 0:
            raise ValueError(f"steps={self.total_timesteps!r} is not allowed; expected an "
                             "integer > 0")
        if int(self.checkpoint_every) != self.checkpoint_every or self.checkpoint_every <= 0:
            raise ValueError(f"checkpoint_every={self.checkpoint_every!r}; expected an "
                             "integer > 0")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed={self.seed!r}; expected an integer >= 0")

    def to_dict(self) -> dict[str, Any]:
        """Nested plain dict, every default resolved (TOML-ready)."""
        out = asdict(self)
        out["env"] = self.env.to_dict()
        out["ppo"]["net_arch"] = list(self.ppo.net_arch)
        out["growth"] = self.growth.to_dict()
        return out

    @classmethod
    def from_dict(cls, values: dict[str, Any]) -> TrainConfig:
        """Inverse of :meth:`to_dict`; unknown keys anywhere are errors."""
        values = dict(values)
        _reject_unknown(values, cls, "")
        env = RollConfig.from_dict(values.pop("env", {}))
        ppo_values = values.pop("ppo", {})
        _reject_unknown(ppo_values, PPOConfig, "ppo.")
        growth_values = values.pop("growth", {})
        _reject_unknown(growth_values, GrowthConfig, "growth.")
        return cls(env=env, ppo=PPOConfig(**ppo_values), growth=GrowthConfig(**growth_values),
                   **values)

    def with_overrides(self, overrides: dict[str, Any]) -> TrainConfig:
        """Apply dotted overrides such as ``{"env.alpha": 0.04, "ppo.learning_rate": 1e-4}``.

        ``preset`` re-bases every PPO setting on that preset first; the ``ppo.*`` keys
        given with it then apply on top, so the saved config never carries a preset name
        with another preset's settings.
        """
        nested = self.to_dict()
        overrides = dict(overrides)
        if "preset" in overrides:
            name = overrides.pop("preset")
            nested["preset"] = name
            nested["ppo"] = asdict(ppo_preset(name)) if isinstance(name, str) else {}
            nested["ppo"]["net_arch"] = list(nested["ppo"].get("net_arch", []))
        growth_keys = [f.name for f in fields(GrowthConfig)]
        for key, value in overrides.items():
            section, _, name = key.rpartition(".")
            target = nested.get(section) if section else nested
            # Growth ages that are unset (None) are absent from the dict but settable.
            known = name in growth_keys if section == "growth" else (
                isinstance(target, dict) and name in target and not isinstance(target[name],
                                                                                dict))
            if section not in ("", "env", "ppo", "growth") or not known:
                allowed = set(_flatten(nested)) | {f"growth.{k}" for k in growth_keys}
                raise ValueError(f"unknown setting {key!r}; allowed: "
                                 f"{', '.join(sorted(allowed))}")
            target[name] = value
        return TrainConfig.from_dict(nested)

    def differences(self, other: TrainConfig) -> dict[str, tuple[Any, Any]]:
        """Dotted keys whose values differ: ``{key: (self's value, other's value)}``."""
        mine, theirs = _flatten(self.to_dict()), _flatten(other.to_dict())
        return {k: (mine.get(k), theirs.get(k)) for k in sorted(set(mine) | set(theirs))
                if mine.get(k) != theirs.get(k)}


def _reject_unknown(values: dict[str, Any], cls: type, prefix: str) -> None:
    allowed = {f.name for f in fields(cls)}
    unknown = sorted(set(values) - allowed)
    if unknown:
        raise ValueError(f"unknown setting(s) {[prefix + u for u in unknown]}; allowed: "
                         f"{sorted(prefix + a for a in allowed)}")


def _flatten(nested: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for key, value in nested.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


def make_config(body_age: float = 9.0, actuation_age: float | None = None, *,
                preset: str = "paper", seed: int = 0, steps: int = 1_000_000,
                checkpoint_every: int = 100_000, growth: GrowthConfig | None = None,
                **env_settings: Any) -> TrainConfig:
    """Convenience constructor: a preset plus the usual knobs."""
    env = RollConfig(body_age=body_age, actuation_age=actuation_age, **env_settings)
    return TrainConfig(env=env, ppo=ppo_preset(preset), preset=preset, seed=seed,
                       total_timesteps=steps, checkpoint_every=checkpoint_every,
                       growth=growth or GrowthConfig())


def save_config(path: Path, config: TrainConfig) -> None:
    """Write ``config`` as TOML (atomically)."""
    from infantroll.atomic import atomic_write_bytes

    atomic_write_bytes(path, tomli_w.dumps(config.to_dict()).encode())


def load_config(path: Path) -> TrainConfig:
    """Read a ``config.toml`` written by :func:`save_config`.

    Raises
    ------
    ValueError
        If the file is not valid TOML or holds a bad setting (the message names the file).
    """
    with open(path, "rb") as fh:
        try:
            values = tomllib.load(fh)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"{path} is not valid TOML: {err}") from None
    try:
        return TrainConfig.from_dict(values)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
