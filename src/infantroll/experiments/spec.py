"""Experiment specs: which runs to train and how to evaluate them, typed on load.

A spec is a TOML file (or a built-in preset, :mod:`infantroll.experiments.presets`)::

    name = "tiny"
    seeds = [0, 1]              # or a count: seeds = 18 means 0..17
    timesteps = 2048
    # optional: checkpoint_every, preset ("paper" | "fast"), retries, max_runs
    [[conditions]]
    body_age = 3                # actuation_age defaults to body_age
    [[conditions]]
    body_age = 9
    ppo.n_epochs = 5            # any run setting, by the dotted path of --set
    [evaluation]
    episodes = 2
    # optional: embodiments ("matched" | "grid"), grid_ages, pattern_episodes,
    # single_model_episodes, single_model, single_model_seed,
    # actions ("deterministic" | "sampled" | "both": how pattern episodes choose
    # actions), pattern_ages (main ages that get pattern episodes; [] = all),
    # sensitivity (true: each main run also writes analysis/sensitivity.csv)
    # optional tables:
    # [sweep]  body_age, actuation_age, alpha = [...], lr = [...], seeds, preset
    # [env]    task settings for every run (e.g. max_steps); see RollConfig
    # [ppo]    PPO settings for every run (e.g. n_steps); see PPOConfig

A condition sets run settings by their dotted paths (``env.alpha``, ``ppo.noise_beta``,
``growth.body_from``: the keys of ``infantroll train --set``), plus ``name``, ``seeds``
and ``preset``. The short keys of earlier specs (``body_age``, ``alpha``, ``lr``, the
switches ``start``, ``touch``, ... and the exploration settings ``noise_beta``, ...) are
read as the dotted path :data:`CONDITION_ALIASES` gives them.

Unknown keys are errors that name the key and the allowed ones. A spec planning more
than ``max_runs`` training runs (default :data:`MAX_RUNS`) is refused before anything
is expanded, so that a typo such as ``seeds = 1000000`` cannot start a million jobs;
a study that is meant to be that large says so with ``max_runs``. Every default is
resolved on load, so :meth:`ExperimentSpec.to_dict` is the complete description that
is saved as ``experiment.toml`` next to the runs.
"""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, get_args

import tomli_w

from infantroll.body.growth import check_age
from infantroll.env.config import RollConfig
from infantroll.train.config import (
    GrowthConfig,
    PPOConfig,
    TrainConfig,
    make_config,
    ppo_preset,
    setting_paths,
)
from infantroll.typed import check_fields, check_value, reject_unknown, setting

#: Ages of the cross-embodiment grid (paper Fig. 3).
GRID_AGES: tuple[float, ...] = (1.0, 3.0, 6.0, 9.0)
EmbodimentPlan = Literal["matched", "grid"]
EMBODIMENT_PLANS: tuple[str, ...] = get_args(EmbodimentPlan)
#: How pattern episodes choose actions (success rates always use the policy's mean).
ActionPlan = Literal["deterministic", "sampled", "both"]
ACTION_PLANS: tuple[str, ...] = get_args(ActionPlan)
#: Task settings that a condition owns; they may not be set for all runs in ``[env]``.
_CONDITION_ENV_KEYS = frozenset({"body_age", "actuation_age", "alpha"})
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")
#: Effort-penalty weight of a condition that sets none (the paper's 0.02).
DEFAULT_ALPHA: float = RollConfig.alpha
#: The paper's Fig. 6 model is "an individual training instance from a 9-month-old
#: embodiment".
_SINGLE_MODEL_AGE = 9.0
#: Task switches (issue 11), off by default; each gets a default-name suffix.
SWITCH_KEYS: tuple[str, ...] = ("start", "motor_delay_ms", "sensor_delay_ms", "touch",
                                "incline_deg", "incline_axis")
#: Exploration settings (study conditions); the default name gets the method's label.
EXPLORATION_KEYS: tuple[str, ...] = ("noise_beta", "noise_schedule", "noise_beta_to",
                                     "use_sde", "sde_sample_freq", "intrinsic",
                                     "intrinsic_coef")
#: The short condition keys of spec files and the dotted run setting each stands for.
#: Any dotted path of :func:`infantroll.train.config.setting_paths` under ``env.``,
#: ``ppo.`` or ``growth.`` is a condition key as well.
CONDITION_ALIASES: Mapping[str, str] = MappingProxyType({
    "body_age": "env.body_age", "actuation_age": "env.actuation_age", "alpha": "env.alpha",
    "lr": "ppo.learning_rate",
    **{key: f"env.{key}" for key in SWITCH_KEYS},
    **{key: f"ppo.{key}" for key in EXPLORATION_KEYS},
})
#: Training runs a spec may plan unless its ``max_runs`` allows more: 40 times the
#: built-in ``paper`` preset's 234 (90 main runs and the sweep), far beyond any study on
#: one machine, and still small enough to expand and print at once.
MAX_RUNS: int = 10_000
#: Condition keys that are the spec's own, not run settings.
_CONDITION_OWN_KEYS = ("name", "seeds", "preset")


# -- typed readers ---------------------------------------------------------------------
def _int(value: Any, key: str, *, minimum: int = 0) -> int:
    # bool is an int subclass in Python; `episodes = true` is a mistake, not 1.
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{key}={value!r} is not allowed; expected an integer >= {minimum}")
    return int(value)


def _float(value: Any, key: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key}={value!r} is not allowed; expected a number")
    out = float(value)
    if not math.isfinite(out) or out < 0 or (positive and out == 0):
        raise ValueError(f"{key}={value!r} is not allowed; expected a finite number "
                         f"{'> 0' if positive else '>= 0'}")
    return out


def _str(value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise ValueError(f"{key}={value!r} is not allowed; expected a string")
    return value


def _seeds(value: Any, key: str, limit: int = MAX_RUNS) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        count = _int(value, key, minimum=1)
        if count > limit:  # before range(): a count of 10**12 must not be expanded
            raise ValueError(_too_many(f"{key}={count}", count, limit))
        return tuple(range(count))
    if not isinstance(value, list | tuple) or not value:
        raise ValueError(f"{key}={value!r} is not allowed; expected a non-empty list of "
                         "seeds or a count")
    seeds = tuple(_int(v, f"{key}[{i}]") for i, v in enumerate(value))
    if len(set(seeds)) != len(seeds):
        raise ValueError(f"{key}={list(seeds)} lists a seed twice")
    return seeds


def _too_many(what: str, runs: int, limit: int) -> str:
    return (f"{what} plans {runs} training runs, more than max_runs={limit}; set "
            f"max_runs = {runs} at the top of the spec if the study is meant to be that "
            "large")


def _floats(value: Any, key: str, *, positive: bool = False) -> tuple[float, ...]:
    if not isinstance(value, list | tuple):
        raise ValueError(f"{key}={value!r} is not allowed; expected a list of numbers")
    return tuple(_float(v, f"{key}[{i}]", positive=positive) for i, v in enumerate(value))


def _table(value: Any, key: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise ValueError(f"{key} must be a table, got {value!r}")
    return value


def _check_name(name: str, key: str) -> str:
    if not _NAME_RE.match(name):
        raise ValueError(f"{key}={name!r} is not allowed; use letters, digits, '_', '.', "
                         "'-' (it names a folder)")
    return name


def _preset(name: Any, key: str) -> str:
    return check_value(TrainConfig, "preset", name, key)


def _age(value: Any, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{key}={value!r} is not a number of months")
    return check_age(value, key)


# -- the spec --------------------------------------------------------------------------
@dataclass(frozen=True)
class Condition:
    """One training condition, trained once per seed.

    Attributes
    ----------
    name : str
        Folder-safe label; runs are ``runs/<name>_seed<S>``. Default: ``age<B>`` (or
        ``body<B>_act<A>``) plus ``_alpha<a>`` / ``_lr<l>`` / ``_<preset>`` where those
        differ from the defaults.
    body_age, actuation_age : float
        Months (size and mass; strength).
    alpha : float
        Effort-penalty weight (paper default 0.02).
    lr : float
        PPO learning rate (default: the preset's, 3e-4).
    preset : str
        PPO preset (:data:`infantroll.train.PPO_PRESETS`).
    seeds : tuple of int
        Training seeds.
    switches : tuple of (str, value)
        Task settings (``env.*`` other than the ages and alpha) that this condition sets
        to a value other than the spec's ``[env]`` (or the task default), sorted by key.
        Each adds a suffix to the default name: the switches of :data:`SWITCH_KEYS`
        ``_prone``, ``_motor50ms``, ``_sensor50ms``, ``_touch``, ``_incline10lateral``;
        any other ``_<field><value>``.
    growth : tuple of (str, value)
        Growth during training (:class:`infantroll.train.GrowthConfig` fields), sorted;
        empty for none. Adds ``_grow<from>-<to>`` to the default name; ``body_age`` /
        ``actuation_age`` are then the final (evaluation) ages.
    ppo : tuple of (str, value)
        PPO settings of this condition (``ppo.*`` other than the learning rate), applied
        after the spec's ``[ppo]`` table; for the exploration settings
        (:data:`EXPLORATION_KEYS`) the default name gets the method's label (``_pink``,
        ``_infant``, ``_gsde``, ...), for any other ``_<field><value>``.
    """

    name: str
    body_age: float
    actuation_age: float
    alpha: float
    lr: float
    preset: str
    seeds: tuple[int, ...]
    switches: tuple[tuple[str, Any], ...] = ()
    growth: tuple[tuple[str, Any], ...] = ()
    ppo: tuple[tuple[str, Any], ...] = ()

    @property
    def matched(self) -> bool:
        """Trained with body and actuation of the same age."""
        return self.body_age == self.actuation_age

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready dict."""
        out = {"name": self.name, "body_age": self.body_age,
               "actuation_age": self.actuation_age, "alpha": self.alpha, "lr": self.lr,
               "preset": self.preset, "seeds": list(self.seeds)}
        # Keys with a short alias are written short, as spec files had them; the rest
        # as [conditions.env] / [conditions.ppo] tables (the same dotted paths).
        out.update({k: v for k, v in self.switches if k in SWITCH_KEYS})
        out.update({k: v for k, v in self.ppo if k in EXPLORATION_KEYS})
        for section, settings, short in (("env", self.switches, SWITCH_KEYS),
                                         ("ppo", self.ppo, EXPLORATION_KEYS)):
            rest = {k: v for k, v in settings if k not in short}
            if rest:
                out[section] = rest
        if self.growth:
            out["growth"] = dict(self.growth)
        return out

    def describe_switches(self) -> str:
        """The switches in words for reports ("" for the paper's task)."""
        return describe_switches(dict(self.switches), dict(self.growth))


_CONDITION_KEYS = [*_CONDITION_OWN_KEYS, *CONDITION_ALIASES,
                   *(p for p in setting_paths() if p.partition(".")[0] in ("env", "ppo",
                                                                         "growth"))]


def describe_switches(switches: dict[str, Any], growth: dict[str, Any]) -> str:
    """Human-readable list of switches, e.g. "prone start, motor delay 50 ms"."""
    parts = []
    if "start" in switches:
        parts.append(f"{switches['start']} start")
    for key, label in (("motor_delay_ms", "motor delay"), ("sensor_delay_ms", "sensor delay")):
        if key in switches:
            parts.append(f"{label} {switches[key]:g} ms")
    if "touch" in switches:
        parts.append(f"touch {switches['touch']}")
    if "incline_deg" in switches or "incline_axis" in switches:
        deg = switches.get("incline_deg", 0.0)
        parts.append(f"incline {deg:g} deg {switches.get('incline_axis', 'lateral')}")
    if growth:
        text = f"growth body {growth['body_from']:g}->{growth['body_to']:g} mo"
        if (growth["actuation_from"], growth["actuation_to"]) != (growth["body_from"],
                                                                   growth["body_to"]):
            text += f", actuation {growth['actuation_from']:g}->{growth['actuation_to']:g} mo"
        parts.append(text)
    parts += [f"{k} {_value_text(v)}" for k, v in switches.items() if k not in SWITCH_KEYS]
    return ", ".join(parts)


def _value_text(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, list | tuple):
        return "-".join(_value_text(v) for v in value)
    return str(value)


@dataclass(frozen=True)
class EvaluationPlan:
    """How every trained model is evaluated (deterministic policy, seeds 1000, 1001, ...).

    Each field's ``doc`` says what it means (``infantroll config --reference``).
    """

    episodes: int = setting(40, ge=1, doc="Episodes per model and embodiment for success "
                                          "rates and durations (paper: 40).")
    embodiments: EmbodimentPlan = setting(
        "matched", doc="matched: only the trained embodiment; grid: every (body, actuation) "
                       "pair of grid_ages (paper Fig. 3) for the main conditions (sweep "
                       "conditions are always evaluated matched).")
    grid_ages: tuple[float, ...] = setting(GRID_AGES, doc="Ages of the grid (paper: 1, 3, 6, "
                                                          "9 months).")
    pattern_episodes: int = setting(
        0, ge=0, doc="Episodes of the trained embodiment for pattern statistics (paper: "
                     "100); 0 means episodes. Evaluation seeds are fixed, so the first "
                     "episodes of these are the success episodes.")
    single_model_episodes: int = setting(0, ge=0, doc="Episodes of one model for Fig. 6 "
                                                      "(paper: 1000); 0 skips it.")
    single_model: str = setting("", doc='Condition of that model; "" picks the first main '
                                        "condition trained at 9 months (else the oldest).")
    single_model_seed: int | None = setting(None, ge=0, doc="Seed of that model; none picks "
                                                            "the condition's first seed.")
    actions: ActionPlan = setting(
        "deterministic", doc="How the pattern (and single-model) episodes choose actions. "
                             "sampled (as the authors' pattern collector did) adds a "
                             "sampled-action evaluation of the trained embodiment, "
                             "eval/<embodiment>_sampled/, from which patterns are taken; "
                             "both evaluates the pattern episodes deterministic and "
                             "sampled, patterns in the tables from the sampled ones (the "
                             "deterministic ones stay in the episodes table, column "
                             "actions); success rates and durations always come from the "
                             "deterministic policy (the paper's).")
    sensitivity: bool = setting(
        False, doc="Also re-analyse each main run's pattern episodes under every analysis "
                   "variant (infantroll.analysis.sensitivity) into analysis/sensitivity.csv, "
                   "which the report's sensitivity section shows. Off by default: it "
                   "re-analyses each run about ten times.")
    pattern_ages: tuple[float, ...] = setting(
        (), doc="Body ages of the main conditions that get pattern_episodes (and sampled "
                "ones); the others get episodes only. Empty: every condition.")

    def __post_init__(self) -> None:
        check_fields(self, "evaluation.")
        if not self.grid_ages:
            raise ValueError("evaluation.grid_ages=[] is not allowed; expected a non-empty "
                             "list of ages")
        object.__setattr__(self, "grid_ages", tuple(
            _age(a, f"evaluation.grid_ages[{i}]") for i, a in enumerate(self.grid_ages)))
        object.__setattr__(self, "pattern_ages", tuple(
            _age(a, f"evaluation.pattern_ages[{i}]") for i, a in enumerate(self.pattern_ages)))

    @property
    def analysed_episodes(self) -> int:
        """Episodes of the trained embodiment that enter pattern statistics."""
        return max(self.pattern_episodes, self.episodes)

    @property
    def pattern_actions(self) -> str:
        """How the episodes of the tables' pattern set chose their actions."""
        return "deterministic" if self.actions == "deterministic" else "sampled"

    def has_patterns(self, body_age: float) -> bool:
        """True if main conditions of this body age get pattern episodes."""
        return not self.pattern_ages or body_age in self.pattern_ages

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready dict (unset ``single_model_seed`` and ``sensitivity`` omitted).

        Omitted while unset, so the specs of earlier experiment folders still match.
        """
        out: dict[str, Any] = {"episodes": self.episodes, "embodiments": self.embodiments,
                               "grid_ages": list(self.grid_ages),
                               "pattern_episodes": self.pattern_episodes,
                               "single_model_episodes": self.single_model_episodes,
                               "single_model": self.single_model,
                               "actions": self.actions}
        if self.single_model_seed is not None:
            out["single_model_seed"] = self.single_model_seed
        if self.sensitivity:
            out["sensitivity"] = True
        if self.pattern_ages:  # left out while empty: older specs stay the same
            out["pattern_ages"] = list(self.pattern_ages)
        return out


_EVALUATION_KEYS = [f.name for f in fields(EvaluationPlan)]


@dataclass(frozen=True)
class Sweep:
    """Hyperparameter sweep at one age (paper Fig. 7 and Appendix).

    Each ``alpha`` value is trained at the default learning rate and each ``lr`` value
    at the default alpha. Values that a main condition already covers are not trained
    twice; the defaults (the paper's selected values) are always part of the sweep.
    """

    body_age: float = RollConfig.body_age
    actuation_age: float = RollConfig.body_age
    alpha: tuple[float, ...] = ()
    lr: tuple[float, ...] = ()
    seeds: tuple[int, ...] = (0,)
    preset: str = TrainConfig.preset

    def to_dict(self) -> dict[str, Any]:
        """Plain TOML-ready dict."""
        return {"body_age": self.body_age, "actuation_age": self.actuation_age,
                "alpha": list(self.alpha), "lr": list(self.lr), "seeds": list(self.seeds),
                "preset": self.preset}


_SWEEP_KEYS = [f.name for f in fields(Sweep)]


@dataclass(frozen=True)
class ExperimentSpec:
    """A whole study: conditions x seeds, budget, evaluation plan, optional sweep.

    Build one with :func:`load_spec` or :func:`spec_from_dict` (which validate and
    resolve defaults); ``conditions`` are the main conditions, :meth:`all_conditions`
    adds the sweep's.
    """

    name: str
    conditions: tuple[Condition, ...]
    seeds: tuple[int, ...] = (0,)
    timesteps: int = TrainConfig.total_timesteps
    checkpoint_every: int = TrainConfig.checkpoint_every
    preset: str = TrainConfig.preset
    retries: int = 2
    max_runs: int = MAX_RUNS
    env: tuple[tuple[str, Any], ...] = ()
    ppo: tuple[tuple[str, Any], ...] = ()
    evaluation: EvaluationPlan = field(default_factory=EvaluationPlan)
    sweep: Sweep | None = None

    # -- derived ---------------------------------------------------------------------
    def sweep_conditions(self) -> tuple[Condition, ...]:
        """Conditions the sweep adds (none that duplicate a main condition)."""
        if self.sweep is None:
            return ()
        s = self.sweep
        lr0 = ppo_preset(s.preset).learning_rate
        points = [(a, lr0) for a in (DEFAULT_ALPHA, *s.alpha)]
        points += [(DEFAULT_ALPHA, lr) for lr in s.lr]
        taken = {_setting(c) for c in self.conditions}
        out: list[Condition] = []
        for alpha, lr in points:
            setting = (s.body_age, s.actuation_age, alpha, lr, s.preset, (), (), ())
            if setting in taken:
                continue
            taken.add(setting)
            out.append(Condition(_default_name(s.body_age, s.actuation_age, alpha, lr,
                                               s.preset, self.preset),
                                 s.body_age, s.actuation_age, alpha, lr, s.preset, s.seeds))
        return tuple(out)

    def all_conditions(self) -> tuple[Condition, ...]:
        """Main conditions, then the sweep's."""
        return self.conditions + self.sweep_conditions()

    def role(self, condition: str) -> str:
        """``"main"`` or ``"sweep"`` for a condition name."""
        if any(c.name == condition for c in self.conditions):
            return "main"
        if any(c.name == condition for c in self.sweep_conditions()):
            return "sweep"
        raise ValueError(f"no condition {condition!r}; known: "
                         f"{[c.name for c in self.all_conditions()]}")

    def condition(self, name: str) -> Condition:
        """The condition called ``name``."""
        for c in self.all_conditions():
            if c.name == name:
                return c
        raise ValueError(f"no condition {name!r}; known: "
                         f"{[c.name for c in self.all_conditions()]}")

    def single_model_run(self) -> tuple[str, int] | None:
        """(condition, seed) of the Fig. 6 model, or None if it is not planned."""
        plan = self.evaluation
        if plan.single_model_episodes <= 0:
            return None
        cond = self.condition(plan.single_model)
        seed = cond.seeds[0] if plan.single_model_seed is None else plan.single_model_seed
        return cond.name, seed

    def train_config(self, condition: Condition, seed: int) -> TrainConfig:
        """The training configuration of one run."""
        env = dict(self.env)
        env.update(dict(condition.switches))
        growth = GrowthConfig(**dict(condition.growth)) if condition.growth else None
        config = make_config(condition.body_age, condition.actuation_age,
                             preset=condition.preset, seed=seed, steps=self.timesteps,
                             checkpoint_every=self.checkpoint_every, alpha=condition.alpha,
                             growth=growth, **env)
        overrides = {f"ppo.{k}": v for k, v in (*self.ppo, *condition.ppo)}
        overrides["ppo.learning_rate"] = condition.lr
        return config.with_overrides(overrides)

    def switches(self, condition: Condition) -> str:
        """Every switch in effect for ``condition`` (its own and ``[env]``'s), in words.

        "" for the paper's task (supine start, no delays, touch, incline or growth).
        """
        config = self.train_config(condition, condition.seeds[0])
        default = RollConfig()
        on = {k: getattr(config.env, k) for k in SWITCH_KEYS
              if getattr(config.env, k) != getattr(default, k)}
        on.update({k: v for k, v in condition.switches if k not in SWITCH_KEYS})
        return describe_switches(on, config.growth.to_dict() if config.growth.enabled else {})

    @property
    def n_runs(self) -> int:
        """Number of training runs (jobs)."""
        return sum(len(c.seeds) for c in self.all_conditions())

    # -- serialisation ---------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        """Every setting, defaults resolved; :func:`spec_from_dict` reads it back."""
        out: dict[str, Any] = {
            "name": self.name, "seeds": list(self.seeds), "timesteps": self.timesteps,
            "checkpoint_every": self.checkpoint_every, "preset": self.preset,
            "retries": self.retries, "env": dict(self.env), "ppo": dict(self.ppo),
            "conditions": [c.to_dict() for c in self.conditions],
            "evaluation": self.evaluation.to_dict(),
        }
        if self.sweep is not None:
            out["sweep"] = self.sweep.to_dict()
        if self.max_runs != MAX_RUNS:  # left out while default: saved specs stay the same
            out["max_runs"] = self.max_runs
        return out

    def to_toml(self) -> str:
        """The resolved spec as TOML text."""
        return tomli_w.dumps(self.to_dict())


def _setting(c: Condition) -> tuple[Any, ...]:
    return (c.body_age, c.actuation_age, c.alpha, c.lr, c.preset, c.switches, c.growth,
            c.ppo)


def _ppo_settings(values: dict[str, Any], where: str) -> tuple[tuple[str, Any], ...]:
    """A condition's own PPO settings as given (each checked; the whole run later)."""
    for key, value in values.items():
        check_value(PPOConfig, key, value, f"{where}.ppo.{key}")
    try:  # exploration settings that exclude each other (gSDE and coloured noise)
        PPOConfig(**{k: v for k, v in values.items() if k in EXPLORATION_KEYS})
    except ValueError as err:
        raise ValueError(f"{where}.{err}") from None
    return tuple(sorted(values.items()))


def _exploration_suffix(settings: tuple[tuple[str, Any], ...]) -> str:
    exploration = {k: v for k, v in settings if k in EXPLORATION_KEYS}
    if not exploration:
        return ""
    label = PPOConfig(**exploration).exploration
    return "" if label == "white" else "_" + label.replace("+", "_")


def _settings_suffix(*settings: tuple[tuple[str, Any], ...]) -> str:
    """``_<field><value>`` for every setting without a suffix of its own."""
    return "".join(f"_{k}{_value_text(v)}" for group in settings for k, v in group
                   if k not in SWITCH_KEYS and k not in EXPLORATION_KEYS)


def _default_name(body: float, act: float, alpha: float, lr: float, preset: str,
                  spec_preset: str, switches: tuple[tuple[str, Any], ...] = (),
                  growth: tuple[tuple[str, Any], ...] = ()) -> str:
    name = f"age{body:g}" if body == act else f"body{body:g}_act{act:g}"
    if alpha != DEFAULT_ALPHA:
        name += f"_alpha{alpha:g}"
    if lr != ppo_preset(preset).learning_rate:
        name += f"_lr{lr:g}"
    if preset != spec_preset:
        name += f"_{preset}"
    return name + _switch_suffix(dict(switches), dict(growth))


def _switch_suffix(switches: dict[str, Any], growth: dict[str, Any]) -> str:
    """Name suffix of every switch, so that conditions differing only there differ."""
    out = ""
    if "start" in switches:
        out += f"_{switches['start']}"
    if "motor_delay_ms" in switches:
        out += f"_motor{switches['motor_delay_ms']:g}ms"
    if "sensor_delay_ms" in switches:
        out += f"_sensor{switches['sensor_delay_ms']:g}ms"
    if "touch" in switches:
        out += f"_touch{'' if switches['touch'] == 'segments' else '-' + switches['touch']}"
    if "incline_deg" in switches or "incline_axis" in switches:
        out += f"_incline{switches.get('incline_deg', 0.0):g}"
        out += switches.get("incline_axis", "")
    if growth:
        out += f"_grow{growth['body_from']:g}-{growth['body_to']:g}"
        if (growth["actuation_from"], growth["actuation_to"]) != (growth["body_from"],
                                                                   growth["body_to"]):
            out += f"_act{growth['actuation_from']:g}-{growth['actuation_to']:g}"
    return out


# -- parsing ---------------------------------------------------------------------------
_TOP_KEYS = ["name", "seeds", "timesteps", "checkpoint_every", "preset", "retries",
             "max_runs", "env", "ppo", "conditions", "evaluation", "sweep"]


def _condition_paths(values: dict[str, Any], where: str) -> dict[str, Any]:
    """A condition's keys as dotted paths: aliases translated, ``env = {...}`` flattened."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in ("env", "ppo", "growth"):
            items = [(f"{key}.{k}", v) for k, v in _table(value, f"{where}.{key}").items()]
        else:
            items = [(CONDITION_ALIASES.get(key, key), value)]
        for path, item in items:
            if path in out:
                raise ValueError(f"{where} gives {path} twice (as {key!r} and under another "
                                 "name)")
            out[path] = item
    reject_unknown(out, _CONDITION_KEYS, f"in {where}")
    return out


def _section(paths: dict[str, Any], section: str, owned: tuple[str, ...] = ()) -> dict[str, Any]:
    """The settings under ``section.`` (without the prefix), less the ``owned`` ones."""
    prefix = f"{section}."
    return {k.removeprefix(prefix): v for k, v in paths.items()
            if k.startswith(prefix) and k.removeprefix(prefix) not in owned}


def _switches(values: dict[str, Any], env: dict[str, Any],
              where: str) -> tuple[tuple[str, Any], ...]:
    """The condition's task settings that differ from the spec's ``[env]`` / task defaults."""
    base = RollConfig(**env)
    try:
        checked = replace(base, **values)
    except ValueError as err:
        raise ValueError(f"{where}.{err}") from None
    return tuple(sorted((k, getattr(checked, k)) for k in values
                        if getattr(checked, k) != getattr(base, k)))


def _growth(values: dict[str, Any], where: str, body: float | None,
            act: float | None) -> tuple[tuple[str, Any], ...]:
    try:
        growth = GrowthConfig(**values)
    except ValueError as err:
        raise ValueError(f"{where}.{err}") from None
    if not growth.enabled:
        raise ValueError(f"{where}.growth sets no ages; give body_from and body_to "
                         "(and/or actuation_from and actuation_to)")
    env = RollConfig(body_age=body if body is not None else (growth.body_to
                                                              or RollConfig.body_age),
                     actuation_age=act)
    return tuple(sorted(growth.resolved(env).to_dict().items()))


def _condition(values: Any, i: int, seeds: tuple[int, ...], preset: str,
               env: dict[str, Any] | None = None, limit: int = MAX_RUNS) -> Condition:
    where = f"conditions[{i}]"
    paths = _condition_paths(_table(values, where), where)
    body_raw, act_raw = paths.get("env.body_age"), paths.get("env.actuation_age")
    growth: tuple[tuple[str, Any], ...] = ()
    growth_values = _section(paths, "growth")
    if growth_values:
        growth = _growth(growth_values, where,
                         None if body_raw is None else _age(body_raw, f"{where}.env.body_age"),
                         None if act_raw is None else _age(act_raw, f"{where}.env.actuation_age"))
        body_raw, act_raw = dict(growth)["body_to"], dict(growth)["actuation_to"]
    if body_raw is None:
        raise ValueError(f"{where} needs body_age (months)")
    body = _age(body_raw, f"{where}.env.body_age")
    act = _age(body if act_raw is None else act_raw, f"{where}.env.actuation_age")
    switches = _switches(_section(paths, "env", tuple(_CONDITION_ENV_KEYS)), env or {}, where)
    cond_preset = _preset(paths.get("preset", preset), f"{where}.preset")
    alpha = check_value(RollConfig, "alpha", paths.get("env.alpha", DEFAULT_ALPHA),
                        f"{where}.env.alpha")
    lr = check_value(PPOConfig, "learning_rate",
                     paths.get("ppo.learning_rate", ppo_preset(cond_preset).learning_rate),
                     f"{where}.ppo.learning_rate")
    cond_seeds = (_seeds(paths["seeds"], f"{where}.seeds", limit) if "seeds" in paths
                  else seeds)
    ppo = _ppo_settings(_section(paths, "ppo", ("learning_rate",)), where)
    name = paths.get("name") or (_default_name(body, act, alpha, lr, cond_preset, preset,
                                               switches, growth)
                                 + _exploration_suffix(ppo) + _settings_suffix(switches, ppo))
    return Condition(_check_name(_str(name, f"{where}.name"), f"{where}.name"), body, act,
                     alpha, lr, cond_preset, cond_seeds, switches, growth, ppo)


def _evaluation(values: Any) -> EvaluationPlan:
    values = _table(values, "evaluation")
    reject_unknown(values, _EVALUATION_KEYS, "in [evaluation]")
    return EvaluationPlan(**values)


def _sweep(values: Any, seeds: tuple[int, ...], preset: str, limit: int = MAX_RUNS) -> Sweep:
    values = _table(values, "sweep")
    reject_unknown(values, _SWEEP_KEYS, "in [sweep]")
    body = _age(values.get("body_age", Sweep.body_age), "sweep.body_age")
    sweep_preset = _preset(values.get("preset", preset), "sweep.preset")
    return Sweep(
        body_age=body,
        actuation_age=_age(values.get("actuation_age", body), "sweep.actuation_age"),
        alpha=_floats(values.get("alpha", []), "sweep.alpha"),
        lr=_floats(values.get("lr", []), "sweep.lr", positive=True),
        seeds=_seeds(values["seeds"], "sweep.seeds", limit) if "seeds" in values else seeds,
        preset=sweep_preset,
    )


def _settings(values: Any, where: str, allowed: list[str],
              owned: frozenset[str]) -> tuple[tuple[str, Any], ...]:
    values = _table(values, where)
    reject_unknown(values, [k for k in allowed if k not in owned], f"in [{where}]")
    return tuple(sorted(values.items()))


def _resolve_single_model(spec: ExperimentSpec) -> ExperimentSpec:
    plan = spec.evaluation
    if plan.single_model_episodes <= 0:
        return spec
    names = [c.name for c in spec.all_conditions()]
    name = plan.single_model or _pick_single_model(spec.conditions)
    if name not in names:
        raise ValueError(f"evaluation.single_model={name!r} is not a condition; known: {names}")
    seeds = spec.condition(name).seeds
    seed = seeds[0] if plan.single_model_seed is None else plan.single_model_seed
    if seed not in seeds:
        raise ValueError(f"evaluation.single_model_seed={seed} is not a seed of {name!r} "
                         f"({list(seeds)})")
    return replace(spec, evaluation=replace(plan, single_model=name, single_model_seed=seed))


def _pick_single_model(conditions: tuple[Condition, ...]) -> str:
    # The paper picks "an individual training instance from a 9-month-old embodiment".
    for c in conditions:
        if c.matched and c.body_age == _SINGLE_MODEL_AGE:
            return c.name
    return max(conditions, key=lambda c: c.body_age).name


def spec_from_dict(values: dict[str, Any]) -> ExperimentSpec:
    """Validate a spec given as a dict (parsed TOML) and resolve every default.

    Raises
    ------
    ValueError
        On an unknown key (naming it and the allowed ones), a wrong type, an invalid
        value, duplicate condition names, or settings a training run rejects.
    """
    values = _table(values, "spec")
    reject_unknown(values, _TOP_KEYS, "in the spec")
    for key in ("name", "conditions"):
        if key not in values:
            raise ValueError(f"the spec needs `{key}`")
    preset = _preset(values.get("preset", ExperimentSpec.preset), "preset")
    limit = _int(values.get("max_runs", MAX_RUNS), "max_runs", minimum=1)
    seeds = _seeds(values.get("seeds", [0]), "seeds", limit)
    timesteps = _int(values.get("timesteps", ExperimentSpec.timesteps), "timesteps", minimum=1)
    raw_conditions = values["conditions"]
    if not isinstance(raw_conditions, list) or not raw_conditions:
        raise ValueError("conditions must be a non-empty array of tables ([[conditions]])")
    env = _settings(values.get("env", {}), "env", [f.name for f in fields(RollConfig)],
                    _CONDITION_ENV_KEYS)
    spec = ExperimentSpec(
        name=_check_name(_str(values["name"], "name"), "name"),
        conditions=tuple(_condition(c, i, seeds, preset, dict(env), limit)
                         for i, c in enumerate(raw_conditions)),
        seeds=seeds,
        timesteps=timesteps,
        checkpoint_every=_int(values.get("checkpoint_every",
                                         min(ExperimentSpec.checkpoint_every, timesteps)),
                              "checkpoint_every", minimum=1),
        preset=preset,
        retries=_int(values.get("retries", 2), "retries"),
        max_runs=limit,
        env=env,
        ppo=_settings(values.get("ppo", {}), "ppo", [f.name for f in fields(PPOConfig)],
                      frozenset({"learning_rate"})),
        evaluation=_evaluation(values.get("evaluation", {})),
        sweep=_sweep(values["sweep"], seeds, preset, limit) if "sweep" in values else None,
    )
    if spec.n_runs > limit:
        raise ValueError(_too_many("the spec", spec.n_runs, limit))
    _check_unique(spec)
    spec = _resolve_single_model(spec)
    for c in spec.all_conditions():  # every run must be trainable as configured
        spec.train_config(c, c.seeds[0])
    return spec


def _check_unique(spec: ExperimentSpec) -> None:
    names = [c.name for c in spec.all_conditions()]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ValueError(f"condition names must be unique; repeated: {dupes} (set `name` "
                         "in [[conditions]])")
    settings = [_setting(c) for c in spec.conditions]
    if len(set(settings)) != len(settings):
        raise ValueError("two [[conditions]] have the same ages, alpha, lr, preset, switches, "
                         "growth and exploration settings")


def read_spec_file(path: Path) -> ExperimentSpec:
    """The spec in the TOML file ``path``; a malformed file is a ValueError naming it."""
    try:
        values = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid TOML: {err}") from None
    return spec_from_dict(values)


def save_spec(path: Path, spec: ExperimentSpec) -> None:
    """Write the resolved spec as TOML (atomically)."""
    from infantroll.atomic import atomic_write_text

    atomic_write_text(path, spec.to_toml())
