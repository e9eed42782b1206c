"""Which baseline each ``toward_infants`` condition is compared with, and the comparisons.

A condition's baseline is the study's own condition of its age without any switch and
with the same settings (:func:`own_baseline`: the same code and package versions),
else the condition of that age in another results folder
(:data:`~infantroll.experiments.presets.TOWARD_INFANTS_BASELINE`), whose settings and
package versions must equal the study's apart from the switch for any verdict
(:func:`settings_differences`, :func:`version_differences`). :func:`compare` gives each
condition its measures, its baseline's and the changes with their verdicts
(:mod:`infantroll.report.toward_measures`); :mod:`infantroll.report.toward_infants`
writes them up.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import pandas as pd

from infantroll.experiments.naming import value_text
from infantroll.experiments.presets import TOWARD_INFANTS_BASELINE, Baseline
from infantroll.experiments.reuse import flat_settings
from infantroll.experiments.spec import Condition, ExperimentSpec
from infantroll.experiments.versions import version_pairs
from infantroll.report.intervals import N_RESAMPLES
from infantroll.report.toward_measures import (
    Change,
    GroupData,
    Measure,
    all_data,
    change_of,
    condition_view,
    pattern_mode,
)

Tables = Mapping[str, pd.DataFrame]


def bare(condition: Condition) -> Condition:
    """``condition`` without its switch: no task switches, growth or PPO settings of its own."""
    return replace(condition, switches=(), growth=(), ppo=())


def is_bare(condition: Condition) -> bool:
    """True for a condition without any switch (a baseline, not a condition compared)."""
    return condition == bare(condition)


def own_baseline(spec: ExperimentSpec, condition: Condition) -> Condition | None:
    """The study's own baseline for ``condition``, or None if it has none.

    The first condition of ``spec`` without any switch, at the same body age, whose
    settings equal ``condition``'s apart from its switch. Trained in the same study, it
    shares the code and package versions, which a baseline from another results folder
    may not.
    """
    for b in spec.conditions:
        if (b.name != condition.name and is_bare(b) and b.body_age == condition.body_age
                and not settings_differences(spec, condition, spec, b)):
            return b
    return None


def settings_differences(spec: ExperimentSpec, condition: Condition,
                         base_spec: ExperimentSpec, base: Condition) -> list[str]:
    """The settings in which ``base`` differs from ``condition`` less its switch.

    Compares the training configurations the two specs give (seed aside; the seeds are
    the groups' own) and the evaluation of the trained embodiment.
    """
    ours = flat_settings(spec.train_config(bare(condition), 0).to_dict())
    theirs = flat_settings(base_spec.train_config(base, 0).to_dict())
    out = [f"{k} {value_text(ours.get(k))} here, {value_text(theirs.get(k))} in the baseline"
           for k in sorted(set(ours) | set(theirs))
           if k != "seed" and ours.get(k) != theirs.get(k)]
    a, b = spec.evaluation, base_spec.evaluation
    for name in ("episodes", "analysed_episodes", "actions"):
        if getattr(a, name) != getattr(b, name):
            out.append(f"evaluation {name} {getattr(a, name)} here, {getattr(b, name)} in "
                       "the baseline")
    return out


@dataclass(frozen=True)
class Group:
    """A condition (or a baseline) and its measures."""

    name: str
    age: float
    description: str
    data: tuple[tuple[Measure, GroupData], ...]

    @property
    def n_models(self) -> int:
        """Models done."""
        return self.data[0][1].n_models if self.data else 0

    def get(self, key: str) -> tuple[Measure, GroupData] | None:
        """The measure ``key`` and its data, if measured."""
        return next(((m, d) for m, d in self.data if m.key == key), None)


@dataclass(frozen=True)
class Comparison:
    """One condition against its baseline."""

    condition: Group
    baseline: Group | None
    differences: tuple[str, ...]  #: settings in which the baseline differs ("" if none)
    changes: tuple[Change, ...]
    #: The baseline is one of the study's own conditions (else another results folder's).
    baseline_in_study: bool = False

    @property
    def comparable(self) -> bool:
        """A baseline exists and its settings equal the condition's apart from the switch."""
        return self.baseline is not None and not self.differences


def describe(spec: ExperimentSpec, condition: Condition) -> str:
    """The condition's switch in words (its task switches, growth or exploration)."""
    words = spec.switches(condition)
    own = ", ".join(f"{k} {value_text(v)}" for k, v in condition.ppo)
    return ", ".join(w for w in (words, own) if w) or "none"


def _group(name: str, age: float, description: str, tables: Tables, budget: int,
           actions: str, n_resamples: int) -> Group:
    view = condition_view(tables, name)
    return Group(name, age, description, tuple(all_data(view, age, budget, actions,
                                                        n_resamples=n_resamples)))


def version_differences(versions: Mapping[str, str], base: Mapping[str, str]) -> list[str]:
    """The package versions (``versions.json``) in which the two results folders differ."""
    return [f"{k} {ours} here, {theirs} in the baseline"
            for k, ours, theirs in version_pairs(versions, base)]


def compare(spec: ExperimentSpec, tables: Tables, base_spec: ExperimentSpec | None,
            base_tables: Tables | None, baseline: Baseline = TOWARD_INFANTS_BASELINE, *,
            n_resamples: int = N_RESAMPLES, versions: Sequence[str] = ()
            ) -> list[Comparison]:
    """Every condition with a switch against the baseline of its age.

    The baseline is the study's own (:func:`own_baseline`) where it has one, else
    ``baseline``'s condition of that age in ``base_spec`` / ``base_tables`` (another
    results folder). The study's conditions without a switch are baselines and are not
    compared themselves.

    ``versions``: the package versions in which the other folder differs from the
    study's (:func:`version_differences`); like a differing setting, they withhold the
    verdicts against it, since a change would mix the switch with the versions' (a
    results folder holds runs of one set of versions for the same reason).
    """
    actions = pattern_mode(tables)
    out = []
    bases: dict[tuple[bool, str], Group] = {}

    def base_group(name: str, age: float, source: Tables, budget: int, in_study: bool
                   ) -> Group:
        if (in_study, name) not in bases:
            bases[in_study, name] = _group(name, age, "baseline", source, budget, actions,
                                           n_resamples)
        return bases[in_study, name]

    for c in spec.conditions:
        if is_bare(c):
            continue
        group = _group(c.name, c.body_age, describe(spec, c), tables, spec.total_timesteps, actions,
                       n_resamples)
        own = own_baseline(spec, c)
        base_name = baseline.conditions.get(c.body_age)
        base, diffs = None, ["no baseline condition for this age"]
        if own is not None:
            base, diffs = base_group(own.name, c.body_age, tables, spec.total_timesteps,
                                     True), []
        elif base_spec is None or base_tables is None:
            diffs = ["the baseline folder is missing"]
        elif base_name is not None:
            known = [b.name for b in base_spec.conditions]
            if base_name not in known:
                diffs = [f"the baseline folder has no condition {base_name!r}"]
            else:
                diffs = settings_differences(spec, c, base_spec, base_spec.condition(base_name))
                diffs += [f"versions: {v}" for v in versions]
                base = base_group(base_name, c.body_age, base_tables,
                                  base_spec.total_timesteps, False)
        changes: tuple[Change, ...] = ()
        if base is not None:
            changes = tuple(change_of(c.name, c.body_age, m, d, dict(
                (bm.key, bd) for bm, bd in base.data)[m.key], comparable=not diffs,
                n_resamples=n_resamples) for m, d in group.data
                if base.get(m.key) is not None)
        out.append(Comparison(group, base, tuple(diffs), changes, own is not None))
    return out


def trainer_kind(jobs: pd.DataFrame, condition: str) -> str | None:
    """How a condition's finished models were trained: plain, cohort, mixed or None."""
    done = jobs[(jobs["condition"] == condition) & (jobs["status"] == "done")]
    kinds = {"cohort" if str(t).startswith("cohort") else "plain"
             for t in done["trainer"].fillna("plain")} if "trainer" in done else set()
    return kinds.pop() if len(kinds) == 1 else ("mixed" if kinds else None)
