"""The paper's claims next to this experiment's numbers, each with a verdict.

Paper numbers come from the paper's text (its figures are not available) and, where
marked, from the authors' code as recorded in docs/reference.md#authors-figure-data. Verdicts:
``consistent``, ``not reproduced``, ``undecided`` from an interval or a named test by the
rule of :mod:`infantroll.report.verdicts` (claims that the reproduction document's
findings table states too are measured once in :mod:`infantroll.report.measures`, so
both tables print one verdict); ``no data`` where the experiment does
not (yet) hold results; ``not tested in this grid`` where the conditions a claim is
about (e.g. actuation age 1 month) are not among the experiment's conditions, so
nothing else stands in for them; ``no contrast`` where a claim about a difference
compares conditions that all sit at the same value (e.g. no model rolls anywhere), so
the data cannot speak for or against it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from infantroll.analysis.conditions import grid_shares, infant_groups, main_conditions
from infantroll.analysis.reference import paper_numbers
from infantroll.report import measures
from infantroll.report.intervals import (
    N_RESAMPLES,
    fisher_detectable_rise,
    fisher_p,
    models_to_exceed,
    pooled_interval,
    wilson,
)
from infantroll.report.measures import PAPER_ONE_PATTERN
from infantroll.report.verdicts import (
    ALPHA,
    CONSISTENT,
    NOT_REPRODUCED,
    UNDECIDED,
    agree,
    all_of,
    at_thresholds,
    verdict_from_counts,
    verdict_from_interval,
)

Tables = Mapping[str, pd.DataFrame]
NO_DATA = "no data"
NOT_TESTED = "not tested in this grid"
NO_CONTRAST = "no contrast"
#: The paper's numbers (``data/paper/paper.toml``, the one place they are written).
PAPER = paper_numbers()
#: Normalised torso velocity (1/s) per age, authors' data (docs/reference.md#authors-figure-data).
PAPER_TR_VELOCITY = {age: limbs["TR"][0] for age, limbs in PAPER.velocity.items()}
#: Fig. 3's "little impact" of body size: a mean range over body ages of at most this
#: share of models (a threshold of ours; the paper gives none), among the training
#: conditions with at least ``SUCCEEDING`` successful models at actuation 6 or 9 months.
LITTLE_SPREAD = 0.2
SUCCEEDING = 0.5
#: Neighbouring values of those two thresholds at which the row restates its verdict.
SPREAD_THRESHOLDS = (0.1, 0.15, 0.2, 0.25, 0.3)
SUCCEEDING_THRESHOLDS = (0.25, 0.5, 0.75)
#: Fig. 3's "low success" at actuation 1 month: a mean share of at most this (ours).
LOW_SUCCESS = 0.25
LOW_SUCCESS_THRESHOLDS = (0.15, 0.2, 0.25, 0.3, 0.35)
#: The paper's "> 90 %" of successful 9-month models at alpha 0.02.
PAPER_ALPHA_SHARE = PAPER.alpha_rule_share
#: The paper's share of successful 9-month models, and its selected alpha with it.
_NINE = f"{100 * PAPER.nine_month_share:.0f} %"
_SELECTED = f"{PAPER.selected_alpha:g} ({_NINE})"


@dataclass(frozen=True)
class Finding:
    """One claim of the paper and what this experiment shows."""

    figure: str
    claim: str
    paper: str
    ours: str
    verdict: str


def pct(value: float | None) -> str:
    """``94 %`` or ``n/a``."""
    return "n/a" if value is None or pd.isna(value) else f"{100 * float(value):.0f} %"


def _ms(value: float) -> str:
    return "n/a" if pd.isna(value) else f"{1000 * float(value):.0f} ms"


def _absent(table: pd.DataFrame) -> str:
    """Verdict of a claim whose conditions ``table`` lacks: no data at all, or untested."""
    return NO_DATA if table.empty else NOT_TESTED


def _age_rows(tables: Tables) -> pd.DataFrame:
    rows = main_conditions(tables["conditions"])
    return rows[rows["n_models"].fillna(0) > 0]


def _flat(values: pd.Series | list[float]) -> bool:
    """True if every (non-missing) value is the same: nothing to contrast."""
    v = pd.Series(values, dtype=float).dropna()
    return len(v) > 0 and bool(np.isclose(v.max(), v.min(), rtol=0, atol=1e-12))


def success_by_age(tables: Tables) -> Finding:
    """Fig. 2a: older bodies give more successful models (Cochran-Armitage trend test)."""
    rows = _age_rows(tables)
    ours = ", ".join(f"{r.train_body_age:g} mo {pct(r.share_successful_models)} "
                     f"({int(r.n_successful_models)}/{int(r.n_models)})"
                     for r in rows.itertuples()) or "n/a"
    claim = "Increasingly older bodies reach higher success rates"
    paper = "qualitative (figure values not available)"
    trend = measures.success_trend(tables)
    if trend is None:
        return Finding("2a", claim, paper, ours, NO_DATA)
    if _flat(rows["share_successful_models"]):
        return Finding("2a", claim, paper, ours, NO_CONTRAST)
    return Finding("2a", claim, paper, f"{ours}; {trend.label}: p = {trend.p_value:.2g}",
                   trend.verdict)


def selected_alpha_success(tables: Tables) -> Finding:
    """Appendix: alpha 0.02 gives > 90 % successful 9-month models (Wilson interval).

    From the sweep's alpha 0.02 models where the sweep has them, else from the main
    9-month models (trained with alpha 0.02).
    """
    claim = "alpha = 0.02 gives > 90 % successful 9-month models"
    counts = measures.sweep_share(tables, "alpha", 0.02)
    source = "sweep"
    if counts is None:
        runs = measures.main_runs(tables)
        nine = runs[(runs["train_body_age"] == 9.0) & np.isclose(runs["alpha"], 0.02)]
        if nine.empty:
            return Finding("2a/7", claim, _NINE, "n/a", _absent(tables["conditions"]))
        counts = (int(nine["successful_model"].fillna(False).astype(bool).sum()), len(nine))
        source = "main 9-month models; the sweep has no alpha 0.02 models yet"
    k, n = counts
    low, high = wilson(k, n)
    return Finding("2a/7", claim, f"{_NINE} (> {100 * PAPER_ALPHA_SHARE:.0f} %)",
                   f"{pct(k / n)} ({k}/{n}; 95 % {pct(low)}-{pct(high)}; {source}; "
                   f"{_needs(PAPER_ALPHA_SHARE)})",
                   verdict_from_interval(low, high, above=PAPER_ALPHA_SHARE))


def faster_with_age(tables: Tables) -> Finding:
    """Fig. 2b: older bodies roll faster (trend of per-model median time to side-lying)."""
    t = measures.duration_trend(tables)
    claim = "Older bodies roll faster (median time to side-lying)"
    ages = sorted(PAPER.min_duration_ms)
    paper = (f"minimum durations {'/'.join(f'{PAPER.min_duration_ms[a]:.0f}' for a in ages)} "
             f"ms at {'/'.join(f'{a:g}' for a in ages)} mo (authors' code)")
    if t.trend is None:
        return Finding("2b", claim, paper, "n/a", NO_DATA)
    return Finding("2b", claim, paper, measures.describe_trend(t, "s", "{:.3f} s")
                   + " (deterministic actions)", t.verdict)


def faster_than_infants(tables: Tables) -> Finding:
    """Fig. 2b: a 6-month MIMo reaches side-lying about 6 times faster than infants.

    "Much faster" is read as at least twice as fast for the whole 95 % interval of the
    6-month median (bootstrap over models).
    """
    ref = tables["reference_durations"]
    infant_s = float(ref["mean_s"].iloc[0]) if not ref.empty else 3.6
    claim = "MIMo is much faster than real infants (S24: 3.6 ± 2.8 s)"
    paper = (f"6-mo median ≈ {PAPER.median_6mo_ms:.0f} ms, roughly "
             f"{PAPER.faster_than_infants:g}× faster")
    runs = measures.main_runs(tables)
    models = list(runs.loc[runs["train_body_age"] == 6.0, "run"])
    if not models and not (main_conditions(tables["conditions"])["train_body_age"]
                           == 6.0).any():
        return Finding("2b", claim, paper, "n/a", _absent(tables["conditions"]))
    rolls = measures.duration_rolls(tables)
    values = [rolls.loc[rolls["run"] == m, "t_side_lying"].dropna().to_numpy()
              for m in models]
    if not any(len(v) for v in values):
        return Finding("2b", claim, paper, "n/a", NO_DATA)
    median = float(np.median(np.concatenate(values)))
    interval = pooled_interval(values, np.median)
    low, high = interval if interval is not None else (np.nan, np.nan)
    ratio = (f"{infant_s / high:.1f}-{infant_s / low:.1f}×" if interval is not None
             else "no interval (one model rolled)")
    return Finding("2b", claim, paper,
                   f"6-mo median {_ms(median)}, {infant_s / median:.1f}× faster (95 % {ratio})",
                   verdict_from_interval(infant_s / high, infant_s / low, above=2.0))


def velocities_rise(tables: Tables) -> Finding:
    """Fig. 2c: normalised torso velocity grows with age (trend over models).

    The verdict is the deterministic episodes' trend: only they exist at every age at
    which models roll (the sampled pattern episodes are run at 6 and 9 months only).
    """
    paper = ", ".join(f"{a:g} mo {v:.2f}" for a, v in PAPER_TR_VELOCITY.items())
    claim = "Normalised velocities rise with age (TR, 1/s)"
    trends = {m: measures.velocity_trend(tables, m) for m in measures.action_modes(tables)}
    trends = {m: t for m, t in trends.items() if t.trend is not None}
    if "deterministic" not in trends:
        return Finding("2c", claim, paper, "n/a", NO_DATA)
    ours = "; ".join(f"{m}: {measures.describe_trend(t, '1/s')}" for m, t in trends.items())
    return Finding("2c", claim, paper, ours + " (verdict: deterministic, every rolling age)",
                   trends["deterministic"].verdict)


def _cells(tables: Tables) -> pd.DataFrame:
    return grid_shares(tables["grid"])


def weak_actuation_fails(tables: Tables) -> Finding:
    """Fig. 3: actuation age 1 gives low success on every body size."""
    cells = _cells(tables)
    claim = "Actuation age 1 mo gives low success across all body sizes"
    if cells.empty:
        return Finding("3", claim, "qualitative", "n/a", NO_DATA)
    youngest = cells[cells["actuation_age"] == 1.0]
    if youngest.empty or cells["actuation_age"].nunique() < 2:
        # Another age is no stand-in for 1 month: the claim is about that age.
        return Finding("3", claim, "qualitative", "n/a", NOT_TESTED)
    shares = youngest["share_successful_models"]
    mean, top = shares.mean(), shares.max()
    ours = f"actuation 1 mo: mean {pct(mean)}, best cell {pct(top)} successful models"
    if _flat(cells["share_successful_models"]):
        return Finding("3", claim, "qualitative",
                       f"{ours}; every cell at {pct(shares.iloc[0])}", NO_CONTRAST)

    def decide(line: float) -> str:
        return "consistent" if mean <= line else "not reproduced"

    # "Low" is a threshold of ours (the paper gives none): the verdict at its neighbours.
    return Finding("3", claim, "qualitative",
                   f"{ours}; verdict with 'low' at mean <= "
                   + at_thresholds(decide, LOW_SUCCESS_THRESHOLDS, pct), decide(LOW_SUCCESS))


def body_size_matters_little(tables: Tables) -> Finding:
    """Fig. 3: with actuation 6 or 9 months, body size changes little.

    The statistic is the mean over (training condition, actuation 6 or 9 mo) of the
    range over body ages of the share of successful models, among the training
    conditions with at least ``SUCCEEDING`` successful models at strong actuation. Its
    95 % interval resamples models within each training condition; the verdict is that
    interval against ``LITTLE_SPREAD`` (a threshold of ours), restated at neighbouring
    thresholds and filters, with the cell that moves the statistic most.
    """
    grid = _strong_grid(tables)
    claim = "With actuation age 6 or 9 mo, body size has little impact"
    cells = _cells(tables)
    if cells.empty:
        return Finding("3", claim, "qualitative", "n/a", NO_DATA)
    strong = cells[cells["actuation_age"].isin([6.0, 9.0])]
    if strong.empty or strong["body_age"].nunique() < 2:
        return Finding("3", claim, "qualitative", "n/a", NOT_TESTED)
    if _flat(cells["share_successful_models"]):
        # One value over the whole grid, weak actuation included: the measure does not
        # discriminate here, so a zero spread says nothing about body size.
        return Finding("3", claim, "qualitative",
                       f"every cell at {pct(cells['share_successful_models'].iloc[0])} "
                       "successful models", NO_CONTRAST)
    spread = _spread_stats(grid, SUCCEEDING)
    if spread is None:
        return Finding("3", claim, "qualitative",
                       f"no training condition reaches {pct(SUCCEEDING)} successful models "
                       "at actuation 6 or 9 mo", NO_CONTRAST)
    mean, low, high, used = spread

    def at_spread(line: float) -> str:
        return verdict_from_interval(low, high, below=line)

    def at_filter(line: float) -> str:
        other = _spread_stats(grid, line)
        return "no condition" if other is None else verdict_from_interval(
            other[1], other[2], below=LITTLE_SPREAD)

    cell, without = _driving_cell(grid, used)
    effects = measures.main_grid_effects(tables)
    body = ""
    if not effects.empty:
        b = effects["body_effect"].to_numpy()
        from infantroll.report.intervals import bootstrap_models

        b_low, b_high = bootstrap_models(len(b), lambda idx: float(b[idx].mean()))
        body = (f"; the grid row's body effect (oldest minus youngest body, episode "
                f"success, mean over {len(b)} models) {b.mean():+.2f} (95 % {b_low:+.2f} to "
                f"{b_high:+.2f})")
    return Finding("3", claim, "qualitative",
                   f"mean spread over body ages {100 * mean:.0f} points (95 % "
                   f"{100 * low:.0f}-{100 * high:.0f}, models resampled within condition) in "
                   f"the {len(used)} training condition(s) with >= {pct(SUCCEEDING)} "
                   f"successful models there ({', '.join(used)}); verdict at spread "
                   f"threshold (points) {at_thresholds(at_spread, SPREAD_THRESHOLDS, _pts)}; "
                   f"at {100 * LITTLE_SPREAD:.0f} points with the success filter at "
                   f"{at_thresholds(at_filter, SUCCEEDING_THRESHOLDS, pct)}; without the "
                   f"cell that moves it most ({cell}) the mean spread is "
                   f"{100 * without:.0f} points{body}",
                   f"{at_spread(LITTLE_SPREAD)} (threshold {100 * LITTLE_SPREAD:.0f} points)")


def _pts(x: float) -> str:
    return f"{100 * x:.0f}"


def _strong_grid(tables: Tables) -> pd.DataFrame:
    """Grid rows (one per model and cell) of the main runs at actuation 6 or 9 months."""
    grid = tables["grid"]
    if grid.empty:
        return grid
    grid = grid[grid["run"].isin(measures.main_runs(tables)["run"])
                & grid["actuation_age"].isin([6.0, 9.0])]
    return grid.assign(ok=grid["successful_model"].fillna(False).astype(bool))


def _mean_spread(grid: pd.DataFrame) -> float:
    shares = grid.groupby(["condition", "actuation_age", "body_age"])["ok"].mean()
    spreads = shares.groupby(level=["condition", "actuation_age"]).agg(
        lambda s: s.max() - s.min())
    return float(spreads.mean())


def _spread_stats(grid: pd.DataFrame, succeeding: float
                  ) -> tuple[float, float, float, list[str]] | None:
    """Mean spread, its 95 % interval and the conditions kept at ``succeeding``."""
    if grid.empty:
        return None
    level = grid.groupby("condition")["ok"].mean()
    used = sorted(level.index[level >= succeeding])
    if not used:
        return None
    kept = grid[grid["condition"].isin(used)]
    # Per condition a (models x actuation x body) array of successful-model flags, so
    # that a resample of models is a row choice.
    cubes = [sub.pivot_table(index="run", columns=["actuation_age", "body_age"],
                             values="ok", aggfunc="mean").sort_index(axis=1)
             for _, sub in kept.groupby("condition")]
    arrays = [c.to_numpy(dtype=float).reshape(len(c), c.columns.levshape[0], -1)
              for c in cubes]
    rng = np.random.default_rng(0)
    values = np.empty(N_RESAMPLES)
    for i in range(N_RESAMPLES):
        spreads = []
        for a in arrays:
            shares = np.nanmean(a[rng.integers(0, len(a), len(a))], axis=0)
            spreads.extend(np.nanmax(shares, axis=1) - np.nanmin(shares, axis=1))
        values[i] = np.mean(spreads)
    low, high = np.percentile(values, [2.5, 97.5])
    return _mean_spread(kept), float(low), float(high), used


def _driving_cell(grid: pd.DataFrame, used: list[str]) -> tuple[str, float]:
    """The (condition, actuation, body) cell whose removal lowers the mean spread most."""
    kept = grid[grid["condition"].isin(used)]
    best, label = np.inf, "-"
    for (cond, act, body), cell in kept.groupby(["condition", "actuation_age", "body_age"]):
        value = _mean_spread(kept.drop(cell.index))
        if value < best:
            best = value
            label = (f"{cond} models at actuation {act:g} mo on the {body:g}-month body, "
                     f"{pct(cell['ok'].mean())}")
    return label, float(best)


def pattern_actions(tables: Tables) -> str:
    """How the pattern episodes chose actions (``sampled``, ``deterministic``; both if mixed).

    The patterns, JSDs and unique-pattern counts are read from these episodes only
    (``evaluation.actions``; "both" analyses the sampled ones), so every claim on them
    names the mode.
    """
    ep = tables["episodes"]
    if "actions" not in ep or "pattern_set" not in ep:
        return "deterministic"
    modes = sorted(set(ep.loc[ep["pattern_set"].astype(bool), "actions"].dropna()))
    return " and ".join(modes) or "deterministic"


def jsd_below(tables: Tables) -> Finding:
    """Fig. 4: every JSD between MIMo and real infants is below 0.3 (nats).

    Per action mode: not reproduced if some pair's 95 % interval lies at or above 0.3,
    consistent if every pair's lies below (:func:`~infantroll.report.verdicts.all_of`);
    then one verdict over the modes (:func:`~infantroll.report.verdicts.agree`).
    """
    claim = "All JSDs between MIMo (6, 9 mo) and real infants are below 0.3"
    paper = "all < 0.3 (the authors' code: natural log)"
    pairs = [j for j in measures.jsd_pairs(tables) if np.isfinite(j.value)]
    if not pairs:
        return Finding("4", claim, paper, "n/a", NO_DATA)
    parts, verdicts = [], []
    for mode in dict.fromkeys(j.actions for j in pairs):
        sub = [j for j in pairs if j.actions == mode]
        worst = max(sub, key=lambda j: j.value)
        count = {v: sum(j.verdict == v for j in sub) for v in ("consistent", UNDECIDED,
                                                               "not reproduced")}
        verdicts.append(all_of(j.verdict for j in sub))
        parts.append(f"{mode} actions: max {worst.value:.3f} nats ({worst.age:g} mo vs "
                     f"{worst.study} {worst.kind}); of {len(sub)} pairs "
                     f"{count['consistent']} below 0.3, {count['not reproduced']} at or "
                     f"above, {count[UNDECIDED]} spanning it (95 % intervals)")
    return Finding("4", claim, paper, "; ".join(parts) + " (corrected K16 rows)",
                   agree(verdicts))


def matched_jsd(tables: Tables) -> pd.DataFrame:
    """JSD rows of the conditions compared with each infant group (6 and 9 mo)."""
    jsd = tables["jsd"]
    if jsd.empty:
        return jsd
    groups = infant_groups(tables["conditions"])
    keep = [groups.get(g) == c for c, g in zip(jsd["group"], jsd["infant_group"], strict=True)]
    return jsd[(jsd["scope"] == "condition") & pd.Series(keep, index=jsd.index)]


def one_sided(tables: Tables) -> Finding:
    """Every model rolls to one side only (|LI| = 1), in every action mode."""
    claim = "Every model has an absolute laterality index of 1"
    found = [lat for m in measures.action_modes(tables)
             if (lat := measures.laterality(tables, m)) is not None]
    if not found:
        return Finding("-", claim, "all models", "n/a", NO_DATA)
    return Finding("-", claim, "all models",
                   "; ".join(f"{lat.k}/{lat.n} models ({lat.actions} actions)"
                             for lat in found), agree(lat.verdict for lat in found))


def few_single_pattern(tables: Tables) -> Finding:
    """Fig. 5: fewer than 20 % of models show exactly one (A-F movement) pattern.

    ``other`` and ``undetermined`` are no patterns; one verdict over the action modes.
    """
    claim = "Fewer than 20 % of models (6 and 9 mo) show exactly one unique pattern"
    found = [u for m in measures.action_modes(tables)
             if (u := measures.unique_patterns(tables, "movement", m)) is not None]
    if not found:
        return Finding("5", claim, "< 20 %", "n/a", NO_DATA)
    ours = "; ".join(f"movement (A-F) {pct(u.k / u.n)} ({u.k}/{u.n}, 95 % {pct(u.low)}-"
                     f"{pct(u.high)}; {u.none_named} with no A-F roll; "
                     f"{pct(float((u.labels == 1).mean()))} counting other and "
                     f"undetermined) ({u.actions} actions)" for u in found)
    return Finding("5", claim, f"< {100 * PAPER_ONE_PATTERN:.0f} %", ours,
                   agree(u.verdict for u in found))


#: Fig. 6a's "several" patterns: at least this many of each kind.
SEVERAL = 2
_FIG6_CLAIM = "A single 9-month model uses several support and movement patterns"
_FIG6_PAPER = "yes (1000 episodes)"


def rule_model(tables: Tables) -> str | None:
    """The run Fig. 6's rule picked, ``""`` where no model is successful; None: no rule.

    Read from the ``runs`` table's ``rule_model`` column
    (:func:`infantroll.experiments.tables.rule_model_run` decides).
    """
    runs = tables["runs"]
    if "rule_model" not in runs or runs["rule_model"].isna().all():
        return None
    chosen = runs.loc[runs["rule_model"].fillna(False).astype(bool), "run"]
    return str(chosen.iloc[0]) if len(chosen) else ""


def _named_patterns(tables: Tables, scope: str, run: str) -> pd.DataFrame:
    patterns = tables["patterns"]
    # An undetermined or other roll shows no nameable pattern, so it is no pattern.
    return patterns[(patterns["scope"] == scope) & (patterns["group"] == run)
                    & (patterns["count"] > 0)
                    & ~patterns["pattern"].isin(["undetermined", "other"])]


def _plural(n: int, noun: str) -> str:
    return f"{n} {noun}{'' if n == 1 else 's'}"


def _success(tables: Tables, run: str) -> str:
    runs = tables["runs"].set_index("run")
    if run not in runs.index or pd.isna(runs.at[run, "n_success"]):
        return "no success episodes"
    return f"{int(runs.at[run, 'n_success'])}/{int(runs.at[run, 'n_episodes'])}"


def _model_patterns(tables: Tables, claim: str, scope: str, run: str, episodes: str,
                    note: str, verdict: bool) -> Finding:
    """Fig. 6a on one model's rows of ``patterns`` (``episodes``: which, in words)."""
    rows = _named_patterns(tables, scope, run)
    source = f"{run}'s {episodes} ({pattern_actions(tables)} actions; {note})"
    if rows.empty:
        return Finding("6a", claim, _FIG6_PAPER, f"no A-F pattern in {source}", NO_DATA)
    n = rows.groupby("kind")["pattern"].nunique()
    support, movement = int(n.get("support", 0)), int(n.get("movement", 0))
    patterns = tables["patterns"]
    rolls = int(patterns.loc[(patterns["scope"] == scope) & (patterns["group"] == run)
                             & (patterns["kind"] == "support"), "count"].sum())
    return Finding("6a", claim, _FIG6_PAPER,
                   f"{_plural(support, 'support pattern')}, "
                   f"{_plural(movement, 'movement pattern')} (A-F) in "
                   f"{_plural(rolls, 'roll')} of {source}",
                   verdict_from_counts([support, movement], SEVERAL) if verdict else "-")


def single_model_varies(tables: Tables) -> Finding:
    """Fig. 6a's verdict row: the model of the spec's rule uses several patterns.

    The rule's model (``evaluation.single_model_rule``, chosen by success alone) from
    its pattern episodes; where no model of its condition is successful the row says
    so, with no data. Where the rule is "none" the seed fixed in advance (its
    single-model episodes) is the verdict row, as before the rule. ``other`` and
    ``undetermined`` are no patterns.
    """
    run = rule_model(tables)
    if run is None:
        return _fixed_model(tables, _FIG6_CLAIM, verdict=True)
    if not run:
        return Finding("6a", _FIG6_CLAIM, _FIG6_PAPER,
                       "no successful model (the spec's rule: the lowest seed successful "
                       "at the trained embodiment)", NO_DATA)
    n = tables["runs"].set_index("run").at[run, "n_pattern_episodes"]
    count = f"{int(n)} " if pd.notna(n) else ""
    return _model_patterns(tables, _FIG6_CLAIM, "rule_model", run,
                           f"{count}pattern episodes",
                           f"the spec's rule: the lowest seed successful at the trained "
                           f"embodiment, {_success(tables, run)} episodes; it has no "
                           "single-model episodes", verdict=True)


def _fixed_model(tables: Tables, claim: str, verdict: bool) -> Finding:
    patterns = tables["patterns"]
    fixed = patterns.loc[patterns["scope"] == "single_model", "group"]
    if fixed.empty:
        return Finding("6a", claim, _FIG6_PAPER, "n/a", NO_DATA)
    run = str(fixed.iloc[0])
    ep = tables["episodes"]
    n = int((ep["single_model"].astype(bool) & (ep["run"] == run)).sum())
    return _model_patterns(tables, claim, "single_model", run,
                           f"{n} single-model episodes",
                           f"{_success(tables, run)} successful episodes at the trained "
                           "embodiment", verdict)


def fixed_model_varies(tables: Tables) -> Finding | None:
    """Fig. 6a on the seed fixed in advance, beside the rule's row (None: no rule).

    Its verdict is ``-``: the rule's row decides the claim.
    """
    if rule_model(tables) is None:
        return None
    return _fixed_model(tables, f"{_FIG6_CLAIM} (the seed fixed in advance)",
                        verdict=False)


def _sweep_rows(tables: Tables, parameter: str) -> pd.DataFrame:
    sweep = tables["sweep"]
    return sweep[(sweep["parameter"] == parameter) & sweep["n_models"].fillna(0).gt(0)]


def _none_rolls(rows: pd.DataFrame) -> bool:
    """No swept value gave a successful model (e.g. the ``quick`` budget): no contrast.

    Every value at 100 % is evidence (a larger alpha does as well as 0.02), so only a
    sweep in which nothing rolls says nothing about the choice.
    """
    return bool(rows["share_successful_models"].fillna(0).max() == 0)


def _counts(row: Any) -> tuple[int, int]:
    return int(row.n_successful_models), int(row.n_models)


def _share_with_interval(k: int, n: int) -> str:
    low, high = wilson(k, n)
    return f"{k}/{n} ({pct(low)}-{pct(high)})"


def _not_above(low: float, high: float, bound: float) -> str:
    """The verdict on "the share is at most ``bound``" (the negation of ``above``)."""
    flipped = verdict_from_interval(low, high, above=bound)
    return {CONSISTENT: NOT_REPRODUCED, NOT_REPRODUCED: CONSISTENT}.get(flipped, UNDECIDED)


def _needs(share: float) -> str:
    return (f"no number of models below {models_to_exceed(share)} can show "
            f"> {100 * share:.0f} %")


def alpha_choice(tables: Tables) -> Finding:
    """Fig. 7a: the highest alpha with > 90 % successful models is 0.02.

    Two parts, each from its Wilson interval (:func:`all_of`): alpha 0.02 gives more
    than 90 % (the interval wholly above), and every larger swept alpha gives at most
    90 % (the interval wholly below; wholly above is not reproduced). A larger alpha of
    the spec's sweep without models leaves its part undecided.
    """
    rows = _sweep_rows(tables, "alpha")
    claim = "alpha = 0.02 is the highest value with > 90 % successful models"
    if rows["value"].nunique() < 2:
        return Finding("7a", claim, _SELECTED, "n/a", NO_DATA)
    selected = rows[np.isclose(rows["value"], PAPER.selected_alpha)]
    listing = ", ".join(f"{r.value:g}: {_share_with_interval(*_counts(r))}"
                        for r in rows.itertuples())
    if selected.empty:
        return Finding("7a", claim, _SELECTED, listing, NOT_TESTED)
    if _none_rolls(rows):
        return Finding("7a", claim, _SELECTED, listing, NO_CONTRAST)
    bound = PAPER_ALPHA_SHARE
    parts = [verdict_from_interval(*wilson(*_counts(next(selected.itertuples()))),
                                   above=bound)]
    larger = rows[rows["value"] > PAPER.selected_alpha + 1e-12]
    parts += [_not_above(*wilson(*_counts(r)), bound) for r in larger.itertuples()]
    planned = tables["sweep"]
    planned = planned[(planned["parameter"] == "alpha")
                      & (planned["value"] > PAPER.selected_alpha + 1e-12)]
    missing = sorted(set(planned["value"]) - set(larger["value"]))
    parts += [UNDECIDED] * len(missing)
    notes = [f"Wilson 95 %; {_needs(bound)}"]
    if missing:
        notes.append("no models yet at " + ", ".join(f"{v:g}" for v in missing))
    return Finding("7a", claim, _SELECTED, f"{listing} ({'; '.join(notes)})", all_of(parts))


def _times_to_70(tables: Tables, condition: str) -> np.ndarray:
    """Per model, the first timestep at 70 % training success; the budget if never."""
    runs = measures.done_runs(tables)
    of = runs[runs["condition"] == condition]
    return of["first_70_timestep"].fillna(of["timesteps"]).to_numpy(dtype=float)


def _lr_contrast(tables: Tables, chosen: Any, t0: np.ndarray, other: Any
                 ) -> tuple[str, str]:
    """How lr ``other`` compares with the chosen one: ("better"|"worse"|"", its words).

    ``t0``: the chosen one's times to 70 % (:func:`_times_to_70`).

    End performance first: significantly more (fewer) successful models (Fisher) is
    better (worse). Where success does not differ significantly, training speed decides:
    a significantly shorter (longer) time to 70 % training success (Mann-Whitney, a
    model that never reached it counted as the budget, so every such model ties
    last) is better (worse). Neither significant: "".
    """
    (k0, n0), (k1, n1) = _counts(chosen), _counts(other)
    p_success = fisher_p(k1, n1, k0, n0)
    t1 = _times_to_70(tables, other.condition)
    p_speed, faster = math.nan, False
    if len(t0) and len(t1) and not np.all(np.concatenate([t0, t1]) == t0[0]):
        test = stats.mannwhitneyu(t1, t0, alternative="two-sided")
        # U counts the pairs in which ``other`` takes longer: below half, it is faster.
        p_speed, faster = float(test.pvalue), bool(test.statistic < len(t0) * len(t1) / 2)
    words = (f"{other.value:g}: {_share_with_interval(k1, n1)}, median "
             f"{np.median(t1) / 1e3:.0f}k to 70 % (Fisher p = {p_success:.2g}, "
             f"Mann-Whitney p = {'n/a' if math.isnan(p_speed) else f'{p_speed:.2g}'})")
    if p_success < ALPHA:
        return ("better" if k1 / n1 > k0 / n0 else "worse"), words
    if not math.isnan(p_speed) and p_speed < ALPHA:
        return ("better" if faster else "worse"), words
    return "", words


def lr_choice(tables: Tables) -> Finding:
    """Fig. 7b: lr 3e-4 balances training speed and final performance.

    Our reading of "the best balance" (the paper gives no rule): compared with each
    other swept learning rate by :func:`_lr_contrast` (success first, then speed).
    Not reproduced if some learning rate is better; consistent if every other one of
    the spec's sweep is worse; otherwise (a learning rate without a significant
    difference, or without models yet) undecided.
    """
    rows = _sweep_rows(tables, "lr")
    claim = "lr 3e-4 gives the best balance of training speed and end performance"
    if rows["value"].nunique() < 2:
        return Finding("7b", claim, "3e-4", "n/a", NO_DATA)
    listing = _sweep_listing(rows)
    chosen = rows[rows["selected"].astype(bool) & np.isclose(rows["value"], 3e-4)]
    if chosen.empty:
        return Finding("7b", claim, "3e-4", listing, NOT_TESTED)
    if _none_rolls(rows):
        return Finding("7b", claim, "3e-4", listing, NO_CONTRAST)
    ref = next(chosen.itertuples())
    t0 = _times_to_70(tables, ref.condition)
    found = [_lr_contrast(tables, ref, t0, r) for r in rows.itertuples()
             if r.condition != ref.condition]
    planned = tables["sweep"]
    n_planned = int((planned["parameter"] == "lr").sum()) - 1
    labels = [label for label, _ in found]
    if "better" in labels:
        verdict = NOT_REPRODUCED
    elif labels.count("worse") == n_planned:
        verdict = CONSISTENT
    else:
        verdict = UNDECIDED
    k0, n0 = _counts(ref)
    detect = fisher_detectable_rise(1 - k0 / n0, n0, n0)
    ours = (f"3e-4: {_share_with_interval(k0, n0)}, median {np.median(t0) / 1e3:.0f}k to 70 %; "
            + "; ".join(w for _, w in found)
            + f" (success first, then speed; Fisher at {n0} v {n0} models detects a drop "
            f"from {pct(k0 / n0)} of {_points(detect)} with 80 % power)")
    if len(found) < n_planned:
        ours += f"; {n_planned - len(found)} learning rate(s) without models yet"
    return Finding("7b", claim, "3e-4", ours, verdict)


def _points(d: float | None) -> str:
    return "no drop up to 100 points" if d is None else f"{100 * d:.0f} points"


def _sweep_listing(rows: pd.DataFrame) -> str:
    return ", ".join(f"{r.value:g}: {pct(r.share_successful_models)}"
                     for r in rows.itertuples())


#: The claims in the paper's order; one that returns None has no row for these tables.
FINDINGS: tuple[Callable[[Tables], Finding | None], ...] = (
    success_by_age, selected_alpha_success, faster_with_age, faster_than_infants,
    velocities_rise, weak_actuation_fails, body_size_matters_little, jsd_below, one_sided,
    few_single_pattern, single_model_varies, fixed_model_varies, alpha_choice, lr_choice,
)


def findings(tables: Tables) -> list[Finding]:
    """Every claim of :data:`FINDINGS`, evaluated on ``tables``."""
    return [found for f in FINDINGS if (found := f(tables)) is not None]
