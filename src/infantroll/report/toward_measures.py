"""What the ``toward_infants`` study measures per condition, and each change against its baseline.

Every measure is one of the reproduction document's (:mod:`infantroll.report.measures`,
:mod:`infantroll.report.readings`), taken of one condition at a time: a
:func:`condition_view` presents a condition's runs as the only main condition of the
paper's task, so that those functions measure it alone. Each measure becomes a
statistic of a set of models (:class:`GroupData`), from which come its value, its
95 % interval over models (Wilson for the share of successful models, else a
percentile bootstrap of whole models) and the change against the baseline with a
bootstrap interval that resamples models within each group
(:func:`~infantroll.report.intervals.bootstrap_difference`). A measure with an infant
value is judged by the change in the distance to that value
(:func:`~infantroll.report.verdicts.verdict_of_change`); one without by the direction
of the change.

Durations and the share of successful models come from the deterministic evaluation
episodes at the trained embodiment (the paper's); patterns, velocities, the leading
contralateral leg and laterality from the pattern episodes of one action mode (the
tables' pattern set: sampled, as the authors' pattern collector, where the study
evaluates both).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np
import pandas as pd

from infantroll.analysis.divergence import jensen_shannon
from infantroll.analysis.reference import (
    age_group,
    real_infant_distribution,
    real_infant_durations,
    reference_sets,
)
from infantroll.report.intervals import (
    N_RESAMPLES,
    bootstrap_difference,
    bootstrap_models,
    pooled_statistic,
    wilson,
)
from infantroll.report.measures import (
    action_modes,
    duration_rolls,
    laterality,
    main_runs,
    model_counts,
    pattern_rolls,
    unique_patterns,
)
from infantroll.report.readings import CONVENTION_COLUMNS, af_counts
from infantroll.report.verdicts import verdict_of_change

Tables = Mapping[str, pd.DataFrame]
#: The real-infant study whose A-F share is the infants' value (both age groups).
AF_REFERENCE_STUDY = "K16"
#: The verdict where the baseline differs from the condition beyond its switch (settings
#: or package versions).
NOT_COMPARED = "not compared (the baseline differs beyond the switch)"


def infant_time_to_side_lying() -> tuple[float, float]:
    """S24's supine-to-lateral duration, mean and SD over infants (s)."""
    d = real_infant_durations()
    row = d[(d["study"] == "S24") & (d["quantity"] == "supine_to_lateral")].iloc[0]
    return float(row["mean_s"]), float(row["sd_s"])


@dataclass(frozen=True)
class Measure:
    """One quantity measured per condition.

    ``target`` is the infants' value (None where none is stored), ``source`` where it
    comes from; ``learning`` marks the costs to learning.
    """

    key: str
    label: str
    unit: str
    target: float | None = None
    source: str = ""
    learning: bool = False


@dataclass(frozen=True)
class GroupData:
    """One group's models for one measure: a statistic of model indices."""

    n_models: int
    statistic: Callable[[np.ndarray], float]
    #: Models with data for the measure (e.g. models that rolled).
    n_with_data: int
    #: ``(k, n)`` for a share of models (Wilson interval), else None (bootstrap).
    counts: tuple[int, int] | None = None
    n_resamples: int = N_RESAMPLES

    def value(self) -> float:
        """The statistic of every model."""
        return float(self.statistic(np.arange(self.n_models))) if self.n_models else np.nan

    def interval(self) -> tuple[float, float]:
        """95 % interval over models; NaN where fewer than two models have data."""
        return self._interval

    @cached_property
    def _interval(self) -> tuple[float, float]:
        # Computed once: the document shows a group's interval in several tables.
        if self.counts is not None:
            return wilson(*self.counts)
        if self.n_with_data < 2:
            return (np.nan, np.nan)
        return bootstrap_models(self.n_models, self.statistic, n_resamples=self.n_resamples)


# -- one condition as the paper's main condition ---------------------------------------
def condition_view(tables: Tables, condition: str) -> dict[str, pd.DataFrame]:
    """``tables`` with only ``condition``'s runs, as a main condition of the paper's task.

    Its switch is blanked (``role`` main, ``switches`` ""), which is what
    :func:`~infantroll.report.measures.main_runs` and the real-infant grouping select;
    every other table is passed on unchanged.
    """
    def pick(frame: pd.DataFrame) -> pd.DataFrame:
        return frame[frame["condition"] == condition].assign(role="main", switches="")

    runs = pick(tables["runs"])
    episodes = tables["episodes"]
    return {**tables, "runs": runs, "conditions": pick(tables["conditions"]),
            "episodes": episodes[episodes["run"].isin(runs["run"])]}


def _per_model(frame: pd.DataFrame, models: Sequence[str], column: str) -> list[np.ndarray]:
    """Per model (in ``models`` order), its rows' non-missing ``column`` values."""
    return [frame.loc[frame["run"] == m, column].dropna().to_numpy(dtype=float)
            for m in models]


def _pooled(values: Sequence[np.ndarray], reduce: Callable[[np.ndarray], float]) -> GroupData:
    """The ``reduce`` of the chosen models' pooled values (NaN where none has any)."""
    return GroupData(len(values), pooled_statistic(values, reduce),
                     sum(1 for v in values if len(v)))


def _ratio(counts: np.ndarray) -> GroupData:
    """Pooled share: sum of the chosen models' ``counts[:, 0]`` over their ``counts[:, 1]``."""
    def statistic(idx: np.ndarray) -> float:
        k, n = counts[idx].sum(axis=0) if len(idx) else (0.0, 0.0)
        return float(k / n) if n else np.nan
    return GroupData(len(counts), statistic, int((counts[:, 1] > 0).sum()))


def _scalars(values: pd.Series, models: Sequence[str]) -> list[np.ndarray]:
    return [np.array([values[m]], dtype=float) if m in values.index and pd.notna(values[m])
            else np.array([]) for m in models]


# -- the measures ----------------------------------------------------------------------
def learning_data(view: Tables, budget: int) -> list[tuple[Measure, GroupData]]:
    """Share of successful models (Wilson) and the median timesteps to 70 % training success.

    A model that never reached 70 % counts as the budget, so the median is a lower
    bound where fewer than half the models reached it.
    """
    runs = main_runs(view)
    ok = runs["successful_model"].fillna(False).astype(bool).to_numpy()
    share = _pooled([np.array([float(v)]) for v in ok], np.mean)
    share = GroupData(share.n_models, share.statistic, share.n_with_data,
                      (int(ok.sum()), len(ok)))
    reached = runs["first_70_timestep"] if "first_70_timestep" in runs else pd.Series(
        np.nan, index=runs.index)
    steps = reached.fillna(budget).to_numpy(dtype=float)
    return [(Measure("success", "successful models (>= 75 % of the evaluation episodes)",
                     "share", learning=True), share),
            (Measure("time70", "timesteps to 70 % training success (median over models; "
                     "never = the budget)", "steps", learning=True),
             _pooled([np.array([s]) for s in steps], np.median))]


def duration_data(view: Tables) -> list[tuple[Measure, GroupData]]:
    """Median time to side-lying (against S24) and to a full roll, pooled over models."""
    models = list(main_runs(view)["run"])
    rolls = duration_rolls(view)
    mean, sd = infant_time_to_side_lying()
    return [(Measure("t_side_lying", "median time to side-lying", "s", mean,
                     f"S24 mean {mean:g} s (SD {sd:g} s, 24 infants)"),
             _pooled(_per_model(rolls, models, "t_side_lying"), np.median)),
            (Measure("t_success", "median time to a full roll", "s", None,
                     "no infant group value stored (K16: one example roll only)"),
             _pooled(_per_model(rolls, models, "t_success"), np.median))]


def velocity_data(view: Tables, actions: str) -> list[tuple[Measure, GroupData]]:
    """Mean normalised TR, CA and CL velocities of the pattern rolls, pooled over models."""
    models = list(main_runs(view)["run"])
    rolls = pattern_rolls(view, actions)
    return [(Measure(f"v_{limb}", f"normalised {limb} velocity (mean)", "1/s", None,
                     "no infant value stored"),
             _pooled(_per_model(rolls, models, f"v_{limb}"), np.mean))
            for limb in ("TR", "CA", "CL")]


def af_target(age: float) -> float | None:
    """The infants' share of rolls in A-F: :data:`AF_REFERENCE_STUDY`'s age-matched group."""
    group = age_group(age)
    if group is None:
        return None
    dist = real_infant_distribution(AF_REFERENCE_STUDY, group, "movement")
    return float(dist.sum() / 100.0)


def pattern_data(view: Tables, actions: str, age: float) -> list[tuple[Measure, GroupData]]:
    """The pattern measures of one group's pattern rolls.

    A-F shares (both conventions), JSDs against every age-matched study, unique
    patterns, the leading contralateral leg and laterality.
    """
    models = list(main_runs(view)["run"])
    rolls = pattern_rolls(view, actions)
    rolls = rolls[rolls["run"].isin(models)]
    group = age_group(age)
    target = af_target(age)
    out = []
    for convention, words in (("paper", "the paper's wording"), ("code", "the authors' code")):
        # Episodes analysed before both conventions were recorded lack the column.
        found, counts = (af_counts(rolls, convention)
                         if CONVENTION_COLUMNS[convention] in rolls else ([], np.zeros((0, 2))))
        per = dict(zip(found, counts, strict=True))
        out.append((Measure(f"af_{convention}", f"share of rolls in A-F ({words})", "share",
                            target, f"{AF_REFERENCE_STUDY} {group}: sum of its A-F "
                            "percentages" if target is not None else ""),
                    _ratio(np.array([per.get(m, (0.0, 0.0)) for m in models],
                                    dtype=float).reshape(-1, 2))))
    for study, infants, kind in reference_sets():
        if infants != group:
            continue
        ref = real_infant_distribution(study, infants, kind).to_numpy()
        counts = model_counts(rolls, models, kind) if models else np.zeros((0, len(ref)))
        out.append((Measure(f"jsd_{kind}_{study}", f"{kind} JSD vs {study} {infants}",
                            "nats", 0.0, "identical distributions"),
                    _jsd(counts, ref)))
    for kind in ("movement", "support"):
        u = unique_patterns(view, kind, actions)
        named = u.named if u is not None else pd.Series(dtype=float)
        out.append((Measure(f"unique_{kind}", f"unique {kind} patterns per model"
                            + (" (A-F only)" if kind == "movement" else ""), "patterns",
                            None, "no per-infant counts stored"),
                    _pooled(_scalars(named, models), np.mean)))
    leads = (rolls["timing_CL"] == "leading") if "timing_CL" in rolls else pd.Series(
        False, index=rolls.index)
    cl = np.array([[leads[rolls["run"] == m].sum(),
                    (rolls["run"] == m).sum()] for m in models], dtype=float).reshape(-1, 2)
    out.append((Measure("cl_leading", "share of rolls whose contralateral leg leads "
                        "(paper's wording)", "share", None, "no infant value stored"),
                 _ratio(cl)))
    lat = laterality(view, actions)
    index = lat.index.abs() if lat is not None else pd.Series(dtype=float)
    out.append((Measure("laterality", "mean |laterality index| over models", "", None,
                        "no infant value stored"), _pooled(_scalars(index, models), np.mean)))
    return out


def _jsd(counts: np.ndarray, ref: np.ndarray) -> GroupData:
    def statistic(idx: np.ndarray) -> float:
        pooled = counts[idx].sum(axis=0) if len(idx) else np.zeros_like(ref)
        return jensen_shannon(pooled, ref, np.e) if pooled.sum() else np.nan
    return GroupData(len(counts), statistic, int((counts.sum(axis=1) > 0).sum()))


def pattern_mode(tables: Tables) -> str:
    """The action mode of the pattern measures: sampled where the tables hold it."""
    modes = action_modes(tables)
    return "sampled" if "sampled" in modes else modes[0]


def all_data(view: Tables, age: float, budget: int, actions: str, *,
             n_resamples: int = N_RESAMPLES) -> list[tuple[Measure, GroupData]]:
    """Every measure of one group, in the document's order."""
    found = [*learning_data(view, budget), *duration_data(view),
             *velocity_data(view, actions), *pattern_data(view, actions, age)]
    return [(m, replace(d, n_resamples=n_resamples)) for m, d in found]


# -- the change against the baseline ---------------------------------------------------
@dataclass(frozen=True)
class Change:
    """One measure of one condition against its baseline."""

    condition: str
    age: float
    measure: Measure
    value: float
    low: float
    high: float
    base_value: float
    base_low: float
    base_high: float
    n_models: int
    n_base: int
    change: float  #: condition minus baseline
    change_low: float
    change_high: float
    #: Change in the distance to the infants' value (NaN without one).
    distance: float
    distance_low: float
    distance_high: float
    verdict: str


def _distance(target: float | None) -> Callable[[float], float]:
    return (lambda v: v) if target is None else (lambda v: abs(v - target))


def change_of(condition: str, age: float, measure: Measure, cond: GroupData,
              base: GroupData, *, comparable: bool = True,
              n_resamples: int = N_RESAMPLES) -> Change:
    """``cond`` against ``base`` on one measure, with intervals and the verdict.

    Without an infant value the verdict is the change's direction (``lower``,
    ``higher``); with one, toward or away from the infants by the change in the
    distance to it. ``comparable`` False (the baseline's settings differ beyond the
    switch) withholds the verdict.
    """
    dist = _distance(measure.target)

    def diff(f: Callable[[float], float]) -> Callable[[np.ndarray, np.ndarray], float]:
        return lambda ic, ib: f(cond.statistic(ic)) - f(base.statistic(ib))

    both = cond.n_with_data >= 2 and base.n_with_data >= 2
    nan2 = (np.nan, np.nan)
    low, high = (bootstrap_difference(cond.n_models, base.n_models, diff(lambda v: v),
                                      n_resamples=n_resamples) if both else nan2)
    value, base_value = cond.value(), base.value()
    if measure.target is None:
        d, d_low, d_high = np.nan, np.nan, np.nan
        labels = ("lower", "higher")
        decide = (low, high)
    else:
        d = dist(value) - dist(base_value)
        d_low, d_high = (bootstrap_difference(cond.n_models, base.n_models, diff(dist),
                                              n_resamples=n_resamples) if both else nan2)
        labels = ("toward the infants", "away from the infants")
        decide = (d_low, d_high)
    verdict = (verdict_of_change(*decide, cond.n_models, labels=labels) if comparable
               else NOT_COMPARED)
    return Change(condition, age, measure, value, *cond.interval(), base_value,
                  *base.interval(), cond.n_models, base.n_models, value - base_value, low,
                  high, d, d_low, d_high, verdict)
