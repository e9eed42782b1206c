"""The types of an experiment spec: conditions, evaluation plan, sweep, the whole study.

They hold resolved values only; :func:`infantroll.experiments.spec.spec_from_dict` and
:func:`~infantroll.experiments.spec.read_spec_file` build them from a spec file,
validating every key, and :meth:`ExperimentSpec.to_dict` writes them back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, get_args

import tomli_w

from infantroll.env.config import RollConfig, with_task_defaults
from infantroll.experiments.naming import (
    DEFAULT_ALPHA,
    EXPLORATION_KEYS,
    SWITCH_KEYS,
    default_name,
    describe_switches,
)
from infantroll.experiments.readers import read_age
from infantroll.train.config import GrowthConfig, TrainConfig, make_config, ppo_preset
from infantroll.typed import check_fields, setting

#: Ages of the cross-embodiment grid (paper Fig. 3).
GRID_AGES: tuple[float, ...] = (1.0, 3.0, 6.0, 9.0)
EmbodimentPlan = Literal["matched", "grid"]
EMBODIMENT_PLANS: tuple[str, ...] = get_args(EmbodimentPlan)
#: How pattern episodes choose actions (success rates always use the policy's mean).
ActionPlan = Literal["deterministic", "sampled", "both"]
ACTION_PLANS: tuple[str, ...] = get_args(ActionPlan)
#: How the report picks the model its Fig. 6 rows describe besides the fixed seed
#: (:func:`infantroll.experiments.tables.rule_model_run`); "none": the fixed seed only.
SINGLE_MODEL_RULES: tuple[str, ...] = ("lowest_successful_seed", "none")
#: Training runs a spec may plan unless its ``max_runs`` allows more: 40 times the
#: built-in ``paper`` preset's 234 (90 main runs and the sweep), far beyond any study on
#: one machine, and still small enough to expand and print at once.
MAX_RUNS: int = 10_000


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
        ``_head_lift`` (a task), ``_prone``, ``_motor50ms``, ``_sensor50ms``, ``_touch``,
        ``_incline10lateral``; any other ``_<field><value>``.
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
    single_model_rule: str = setting(
        "lowest_successful_seed", choices=SINGLE_MODEL_RULES,
        doc="Which model of single_model's condition Fig. 6's verdict describes, chosen by "
            "success only, never by its patterns: lowest_successful_seed: the lowest seed "
            "whose model is successful at the trained embodiment (the successful_model of "
            "the tables), from its pattern episodes (that model has no single_model_episodes "
            "of its own); the fixed seed (single_model_seed) stays as a second row. none: "
            "the fixed seed only. A report setting: it changes no run.")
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
            read_age(a, f"evaluation.grid_ages[{i}]") for i, a in enumerate(self.grid_ages)))
        object.__setattr__(self, "pattern_ages", tuple(
            read_age(a, f"evaluation.pattern_ages[{i}]") for i, a in enumerate(self.pattern_ages)))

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
                               "single_model_rule": self.single_model_rule,
                               "actions": self.actions}
        if self.single_model_seed is not None:
            out["single_model_seed"] = self.single_model_seed
        if self.sensitivity:
            out["sensitivity"] = True
        if self.pattern_ages:  # left out while empty: older specs stay the same
            out["pattern_ages"] = list(self.pattern_ages)
        return out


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


@dataclass(frozen=True)
class ExperimentSpec:
    """A whole study: conditions x seeds, budget, evaluation plan, optional sweep.

    Build one with :func:`~infantroll.experiments.presets.load_spec` or
    :func:`~infantroll.experiments.spec.spec_from_dict` (which validate and resolve
    defaults); ``conditions`` are the main conditions, :meth:`all_conditions`
    adds the sweep's.
    """

    name: str
    conditions: tuple[Condition, ...]
    seeds: tuple[int, ...] = (0,)
    total_timesteps: int = TrainConfig.total_timesteps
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
        taken = {condition_setting(c) for c in self.conditions}
        out: list[Condition] = []
        for alpha, lr in points:
            setting = (s.body_age, s.actuation_age, alpha, lr, s.preset, (), (), ())
            if setting in taken:
                continue
            taken.add(setting)
            out.append(Condition(default_name(s.body_age, s.actuation_age, alpha, lr,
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
        env = with_task_defaults(dict(self.env))
        env.update(with_task_defaults(dict(condition.switches), env.get("task", "roll")))
        growth = GrowthConfig(**dict(condition.growth)) if condition.growth else None
        config = make_config(condition.body_age, condition.actuation_age,
                             preset=condition.preset, seed=seed, steps=self.total_timesteps,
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
            "name": self.name, "seeds": list(self.seeds), "total_timesteps": self.total_timesteps,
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


def condition_setting(c: Condition) -> tuple[Any, ...]:
    """A condition's settings without its name and seeds; no two main conditions share them."""
    return (c.body_age, c.actuation_age, c.alpha, c.lr, c.preset, c.switches, c.growth,
            c.ppo)
