"""Typed training settings: PPO presets and the run configuration saved as ``config.toml``."""

from __future__ import annotations

import math
import tomllib
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, get_args

import tomli_w

from infantroll.body.growth import MAX_AGE_MONTHS, MIN_AGE_MONTHS, check_age
from infantroll.env.config import RollConfig, with_task_defaults
from infantroll.typed import (
    SettingError,
    SettingRow,
    check_fields,
    reject_unknown,
    setting,
    setting_rows,
)

#: Coloured-noise schedules of ``PPOConfig.noise_schedule``.
NoiseSchedule = Literal["constant", "linear", "infant"]
NOISE_SCHEDULES: tuple[str, ...] = get_args(NoiseSchedule)
#: Exponent of infants' end-effector velocity spectra, 8 weeks -> 30 weeks (López et al.
#: 2026, arXiv 2606.16590): the ``infant`` noise schedule.
INFANT_NOISE_BETA: tuple[float, float] = (0.69, 0.88)
#: Largest allowed noise exponent (2 = Brownian / red noise).
MAX_NOISE_BETA = 2.0
IntrinsicReward = Literal["none", "rnd"]
INTRINSIC_REWARDS: tuple[str, ...] = get_args(IntrinsicReward)
#: Allowed values of ``PPOConfig.vec_env``.
VecEnv = Literal["batched", "dummy"]
VEC_ENVS: tuple[str, ...] = get_args(VecEnv)
#: Allowed values of ``PPOConfig.lr_schedule``.
LrSchedule = Literal["constant", "linear"]
LR_SCHEDULES: tuple[str, ...] = get_args(LrSchedule)
#: Allowed values of ``PPOConfig.backend`` (the physics of the training worlds).
Backend = Literal["mujoco", "warp"]
BACKENDS: tuple[str, ...] = get_args(Backend)


@dataclass(frozen=True)
class PPOConfig:
    """Stable-Baselines3 PPO settings (SB3 defaults unless a preset says otherwise).

    ``n_envs`` environments are stepped in one process; a rollout is
    ``n_envs * n_steps`` timesteps. The exploration settings (coloured noise, gSDE,
    RND) are all off by default, which is SB3's white Gaussian noise. Each field's
    ``doc`` says what it means (``infantroll config --reference`` lists them all).
    """

    learning_rate: float = setting(3e-4, gt=0, doc="Adam step size (SB3's learning_rate).")
    n_envs: int = setting(1, ge=1, doc="Environments stepped in one process.")
    n_steps: int = setting(2048, ge=1, doc="Steps per environment and rollout.")
    batch_size: int = setting(64, ge=1, doc="Minibatch size; must divide n_envs * n_steps.")
    n_epochs: int = setting(10, ge=1, doc="Passes over each rollout.")
    gamma: float = setting(0.99, ge=0, le=1, doc="Discount factor.")
    gae_lambda: float = setting(0.95, ge=0, le=1, doc="GAE bias-variance trade-off.")
    clip_range: float = setting(0.2, gt=0, doc="PPO clipping parameter.")
    ent_coef: float = setting(0.0, ge=0, doc="Entropy coefficient of the loss.")
    vf_coef: float = setting(0.5, ge=0, doc="Value-function coefficient of the loss.")
    max_grad_norm: float = setting(0.5, gt=0, doc="Gradient clipping norm.")
    net_arch: tuple[int, ...] = setting((64, 64), doc="Hidden layer widths of the policy and "
                                                      "value networks.")
    torch_threads: int = setting(1, ge=1, doc="torch.set_num_threads for the run.")
    device: str = setting("cpu", doc="torch device.")
    noise_beta: float = setting(0.0, ge=0, le=MAX_NOISE_BETA,
                                doc="Coloured action noise (infantroll.train.exploration): the "
                                    "Gaussian's standard-normal draw comes from a per-env, "
                                    "per-episode 1/f^beta sequence of unit variance (0 = "
                                    "white, 1 = pink).")
    noise_schedule: NoiseSchedule = setting(
        "constant", doc="constant keeps noise_beta; linear goes from noise_beta to "
                        "noise_beta_to over the run's total_timesteps; infant is the published "
                        "infant schedule 0.69 -> 0.88 (López et al. 2026) and ignores both.")
    noise_beta_to: float = setting(0.0, ge=0, le=MAX_NOISE_BETA,
                                   doc="Final exponent of the linear noise schedule.")
    use_sde: bool = setting(False, doc="SB3's generalised state-dependent exploration (gSDE).")
    sde_sample_freq: int = setting(-1, ge=-1, doc="gSDE resampling period in steps; -1 "
                                                  "resamples once per rollout.")
    intrinsic: IntrinsicReward = setting(
        "none", doc="rnd: random network distillation; intrinsic_coef times the normalised "
                    "intrinsic reward is added to the extrinsic reward before advantages "
                    "are computed.")
    intrinsic_coef: float = setting(1.0, ge=0, doc="Weight of the intrinsic reward.")
    vec_env: VecEnv = setting(
        "batched", doc="batched: infantroll.env.batched.BatchedRollEnv, N worlds of one "
                       "model, bit-identical to the dummy path and faster; dummy: SB3 "
                       "DummyVecEnv of Monitor-wrapped RollEnv (also the fallback for "
                       "settings the batched env lacks).")
    target_kl: float = setting(0.0, ge=0,
                               doc="SB3's early stop of an update: the epochs end at the first "
                                   "minibatch whose approximate KL divergence from the "
                                   "rollout's policy exceeds 1.5 x target_kl (0 = off, SB3's "
                                   "None: every epoch runs).")
    fused_adam: bool = setting(False,
                               doc="Adam through torch's fused CPU kernel: one kernel per "
                                   "update instead of ~10 tensor operations per weight "
                                   "tensor; the same algorithm with a different rounding, so "
                                   "weights drift apart from the unfused run's (paper keeps "
                                   "SB3's optimizer). A cohort (train --cohort) uses the fused "
                                   "kernel either way; its members' meta.json say so.")
    log_std_init: float = setting(0.0, ge=-5, le=2,
                                  doc="Initial log standard deviation of the Gaussian policy "
                                      "(SB3's log_std_init; 0 = a standard deviation of 1 on "
                                      "every action in [-1, 1]).")
    lr_schedule: LrSchedule = setting(
        "constant", doc="constant (SB3's default) keeps learning_rate; linear scales it by "
                        "the fraction of total_timesteps still to go when an update starts, "
                        "down to 0 for the update after the last rollout (SB3's "
                        "LinearSchedule; a resumed run goes on along the same line).")
    lean_passes: bool = setting(True,
                                doc="Run the policy's rollout forward pass and its "
                                    "per-minibatch evaluate_actions through "
                                    "infantroll.train.lean: SB3's numbers bit for bit "
                                    "(checked on the policy before each run uses them) with "
                                    "less Python per call; false is SB3's own methods, for "
                                    "timing the difference.")
    backend: Backend = setting(
        "mujoco", doc="Physics of the training worlds: mujoco (CPU MuJoCo) or warp (MuJoCo "
                      "Warp, infantroll.env.warp.WarpWorlds, float32; cohort training only; "
                      'needs pip install -e ".[gpu]"; docs/gpu.md).')
    warp_device: str = setting("cuda", doc="Warp device of ppo.backend=warp: cuda, cuda:N or "
                                           "cpu.")

    def __post_init__(self) -> None:
        check_fields(self, "ppo.")  # types, bounds and choices; then what relates fields
        if not self.net_arch or min(self.net_arch) < 1:
            raise ValueError(f"ppo.net_arch={list(self.net_arch)!r} is not allowed; expected a "
                             "non-empty list of layer widths >= 1 (e.g. [64, 64])")
        device = self.warp_device
        if device not in ("cpu", "cuda") and not (device.startswith("cuda:")
                                                  and device[5:].isdigit()):
            raise ValueError(f"ppo.warp_device={device!r} is not allowed; expected "
                             '"cuda", "cuda:N" or "cpu"')
        if (self.n_envs * self.n_steps) % self.batch_size:
            raise ValueError(
                f"ppo.batch_size={self.batch_size} must divide the rollout "
                f"n_envs*n_steps={self.n_envs * self.n_steps}")
        if self.use_sde and self.coloured_noise:
            raise ValueError(f"ppo.use_sde=True cannot be combined with coloured noise "
                             f"(ppo.noise_beta={self.noise_beta!r}, ppo.noise_schedule="
                             f"{self.noise_schedule!r}); gSDE brings its own noise")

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


#: ``paper``: SB3 defaults, lr 3e-4, one env (the paper's set-up). ``fast``: eight worlds
#: in one process with the same 2048-step rollout, a 4x larger minibatch (a quarter of
#: the per-minibatch update cost), torch's fused Adam, and lr 1.2e-3 with SB3's KL early
#: stop (``target_kl`` 0.4): Adam moves each weight about ``lr`` per step, so fewer,
#: larger steps need a larger lr, and the early stop ends an update once the policy has
#: moved as far as a KL of 0.6 from the rollout's, which keeps the larger lr from running
#: away. Measured against ``paper`` in docs/learning.md (9-month body, seeds 0-32): 3 of 33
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


#: Each preset's version, raised whenever its settings change (recorded in every run's
#: ``meta.json`` as ``preset_version``). ``paper`` 1: SB3's defaults, as in the paper.
#: ``fast`` 1 (2026-12-13): minibatch 256, lr 6e-4; 2 (2026-12-16): lr 1.8e-3 with
#: ``target_kl`` 0.6; 3 (since 2026-12-17): lr 1.2e-3 with ``target_kl`` 0.4.
PRESET_VERSIONS: Mapping[str, int] = MappingProxyType({"paper": 1, "fast": 3})


def preset_version(name: str) -> int:
    """The current version of preset ``name`` (:data:`PRESET_VERSIONS`)."""
    ppo_preset(name)  # an unknown name raises SettingError
    return PRESET_VERSIONS[name]


def ppo_preset(name: str) -> PPOConfig:
    """PPO settings of a named preset."""
    try:
        return PPO_PRESETS[name]
    except (KeyError, TypeError):
        raise SettingError(f"preset={name!r} is not allowed; expected one of "
                           f"{list(PPO_PRESETS)}") from None


@dataclass(frozen=True)
class GrowthConfig:
    """Growth during training: body and actuation ages rise linearly with timesteps.

    Off while every age is None (the default). A pair left None is resolved when the
    run's :class:`TrainConfig` is made: unset actuation ages follow the body's
    (``actuation_from = body_from``, ...), an unset body pair holds the env's body age.
    The env's ages in ``config.toml`` are then the final ages, which is what an
    evaluation uses by default.

    Each field's ``doc`` says what it means.
    """

    body_from: float | None = setting(
        None, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
        doc="Body age (months) at timestep 0; set with body_to or not at all.")
    body_to: float | None = setting(None, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
                                    doc="Body age (months) at until_timesteps.")
    actuation_from: float | None = setting(
        None, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
        doc="Actuation age (months) at timestep 0; none: follows the body's.")
    actuation_to: float | None = setting(None, ge=MIN_AGE_MONTHS, le=MAX_AGE_MONTHS,
                                         doc="Actuation age (months) at until_timesteps.")
    until_timesteps: int = setting(0, ge=0, doc="Timestep at which the final ages are "
                                                "reached (0: the end of the run).")
    step_months: float = setting(0.25, gt=0, le=24,
                                 doc="Largest age change between two rebuilds; the ages move "
                                     "in equal increments of at most this size, so a 3 -> 9 "
                                     "month run grows in 24 steps of 0.25 month.")

    def __post_init__(self) -> None:
        check_fields(self, "growth.")  # types, bounds and choices first
        for a, b in (("body_from", "body_to"), ("actuation_from", "actuation_to")):
            first, second = getattr(self, a), getattr(self, b)
            if (first is None) != (second is None):
                raise ValueError(f"growth.{a}={first!r} and growth.{b}={second!r}: set both "
                                 "or neither")
            for name, value in ((a, first), (b, second)):
                if value is not None:
                    object.__setattr__(self, name, check_age(value, f"growth.{name}"))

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
    """One training run: task, learner, seed, budget and (optional) growth.

    Every setting has a dotted path (``env.alpha``, ``ppo.learning_rate``, ``seed``):
    the key of ``--set``, of :meth:`with_overrides` and of an experiment condition.
    """

    env: RollConfig = field(default_factory=RollConfig)
    ppo: PPOConfig = field(default_factory=PPOConfig)
    preset: str = setting("paper", choices=tuple(PPO_PRESETS),
                          doc="PPO preset the ppo settings start from (setting it re-bases "
                              "every ppo setting on that preset).")
    seed: int = setting(0, ge=0, doc="Random seed of PPO and the environments.")
    total_timesteps: int = setting(1_000_000, gt=0, doc="Environment timesteps of the run.")
    checkpoint_every: int = setting(100_000, gt=0, doc="Checkpoint period in timesteps.")
    growth: GrowthConfig = field(default_factory=GrowthConfig)

    def __post_init__(self) -> None:
        check_fields(self)
        if self.growth.enabled:
            growth = self.growth.resolved(self.env)
            object.__setattr__(self, "growth", growth)
            assert growth.body_to is not None  # resolved() fills every age
            # The env section holds the final ages: what the policy ends up trained on.
            object.__setattr__(self, "env", replace(self.env, body_age=growth.body_to,
                                                    actuation_age=growth.actuation_to))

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
        sections = {"env": RollConfig, "ppo": PPOConfig, "growth": GrowthConfig}
        nested = {name: values.pop(name, {}) for name in sections}
        keys = list(values) + [f"{name}.{k}" for name, table in nested.items()
                               if isinstance(table, dict) for k in table]
        reject_unknown(keys, setting_paths())
        for name, table in nested.items():
            if not isinstance(table, dict):
                raise ValueError(f"{name}={table!r} is not allowed; expected a table of "
                                 f"{sections[name].__name__} settings")
        return cls(env=RollConfig.from_dict(nested["env"]), ppo=PPOConfig(**nested["ppo"]),
                   growth=GrowthConfig(**nested["growth"]), **values)

    def with_overrides(self, overrides: Mapping[str, Any]) -> TrainConfig:
        """Apply dotted overrides such as ``{"env.alpha": 0.04, "ppo.learning_rate": 1e-4}``.

        ``preset`` re-bases every PPO setting on that preset first; the ``ppo.*`` keys
        given with it then apply on top, so the saved config never carries a preset name
        with another preset's settings. An actuation age that follows the body age
        (None) goes on following it when ``env.body_age`` is overridden. A new
        ``env.task`` brings its own start, hold and episode length
        (:func:`infantroll.env.config.with_task_defaults`) unless those are overridden too.
        """
        overrides = dict(overrides)
        reject_unknown(overrides, setting_paths())
        overrides = with_task_defaults(overrides, self.env.task, "env.")
        nested = self.to_dict()
        if "env.body_age" in overrides and self.env.actuation_age is None:
            nested["env"]["actuation_age"] = None
        if "preset" in overrides:
            name = overrides.pop("preset")
            nested["preset"] = name
            nested["ppo"] = asdict(ppo_preset(name)) if isinstance(name, str) else {}
        for key, value in overrides.items():
            section, _, name = key.rpartition(".")
            (nested[section] if section else nested)[name] = value
        return TrainConfig.from_dict(nested)

    def differences(self, other: TrainConfig) -> dict[str, tuple[Any, Any]]:
        """Dotted keys whose values differ: ``{key: (self's value, other's value)}``."""
        mine, theirs = _flatten(self.to_dict()), _flatten(other.to_dict())
        return {k: (mine.get(k), theirs.get(k)) for k in sorted(set(mine) | set(theirs))
                if mine.get(k) != theirs.get(k)}


def _flatten(nested: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for key, value in nested.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            out[key] = value
    return out


def setting_paths() -> list[str]:
    """Every dotted path a :class:`TrainConfig` setting can be given by."""
    return [row.path for row in settings()]


def settings() -> list[SettingRow]:
    """Every setting of a run (env, ppo, top level, growth) with type, default and doc."""
    return setting_rows(TrainConfig)


def make_config(body_age: float = RollConfig.body_age, actuation_age: float | None = None, *,
                preset: str = TrainConfig.preset, seed: int = TrainConfig.seed,
                steps: int = TrainConfig.total_timesteps,
                checkpoint_every: int = TrainConfig.checkpoint_every,
                growth: GrowthConfig | None = None, **env_settings: Any) -> TrainConfig:
    """Convenience constructor: a preset plus the usual knobs (defaults: the fields').

    A ``task`` other than the roll brings its own start, hold and episode length unless
    they are given (:func:`infantroll.env.config.with_task_defaults`).
    """
    env = RollConfig(body_age=body_age, actuation_age=actuation_age,
                     **with_task_defaults(env_settings))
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
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is not valid TOML or holds a bad setting (the message names the file).
    """
    if not Path(path).is_file():
        raise FileNotFoundError(f"{path} is not a file; give a config.toml (a run folder's, "
                                "or one written by hand: infantroll config --reference)")
    with open(path, "rb") as fh:
        try:
            values = tomllib.load(fh)
        except tomllib.TOMLDecodeError as err:
            raise ValueError(f"{path} is not valid TOML: {err}") from None
    try:
        return TrainConfig.from_dict(values)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None
