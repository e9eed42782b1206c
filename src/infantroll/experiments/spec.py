"""Experiment specs: which runs to train and how to evaluate them, typed on load.

A spec is a TOML file (or a built-in preset, :mod:`infantroll.experiments.presets`)::

    name = "tiny"
    seeds = [0, 1]              # or a count: seeds = 18 means 0..17
    total_timesteps = 2048
    # optional: checkpoint_every, preset ("paper" | "fast"), retries, max_runs
    [[conditions]]
    body_age = 3                # actuation_age defaults to body_age
    [[conditions]]
    body_age = 9
    ppo.n_epochs = 5            # any run setting, by the dotted path of --set
    [evaluation]
    episodes = 2
    # optional: embodiments ("matched" | "grid"), grid_ages, pattern_episodes,
    # single_model_episodes, single_model, single_model_seed, single_model_rule
    # ("lowest_successful_seed" | "none": which model Fig. 6's verdict describes),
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

import tomllib
from collections.abc import Mapping
from dataclasses import fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

from infantroll.env.config import RollConfig, with_task_defaults
from infantroll.experiments.naming import (
    CONDITION_ALIASES,
    DEFAULT_ALPHA,
    EXPLORATION_KEYS,
    SWITCH_KEYS,
    default_name,
    describe_switches,
    exploration_suffix,
    settings_suffix,
)
from infantroll.experiments.readers import (
    check_name,
    read_age,
    read_floats,
    read_int,
    read_preset,
    read_seeds,
    read_str,
    read_table,
    too_many,
)
from infantroll.experiments.schema import (
    ACTION_PLANS,
    EMBODIMENT_PLANS,
    GRID_AGES,
    MAX_RUNS,
    ActionPlan,
    Condition,
    EmbodimentPlan,
    EvaluationPlan,
    ExperimentSpec,
    Sweep,
    condition_setting,
)
from infantroll.train.config import GrowthConfig, PPOConfig, ppo_preset, setting_paths
from infantroll.typed import check_value, reject_unknown

# The spec's types and constants live in schema.py and naming.py; they are importable
# from here as well, where a spec is read.
__all__ = [
    "ACTION_PLANS",
    "CONDITION_ALIASES",
    "DEFAULT_ALPHA",
    "EMBODIMENT_PLANS",
    "EXPLORATION_KEYS",
    "GRID_AGES",
    "MAX_RUNS",
    "SWITCH_KEYS",
    "ActionPlan",
    "Condition",
    "EmbodimentPlan",
    "EvaluationPlan",
    "ExperimentSpec",
    "Sweep",
    "describe_switches",
    "read_spec_file",
    "save_spec",
    "spec_from_dict",
]


# -- parsing ---------------------------------------------------------------------------
#: Task settings that a condition owns; they may not be set for all runs in ``[env]``.
_CONDITION_ENV_KEYS = frozenset({"body_age", "actuation_age", "alpha"})
#: The paper's Fig. 6 model is "an individual training instance from a 9-month-old
#: embodiment".
_SINGLE_MODEL_AGE = 9.0
#: Condition keys that are the spec's own, not run settings.
_CONDITION_OWN_KEYS = ("name", "seeds", "preset")
_CONDITION_KEYS = [*_CONDITION_OWN_KEYS, *CONDITION_ALIASES,
                   *(p for p in setting_paths() if p.partition(".")[0] in ("env", "ppo",
                                                                         "growth"))]
_EVALUATION_KEYS = [f.name for f in fields(EvaluationPlan)]
_SWEEP_KEYS = [f.name for f in fields(Sweep)]
_TOP_KEYS = ["name", "seeds", "total_timesteps", "timesteps", "checkpoint_every", "preset",
             "retries", "max_runs", "env", "ppo", "conditions", "evaluation", "sweep"]


#: Older names of top-level spec keys, still read (listed in docs/configuration.md).
TOP_ALIASES: Mapping[str, str] = MappingProxyType({"timesteps": "total_timesteps"})


def _budget(values: dict[str, Any]) -> Any:
    """The spec's ``total_timesteps`` (or its older name ``timesteps``), or the default."""
    given = [k for k in ("total_timesteps", *TOP_ALIASES) if k in values]
    if len(given) > 1:
        raise ValueError("the spec gives total_timesteps twice (as total_timesteps and as "
                         "its older name timesteps); keep one")
    return values[given[0]] if given else ExperimentSpec.total_timesteps


def _condition_paths(values: dict[str, Any], where: str) -> dict[str, Any]:
    """A condition's keys as dotted paths: aliases translated, ``env = {...}`` flattened."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        if key in ("env", "ppo", "growth"):
            items = [(f"{key}.{k}", v) for k, v in read_table(value, f"{where}.{key}").items()]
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
    base = RollConfig(**with_task_defaults(env))
    try:
        # a condition's task brings its start, hold and length (not switches of their own)
        checked = replace(base, **with_task_defaults(values, base.task))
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


def _ppo_settings(values: dict[str, Any], where: str) -> tuple[tuple[str, Any], ...]:
    """A condition's own PPO settings as given (each checked; the whole run later)."""
    for key, value in values.items():
        check_value(PPOConfig, key, value, f"{where}.ppo.{key}")
    try:  # exploration settings that exclude each other (gSDE and coloured noise)
        PPOConfig(**{k: v for k, v in values.items() if k in EXPLORATION_KEYS})
    except ValueError as err:
        raise ValueError(f"{where}.{err}") from None
    return tuple(sorted(values.items()))


def _condition(values: Any, i: int, seeds: tuple[int, ...], preset: str,
               env: dict[str, Any] | None = None, limit: int = MAX_RUNS) -> Condition:
    where = f"conditions[{i}]"
    paths = _condition_paths(read_table(values, where), where)
    body_raw, act_raw = paths.get("env.body_age"), paths.get("env.actuation_age")
    growth: tuple[tuple[str, Any], ...] = ()
    growth_values = _section(paths, "growth")
    if growth_values:
        body_given = None if body_raw is None else read_age(body_raw, f"{where}.env.body_age")
        act_given = (None if act_raw is None
                     else read_age(act_raw, f"{where}.env.actuation_age"))
        growth = _growth(growth_values, where, body_given, act_given)
        body_raw, act_raw = dict(growth)["body_to"], dict(growth)["actuation_to"]
    if body_raw is None:
        raise ValueError(f"{where} needs body_age (months)")
    body = read_age(body_raw, f"{where}.env.body_age")
    act = read_age(body if act_raw is None else act_raw, f"{where}.env.actuation_age")
    switches = _switches(_section(paths, "env", tuple(_CONDITION_ENV_KEYS)), env or {}, where)
    cond_preset = read_preset(paths.get("preset", preset), f"{where}.preset")
    alpha = check_value(RollConfig, "alpha", paths.get("env.alpha", DEFAULT_ALPHA),
                        f"{where}.env.alpha")
    lr = check_value(PPOConfig, "learning_rate",
                     paths.get("ppo.learning_rate", ppo_preset(cond_preset).learning_rate),
                     f"{where}.ppo.learning_rate")
    cond_seeds = (read_seeds(paths["seeds"], f"{where}.seeds", limit) if "seeds" in paths
                  else seeds)
    ppo = _ppo_settings(_section(paths, "ppo", ("learning_rate",)), where)
    name = paths.get("name") or (default_name(body, act, alpha, lr, cond_preset, preset,
                                              switches, growth)
                                 + exploration_suffix(ppo) + settings_suffix(switches, ppo))
    return Condition(check_name(read_str(name, f"{where}.name"), f"{where}.name"), body, act,
                     alpha, lr, cond_preset, cond_seeds, switches, growth, ppo)


def _evaluation(values: Any) -> EvaluationPlan:
    values = read_table(values, "evaluation")
    reject_unknown(values, _EVALUATION_KEYS, "in [evaluation]")
    return EvaluationPlan(**values)


def _sweep(values: Any, seeds: tuple[int, ...], preset: str, limit: int = MAX_RUNS) -> Sweep:
    values = read_table(values, "sweep")
    reject_unknown(values, _SWEEP_KEYS, "in [sweep]")
    body = read_age(values.get("body_age", Sweep.body_age), "sweep.body_age")
    sweep_preset = read_preset(values.get("preset", preset), "sweep.preset")
    return Sweep(
        body_age=body,
        actuation_age=read_age(values.get("actuation_age", body), "sweep.actuation_age"),
        alpha=read_floats(values.get("alpha", []), "sweep.alpha"),
        lr=read_floats(values.get("lr", []), "sweep.lr", positive=True),
        seeds=read_seeds(values["seeds"], "sweep.seeds", limit) if "seeds" in values else seeds,
        preset=sweep_preset,
    )


def _settings(values: Any, where: str, allowed: list[str],
              owned: frozenset[str]) -> tuple[tuple[str, Any], ...]:
    values = read_table(values, where)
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
    values = read_table(values, "spec")
    reject_unknown(values, _TOP_KEYS, "in the spec")
    for key in ("name", "conditions"):
        if key not in values:
            raise ValueError(f"the spec needs `{key}`")
    preset = read_preset(values.get("preset", ExperimentSpec.preset), "preset")
    limit = read_int(values.get("max_runs", MAX_RUNS), "max_runs", minimum=1)
    seeds = read_seeds(values.get("seeds", [0]), "seeds", limit)
    timesteps = read_int(_budget(values), "total_timesteps", minimum=1)
    raw_conditions = values["conditions"]
    if not isinstance(raw_conditions, list) or not raw_conditions:
        raise ValueError("conditions must be a non-empty array of tables ([[conditions]])")
    env = _settings(values.get("env", {}), "env", [f.name for f in fields(RollConfig)],
                    _CONDITION_ENV_KEYS)
    spec = ExperimentSpec(
        name=check_name(read_str(values["name"], "name"), "name"),
        conditions=tuple(_condition(c, i, seeds, preset, dict(env), limit)
                         for i, c in enumerate(raw_conditions)),
        seeds=seeds,
        total_timesteps=timesteps,
        checkpoint_every=read_int(values.get("checkpoint_every",
                                         min(ExperimentSpec.checkpoint_every, timesteps)),
                              "checkpoint_every", minimum=1),
        preset=preset,
        retries=read_int(values.get("retries", 2), "retries"),
        max_runs=limit,
        env=env,
        ppo=_settings(values.get("ppo", {}), "ppo", [f.name for f in fields(PPOConfig)],
                      frozenset({"learning_rate"})),
        evaluation=_evaluation(values.get("evaluation", {})),
        sweep=_sweep(values["sweep"], seeds, preset, limit) if "sweep" in values else None,
    )
    if spec.n_runs > limit:
        raise ValueError(too_many("the spec", spec.n_runs, limit))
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
    settings = [condition_setting(c) for c in spec.conditions]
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

