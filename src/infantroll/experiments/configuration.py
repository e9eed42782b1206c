"""The configuration reference, generated from the settings' own fields.

``docs/configuration.md`` is the output of :func:`configuration_reference` (written by
``python -m infantroll config --reference``); a test fails when the committed file and
the code disagree, so the reference cannot drift.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from collections.abc import Mapping
from typing import Any

from infantroll.experiments.backends import BACKENDS
from infantroll.experiments.presets import PRESETS
from infantroll.experiments.spec import CONDITION_ALIASES, EvaluationPlan, ExperimentSpec, Sweep
from infantroll.train.config import PPO_PRESETS, PPOConfig, settings
from infantroll.typed import SettingRow, field_types, setting_rows

__all__ = ["configuration_reference"]

_SECTIONS = (("env", "Task (`env.*`, RollConfig)"), ("ppo", "PPO (`ppo.*`, PPOConfig)"),
             ("", "Run (TrainConfig)"), ("growth", "Growth during training (`growth.*`, "
                                                   "GrowthConfig)"))


def type_name(hint: Any) -> str:
    """A short name of a field's type: ``float``, ``int or none``, ``list of int``."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin is typing.Literal:
        return "str"
    if origin in (types.UnionType, typing.Union):
        return " or ".join("none" if a is type(None) else type_name(a) for a in args)
    if origin is tuple:
        return f"list of {type_name(args[0])}"
    return getattr(hint, "__name__", str(hint))


#: Spec fields that are TOML tables, not values.
_TABLES = ("conditions", "env", "ppo", "evaluation", "sweep")


def _cell(value: Any) -> str:
    if value == "":
        return '""'
    if isinstance(value, bool):
        text = str(value).lower()
    elif value is None:
        text = "none"
    elif isinstance(value, tuple):
        text = str(list(value))
    else:
        text = str(value)
    return text.replace("|", "\\|")


def _rows_table(rows: list[SettingRow]) -> list[str]:
    out = ["| setting | type | default | allowed | meaning |", "|---|---|---|---|---|"]
    out += [f"| `{r.path}` | {type_name(r.hint)} | {_cell(r.default)} | {_cell(r.allowed)} "
            f"| {_cell(r.doc)} |" for r in rows]
    return out


def _spec_table(cls: type, prefix: str) -> list[str]:
    out = ["| key | type | default |", "|---|---|---|"]
    for f in dataclasses.fields(cls):
        if f.name in _TABLES or f.default is dataclasses.MISSING:
            continue  # tables are described in the text; conditions are required
        default = f.default
        out.append(f"| `{prefix}{f.name}` | {type_name(field_types(cls)[f.name])} | "
                   f"{_cell(default)} |")
    return out


def _ppo_presets() -> list[str]:
    base = PPOConfig()
    out = []
    for name, ppo in PPO_PRESETS.items():
        changed = {f.name: getattr(ppo, f.name) for f in dataclasses.fields(ppo)
                   if getattr(ppo, f.name) != getattr(base, f.name)}
        text = ", ".join(f"`ppo.{k}` = {_cell(v)}" for k, v in changed.items())
        out.append(f"- `{name}`: {text or 'the defaults above'}")
    return out


def configuration_reference(flags: Mapping[str, str] | None = None,
                            aliases: Mapping[str, tuple[str, ...]] | None = None) -> str:
    """Every setting of a run and an experiment spec, as Markdown.

    ``flags`` (flag -> dotted setting) are the command line's shorthand flags, ``aliases``
    (flag -> older spellings) the other names each still answers to.
    """
    rows = settings()
    lines = ["# Configuration reference", "",
             "Generated from the code by `python -m infantroll config --reference > "
             "docs/configuration.md`; do not edit by hand (tests/experiments/"
             "test_configuration.py fails when this file is out of date).", "",
             "Every run is described by one `config.toml` (a TrainConfig) saved in its "
             "folder. A setting is named by its dotted path: `infantroll train --set "
             "PATH=VALUE` (the value is read as TOML), `TrainConfig.with_overrides`, and "
             "the `[[conditions]]` of an experiment spec all take the same paths. Values "
             "are checked by their type, bounds and allowed values on every path in; an "
             "unknown path is an error that lists the known ones.", ""]
    for section, title in _SECTIONS:
        chosen = [r for r in rows if r.path.rpartition(".")[0] == section]
        lines += [f"## {title}", "", *_rows_table(chosen), ""]
    if flags:
        lines += ["## Shorthand flags of `infantroll train`", "",
                  "| flag | setting | also accepted |", "|---|---|---|",
                  *(f"| `--{flag}` | `{path}` | "
                    f"{', '.join(f'`--{a}`' for a in (aliases or {}).get(flag, ()))} |"
                    for flag, path in flags.items()), ""]
    lines += ["## PPO presets (`preset`)", "",
              "Setting `preset` re-bases every `ppo.*` setting on the preset; `ppo.*` "
              "settings given with it apply on top.", "", *_ppo_presets(), ""]
    lines += ["## Experiment specs", "",
              "Top level of a spec file (`name` and `[[conditions]]` are required; "
              "`[env]` and `[ppo]` set task and PPO settings for every run):", "",
              *_spec_table(ExperimentSpec, ""), "",
              "`checkpoint_every` is at most `total_timesteps` (the run setting of the "
              "same name; spec files may still call it `timesteps`); `[sweep]`'s "
              "`actuation_age` "
              "defaults to its `body_age`, its `seeds` and `preset` to the spec's.", "",
              "A `[[conditions]]` entry takes `name`, `seeds`, `preset` and any `env.*`, "
              "`ppo.*` or `growth.*` path above (in TOML, `env.alpha = 0.04` or a table "
              "`env = {alpha = 0.04}`). The short keys of earlier spec files stand for "
              "these paths:", "", "| key | setting |", "|---|---|",
              *(f"| `{k}` | `{v}` |" for k, v in CONDITION_ALIASES.items()), "",
              "`[evaluation]`:", "", *_rows_table(setting_rows(EvaluationPlan, "evaluation.")),
              "",
              "`[sweep]`:", "", *_spec_table(Sweep, "sweep."), "",
              f"Built-in specs (`infantroll experiment run NAME`): "
              f"{', '.join(f'`{p}`' for p in PRESETS)}. Backends (`--backend`): "
              f"{', '.join(f'`{b}`' for b in BACKENDS)}.", ""]
    return "\n".join(lines)
