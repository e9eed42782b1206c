"""What both tables of the reproduction document measure, each with its verdict.

A claim that the findings table (:mod:`infantroll.report.reproduction`) and the claims
table (:mod:`infantroll.report.claims`) both state is measured here once, with its
interval or test and the verdict of :mod:`infantroll.report.verdicts`; the two tables
only format it, so they cannot disagree.

Episodes are read per action mode (``deterministic``, ``sampled``): the pattern rolls of
a mode are the included episodes at the trained embodiment among the first
:func:`pattern_episodes` episodes of that mode (at 1 and 3 months, which have no pattern
episodes, the 40 deterministic evaluation episodes).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from infantroll.analysis.conditions import infant_groups, paper_task
from infantroll.analysis.patterns import MOVEMENT_PATTERNS
from infantroll.analysis.reference import paper_numbers
from infantroll.report.intervals import (
    Trend,
    age_trend,
    cochran_armitage,
    fisher_detectable_rise,
    fisher_p,
    trend_detectable_difference,
    wilson,
)
from infantroll.report.verdicts import (
    UNDECIDED,
    verdict_from_interval,
    verdict_from_test,
)

Tables = Mapping[str, pd.DataFrame]
#: The paper's Fig. 5 claim: fewer than this share of models show exactly one pattern.
PAPER_ONE_PATTERN = paper_numbers().one_pattern_below
ACTION_MODES: tuple[str, ...] = ("deterministic", "sampled")


def done_runs(tables: Tables) -> pd.DataFrame:
    """The runs that are done (``runs.csv`` also lists the planned ones not yet run)."""
    runs = tables["runs"]
    return runs[runs["status"] == "done"]


def main_runs(tables: Tables) -> pd.DataFrame:
    """Done runs of the main matched conditions of the paper's task, by age and seed."""
    runs = paper_task(done_runs(tables))
    runs = runs[runs["train_body_age"] == runs["train_actuation_age"]]
    return runs.sort_values(["train_body_age", "seed"])


def pattern_episodes(tables: Tables) -> int:
    """Pattern episodes per model (the largest episode index of the pattern set + 1)."""
    ep = tables["episodes"]
    sel = ep.loc[ep["pattern_set"].astype(bool), "episode"] if "pattern_set" in ep else []
    return int(max(sel)) + 1 if len(sel) else 0


def action_modes(tables: Tables) -> list[str]:
    """The action modes the episodes hold, deterministic first."""
    ep = tables["episodes"]
    found = set(ep["actions"].dropna()) if "actions" in ep else {"deterministic"}
    return [m for m in ACTION_MODES if m in found] + sorted(found - set(ACTION_MODES))


def mode_episodes(tables: Tables, actions: str) -> pd.DataFrame:
    """Episodes of main runs at the trained embodiment, of one action mode, in the pattern range."""
    ep = tables["episodes"]
    mode = ep["actions"] == actions if "actions" in ep else pd.Series(
        actions == "deterministic", index=ep.index)
    # Without pattern episodes (a study that runs none) every episode is in range.
    n = (pattern_episodes(tables) or int(ep["episode"].max()) + 1) if len(ep) else 0
    return ep[ep["matched"].astype(bool) & mode & (ep["episode"] < n)
              & ep["run"].isin(main_runs(tables)["run"])]


def pattern_rolls(tables: Tables, actions: str) -> pd.DataFrame:
    """Included rolls (classified, not excluded) of :func:`mode_episodes`."""
    ep = mode_episodes(tables, actions)
    return ep[ep["included"].astype(bool)]


# -- shares of successful models ---------------------------------------------------------
@dataclass(frozen=True)
class Contrast:
    """A test of the paper's "success rises with age" between ages or over all of them."""

    label: str
    p_value: float
    rising: bool
    detectable: str  #: the smallest difference the test finds with 80 % power
    verdict: str


def _successes(tables: Tables) -> pd.DataFrame:
    runs = main_runs(tables)
    return (runs.assign(ok=runs["successful_model"].fillna(False).astype(bool))
            .groupby("train_body_age")["ok"].agg(k="sum", n="size").reset_index())


def _points(d: float | None) -> str:
    return "no difference up to 100 points" if d is None else f"{100 * d:.0f} points"


def success_trend(tables: Tables) -> Contrast | None:
    """Cochran-Armitage trend of the share of successful models over age (ages as scores)."""
    s = _successes(tables)
    if len(s) < 2:
        return None
    ks, ns, ages = s["k"].astype(int).tolist(), s["n"].astype(int).tolist(), s[
        "train_body_age"].tolist()
    z, p = cochran_armitage(ks, ns, ages)
    detect = trend_detectable_difference(sum(ks) / sum(ns), ns, ages)
    return Contrast(f"trend over {', '.join(f'{a:g}' for a in ages)} mo (Cochran-Armitage, "
                    "ages as scores)", p, bool(z > 0),
                    f"oldest minus youngest {_points(detect)} (linear in age around the "
                    f"pooled {100 * sum(ks) / sum(ns):.0f} %)",
                    verdict_from_test(p, bool(z > 0)))


def success_pairs(tables: Tables) -> list[Contrast]:
    """Fisher's exact test between neighbouring ages, with the detectable rise."""
    s = _successes(tables).itertuples()
    out = []
    rows = list(s)
    for a, b in zip(rows, rows[1:], strict=False):
        p = fisher_p(int(a.k), int(a.n), int(b.k), int(b.n))
        share = a.k / a.n
        rising = bool(b.k / b.n > share)
        from_obs = fisher_detectable_rise(share, int(a.n), int(b.n))
        best = fisher_detectable_rise(0.0, int(a.n), int(b.n))
        out.append(Contrast(
            f"{a.train_body_age:g} vs {b.train_body_age:g} mo (Fisher exact)", p, rising,
            f"a rise from the younger age's {100 * share:.0f} %: {_points(from_obs)}; "
            f"from 0 %: {_points(best)}", verdict_from_test(p, rising)))
    return out


# -- unique patterns ---------------------------------------------------------------------
@dataclass(frozen=True)
class UniquePatterns:
    """Models of the infant-compared ages (6, 9 mo) by their number of unique patterns."""

    kind: str
    actions: str
    named: pd.Series  #: per model: unique patterns among A-F (movement) or support labels
    labels: pd.Series  #: per model: unique labels, ``other`` and ``undetermined`` counted
    n_named_rolls: int  #: rolls that show a named pattern (A-F for movement)
    k: int  #: models with exactly one named pattern
    n: int  #: models with included rolls
    low: float
    high: float
    verdict: str

    @property
    def none_named(self) -> int:
        """Models whose rolls are all ``other``/``undetermined`` (no named pattern)."""
        return int((self.named == 0).sum())


def _named(rolls: pd.DataFrame, kind: str) -> pd.Series:
    """Per roll: the label if it is a pattern (A-F for movement), else NaN."""
    if kind == "support":
        return rolls["support"]
    movement = rolls["movement"].where(rolls["movement"].isin(MOVEMENT_PATTERNS))
    if kind == "movement":
        return movement
    return (rolls["support"].astype(str) + "+" + movement.astype(str)).where(movement.notna())


def _labels(rolls: pd.DataFrame, kind: str) -> pd.Series:
    if kind == "support+movement":
        return rolls["support"].astype(str) + "+" + rolls["movement"].astype(str)
    return rolls[kind]


def unique_patterns(tables: Tables, kind: str, actions: str) -> UniquePatterns | None:
    """Fig. 5: how many models show exactly one unique pattern (``other`` is no pattern).

    ``kind`` is ``support``, ``movement`` or ``support+movement``. A roll whose movement
    is ``other`` or ``undetermined`` shows no A-F pattern, so it adds none; a model with
    only such rolls has zero patterns, not one. The verdict: Wilson interval of the
    share with exactly one, below :data:`PAPER_ONE_PATTERN`.
    """
    runs = main_runs(tables)
    groups = list(infant_groups(tables["conditions"]).values())
    models = runs.loc[runs["condition"].isin(groups), "run"]
    rolls = pattern_rolls(tables, actions)
    rolls = rolls[rolls["run"].isin(models)]
    if rolls.empty:
        return None
    named_rolls = _named(rolls, kind)
    named = rolls.assign(p=named_rolls).groupby("run")["p"].nunique()
    labels = rolls.assign(p=_labels(rolls, kind)).groupby("run")["p"].nunique()
    k, n = int((named == 1).sum()), int(len(named))
    low, high = wilson(k, n)
    return UniquePatterns(kind, actions, named, labels, int(named_rolls.notna().sum()), k,
                          n, low, high,
                          verdict_from_interval(low, high, below=PAPER_ONE_PATTERN))


# -- laterality --------------------------------------------------------------------------
@dataclass(frozen=True)
class Laterality:
    """Models with |LI| = 1 among those that rolled, in one action mode."""

    actions: str
    index: pd.Series  #: per model laterality index
    k: int
    n: int
    low: float
    high: float
    verdict: str


def laterality(tables: Tables, actions: str) -> Laterality | None:
    """Every model rolls to one side only (|LI| = 1): the share, and the paper's 100 %.

    The paper's value is every model, so the verdict is whether 100 % lies inside the
    Wilson interval of the share: one model rolling both ways puts it outside.
    """
    ep = mode_episodes(tables, actions)
    rolled = ep[ep["success"].astype(bool) & ep["direction"].isin(["left", "right"])]
    if rolled.empty:
        return None
    d = rolled.groupby("run")["direction"]
    left, right = d.agg(lambda s: int((s == "left").sum())), d.agg(
        lambda s: int((s == "right").sum()))
    index = (left - right) / (left + right)
    k, n = int(np.isclose(index.abs(), 1.0).sum()), int(len(index))
    low, high = wilson(k, n)
    # The upper Wilson bound of n/n is 1 to rounding; compare with a tolerance.
    verdict = verdict_from_interval(low, high + 1e-9, value=1.0)
    return Laterality(actions, index, k, n, low, high, verdict)


# -- age trends of per-model values ------------------------------------------------------
@dataclass(frozen=True)
class AgeTrend:
    """A per-model value's trend over the ages at which models roll, in one mode."""

    what: str
    actions: str
    trend: Trend | None
    per_age: pd.Series  #: mean over models of the per-model value, per age
    models_per_age: pd.Series
    verdict: str


def per_model(rolls: pd.DataFrame, column: str, reduce: str) -> pd.DataFrame:
    """``run``, ``age``, ``value``: ``reduce`` (``mean``/``median``) of each model's rolls."""
    rolls = rolls[rolls[column].notna()]
    out = rolls.groupby(["run", "train_body_age"])[column].agg(reduce).reset_index()
    return out.rename(columns={"train_body_age": "age", column: "value"})


def age_trend_of(tables: Tables, column: str, *, actions: str, reduce: str, rises: bool,
                 rolls: pd.DataFrame | None = None) -> AgeTrend:
    """Trend over every age at which models roll, models as the units.

    The verdict comes from the 95 % bootstrap interval of the slope (models resampled
    within age): above zero for the whole interval where the paper says the value
    rises (``rises``), below zero where it falls; undecided if the interval spans zero.
    """
    rolls = pattern_rolls(tables, actions) if rolls is None else rolls
    values = per_model(rolls, column, reduce)
    trend = age_trend(list(zip(values["age"], values["value"], strict=True)))
    per_age = values.groupby("age")["value"].mean()
    n = values.groupby("age")["value"].size()
    if trend is None:
        verdict = UNDECIDED
    else:
        verdict = verdict_from_interval(trend.low, trend.high,
                                        **({"above": 0.0} if rises else {"below": 0.0}))
    return AgeTrend(column, actions, trend, per_age, n, verdict)


def describe_trend(t: AgeTrend, unit: str, fmt: str = "{:.2f}") -> str:
    """``"1 mo 2.1 (1 model), ...; slope +0.30 unit/month (95 % ...); Spearman ..."``."""
    ages = "mean over models per age: " + ", ".join(
        f"{a:g} mo {fmt.format(v)} ({int(t.models_per_age[a])} model"
        f"{'s' if t.models_per_age[a] != 1 else ''})" for a, v in t.per_age.items())
    if t.trend is None:
        return f"{ages}; fewer than two ages with rolls"
    single = [f"{a:g}" for a, n in t.models_per_age.items() if n == 1]
    return (f"{ages}; slope {t.trend.slope:+.3g} {unit}/month (95 % {t.trend.low:+.3g} to "
            f"{t.trend.high:+.3g}; models resampled within age"
            + (f", {' and '.join(single)} mo from one model" if single else "")
            + f"); Spearman rho {t.trend.rho:+.2f}, p = {t.trend.p_value:.2g} "
            f"({t.trend.n_models} models)")


def duration_rolls(tables: Tables) -> pd.DataFrame:
    """Successful deterministic evaluation episodes at the trained embodiment (the 40)."""
    ep = tables["episodes"]
    return ep[ep["matched"].astype(bool) & ep["success_set"].astype(bool)
              & ep["success"].astype(bool) & ep["run"].isin(main_runs(tables)["run"])]


def duration_trend(tables: Tables) -> AgeTrend:
    """Fig. 2b: per-model median time to side-lying over every age at which models roll."""
    return age_trend_of(tables, "t_side_lying", actions="deterministic", reduce="median",
                        rises=False, rolls=duration_rolls(tables))


def velocity_trend(tables: Tables, actions: str) -> AgeTrend:
    """Fig. 2c: per-model mean TR velocity over every age with rolls of that mode."""
    return age_trend_of(tables, "v_TR", actions=actions, reduce="mean", rises=True)


def sweep_share(tables: Tables, parameter: str, value: float) -> tuple[int, int] | None:
    """``(successful, models)`` of one sweep value, or None if the sweep lacks it."""
    sweep = tables["sweep"]
    if sweep.empty:
        return None
    row = sweep[(sweep["parameter"] == parameter) & np.isclose(sweep["value"], value)
                & sweep["n_models"].fillna(0).gt(0)]
    if row.empty:
        return None
    return int(row["n_successful_models"].iloc[0]), int(row["n_models"].iloc[0])


def ages_label(ages: Sequence[float]) -> str:
    """``"1, 3, 6, 9 mo"``."""
    return ", ".join(f"{a:g}" for a in ages) + " mo"


# -- JSDs against real infants -----------------------------------------------------------
#: The paper's claim is in the authors' unit (natural log; docs/reference.md#jsd-units).
PAPER_JSD_LIMIT_NATS = paper_numbers().jsd_limit_nats


@dataclass(frozen=True)
class Jsd:
    """Pooled patterns of one age's models against one real-infant distribution (nats)."""

    age: float
    kind: str
    study: str
    group: str
    actions: str
    value: float
    low: float
    high: float  #: 95 % bootstrap interval over models
    n_models: int
    n_rolls: int
    verdict: str  #: below :data:`PAPER_JSD_LIMIT_NATS` for the whole interval?


def model_counts(rolls: pd.DataFrame, models: Sequence[str], kind: str) -> np.ndarray:
    """Per model (rows, in ``models`` order): its rolls' counts of each ``kind`` pattern.

    ``other``/``undetermined`` are dropped, as the JSDs drop them.
    """
    from infantroll.analysis.summaries import pattern_counts

    return np.array([pattern_counts(rolls.loc[rolls["run"] == m, kind], kind,
                                    drop_other=True).to_numpy() for m in models], dtype=float)


def jsd_pairs(tables: Tables, assignment: str = "corrected") -> list[Jsd]:
    """Every age-matched (model age, infant study) pair in every action mode."""
    from infantroll.analysis.divergence import jensen_shannon
    from infantroll.analysis.reference import real_infant_distribution, reference_sets
    from infantroll.report.intervals import bootstrap_models

    runs = main_runs(tables)
    out = []
    for infant_group, condition in infant_groups(tables["conditions"]).items():
        models = list(runs.loc[runs["condition"] == condition, "run"])
        if not models:
            continue
        age = float(runs.loc[runs["condition"] == condition, "train_body_age"].iloc[0])
        for actions in action_modes(tables):
            rolls = pattern_rolls(tables, actions)
            rolls = rolls[rolls["run"].isin(models)]
            if rolls.empty:
                continue
            for study, group, kind in reference_sets(assignment):
                if group != infant_group:
                    continue
                ref = real_infant_distribution(study, group, kind,
                                               assignment=assignment).to_numpy()
                counts = model_counts(rolls, models, kind)

                def jsd(idx: np.ndarray, c: np.ndarray = counts,
                        r: np.ndarray = ref) -> float:
                    pooled = c[idx].sum(axis=0)
                    return jensen_shannon(pooled, r, np.e) if pooled.sum() else np.nan

                low, high = bootstrap_models(len(models), jsd)
                out.append(Jsd(age, kind, study, group, actions, jsd(np.arange(len(models))),
                               low, high, len(models), int(counts.sum()),
                               verdict_from_interval(low, high, below=PAPER_JSD_LIMIT_NATS)))
    return out


# -- the cross-embodiment grid -----------------------------------------------------------
def grid_effects(grid: pd.DataFrame) -> pd.DataFrame:
    """Per model: actuation-age and body-age effects on episode success in its grid.

    The actuation effect is the mean over body ages of success at the oldest minus the
    youngest actuation age; the body effect likewise with the roles swapped. Models
    whose grid lacks a corner are left out.

    Returns
    -------
    pandas.DataFrame
        ``run``, ``actuation_effect``, ``body_effect``, ``difference`` (actuation minus
        body).
    """
    rows = []
    for run, sub in grid.groupby("run", sort=True):
        cells = sub.pivot_table(index="actuation_age", columns="body_age",
                                values="success_rate", aggfunc="mean")
        if cells.shape[0] < 2 or cells.shape[1] < 2 or cells.isna().to_numpy().any():
            continue
        act = float((cells.iloc[-1] - cells.iloc[0]).mean())
        body = float((cells.iloc[:, -1] - cells.iloc[:, 0]).mean())
        rows.append({"run": run, "actuation_effect": act, "body_effect": body,
                     "difference": act - body})
    return pd.DataFrame(rows, columns=["run", "actuation_effect", "body_effect",
                                       "difference"])


def main_grid_effects(tables: Tables) -> pd.DataFrame:
    """:func:`grid_effects` of the main runs."""
    grid = tables["grid"]
    return grid_effects(grid[grid["run"].isin(main_runs(tables)["run"])])
