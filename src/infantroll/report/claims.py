"""The paper's claims next to this experiment's numbers, each with a verdict.

Paper numbers come from the paper's text (its figures are not available) and, where
marked, from the authors' code as recorded in docs/reference.md#authors-figure-data. Verdicts:
``consistent``, ``partly``, ``not reproduced``; ``no data`` where the experiment does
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

import numpy as np
import pandas as pd

from infantroll.analysis.conditions import grid_shares, infant_groups, main_conditions, paper_task

Tables = Mapping[str, pd.DataFrame]
NO_DATA = "no data"
NOT_TESTED = "not tested in this grid"
NO_CONTRAST = "no contrast"
#: Normalised torso velocity (1/s) per age, authors' data (docs/reference.md#authors-figure-data).
PAPER_TR_VELOCITY = {1.0: 2.46, 3.0: 3.54, 6.0: 5.76, 9.0: 5.67}
#: The paper's claim is in the authors' unit (natural log; docs/reference.md#jsd-units).
PAPER_JSD_LIMIT_NATS = 0.3
#: Fig. 3's "little impact" of body size: a mean range over body ages of at most this
#: share of models (a threshold of ours; the paper gives none), among the training
#: conditions with at least ``SUCCEEDING`` successful models at actuation 6 or 9 months.
LITTLE_SPREAD = 0.2
SUCCEEDING = 0.5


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


def _trend(values: list[float], increasing: bool) -> str:
    v = [x for x in values if not pd.isna(x)]
    if len(v) < 2:
        return NO_DATA
    if _flat(v):
        return NO_CONTRAST
    steps = np.diff(v) if increasing else -np.diff(v)
    if np.all(steps >= 0) and steps.sum() > 0:
        return "consistent"
    return "partly" if steps.sum() > 0 else "not reproduced"


def success_by_age(tables: Tables) -> Finding:
    """Fig. 2a: older bodies give more successful models."""
    rows = _age_rows(tables)
    ours = ", ".join(f"{r.train_body_age:g} mo {pct(r.share_successful_models)} "
                     f"({int(r.n_successful_models)}/{int(r.n_models)})"
                     for r in rows.itertuples()) or "n/a"
    return Finding("2a", "Increasingly older bodies reach higher success rates",
                   "qualitative (figure values not available)", ours,
                   _trend(list(rows["share_successful_models"]), increasing=True))


def selected_alpha_success(tables: Tables) -> Finding:
    """Appendix: alpha 0.02 gives 94 % successful 9-month models."""
    rows = _age_rows(tables)
    nine = rows[(rows["train_body_age"] == 9.0) & (rows["alpha"] == 0.02)]
    if nine.empty:
        return Finding("2a/7", "alpha = 0.02 gives > 90 % successful 9-month models",
                       "94 %", "n/a", _absent(tables["conditions"]))
    r = nine.iloc[0]
    verdict = "consistent" if r["share_successful_models"] > 0.9 else "not reproduced"
    return Finding("2a/7", "alpha = 0.02 gives > 90 % successful 9-month models", "94 %",
                   f"{pct(r['share_successful_models'])} ({int(r['n_successful_models'])}/"
                   f"{int(r['n_models'])})", verdict)


def faster_with_age(tables: Tables) -> Finding:
    """Fig. 2b: older bodies roll faster."""
    rows = _age_rows(tables)
    ours = ", ".join(f"{r.train_body_age:g} mo {_ms(r.duration_s_median)}"
                     for r in rows.itertuples()) or "n/a"
    return Finding("2b", "Older bodies roll faster (median time to side-lying)",
                   "minimum durations 680/550/490/460 ms at 1/3/6/9 mo (authors' code)",
                   ours, _trend(list(rows["duration_s_median"]), increasing=False))


def faster_than_infants(tables: Tables) -> Finding:
    """Fig. 2b: a 6-month MIMo reaches side-lying about 6 times faster than infants."""
    ref = tables["reference_durations"]
    infant_s = float(ref["mean_s"].iloc[0]) if not ref.empty else 3.6
    rows = _age_rows(tables)
    six = rows[rows["train_body_age"] == 6.0]
    claim = "MIMo is much faster than real infants (S24: 3.6 ± 2.8 s)"
    paper = "6-mo median ≈ 500 ms, roughly 6× faster"
    if six.empty and not (main_conditions(tables["conditions"])["train_body_age"] == 6.0).any():
        return Finding("2b", claim, paper, "n/a", _absent(tables["conditions"]))
    if six.empty or pd.isna(six["duration_s_median"].iloc[0]):
        return Finding("2b", claim, paper, "n/a", NO_DATA)
    median = float(six["duration_s_median"].iloc[0])
    ratio = infant_s / median
    verdict = "consistent" if ratio >= 2 else "not reproduced"
    return Finding("2b", claim, paper, f"6-mo median {_ms(median)}, {ratio:.1f}× faster",
                   verdict)


def velocities_rise(tables: Tables) -> Finding:
    """Fig. 2c: normalised torso velocity grows with age."""
    rows = _age_rows(tables)
    rows = rows[rows["v_TR_mean"].notna()]
    paper = ", ".join(f"{a:g} mo {v:.2f}" for a, v in PAPER_TR_VELOCITY.items())
    ours = ", ".join(f"{r.train_body_age:g} mo {r.v_TR_mean:.2f}" for r in rows.itertuples())
    if len(rows) < 2:
        return Finding("2c", "Normalised velocities rise with age (TR, 1/s)", paper,
                       ours or "n/a", NO_DATA)
    first, last = rows["v_TR_mean"].iloc[0], rows["v_TR_mean"].iloc[-1]
    verdict = (NO_CONTRAST if _flat(rows["v_TR_mean"])
               else "consistent" if last > first else "not reproduced")
    return Finding("2c", "Normalised velocities rise with age (TR, 1/s)", paper, ours, verdict)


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
    return Finding("3", claim, "qualitative", ours,
                   "consistent" if mean <= 0.25 else "not reproduced")


def body_size_matters_little(tables: Tables) -> Finding:
    """Fig. 3: with actuation 6 or 9 months, body size changes little."""
    cells = _cells(tables)
    claim = "With actuation age 6 or 9 mo, body size has little impact"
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
    # A row of failures is no evidence that strength makes body size irrelevant: only
    # the training conditions whose models mostly succeed at strong actuation count.
    levels = strong.groupby("condition")["share_successful_models"].mean()
    used = levels.index[levels >= SUCCEEDING]
    if used.empty:
        return Finding("3", claim, "qualitative",
                       f"no training condition reaches {pct(SUCCEEDING)} successful models "
                       "at actuation 6 or 9 mo", NO_CONTRAST)
    kept = strong[strong["condition"].isin(used)]
    spread = _spreads(kept)
    verdict = (f"not reproduced (mean spread > {100 * LITTLE_SPREAD:.0f} points)"
               if spread.mean() > LITTLE_SPREAD
               else f"consistent (mean spread <= {100 * LITTLE_SPREAD:.0f} points)")
    return Finding("3", claim, "qualitative",
                   f"mean spread over body ages {100 * spread.mean():.0f} points "
                   f"(largest {100 * spread.max():.0f}) in the {len(used)} training "
                   f"condition(s) with >= {pct(SUCCEEDING)} successful models there "
                   f"({', '.join(sorted(used))}; mean {pct(kept['share_successful_models'].mean())}"
                   f"); all conditions: mean spread {100 * _spreads(strong).mean():.0f} points",
                   verdict)


def _spreads(cells: pd.DataFrame) -> pd.Series:
    """Per (training condition, actuation age): the range of the share over body ages."""
    return cells.groupby(["condition", "actuation_age"])["share_successful_models"].agg(
        lambda s: s.max() - s.min())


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
    """Fig. 4: every JSD between MIMo and real infants is below 0.3."""
    rows = matched_jsd(tables)
    rows = rows[rows["jsd"].notna()]
    claim = "All JSDs between MIMo (6, 9 mo) and real infants are below 0.3"
    paper = "all < 0.3 (the authors' code: natural log)"
    if rows.empty:
        return Finding("4", claim, paper, "n/a", NO_DATA)
    parts, verdict = [], NO_DATA
    for assignment, sub in rows.groupby("assignment", sort=False):
        worst = sub.loc[sub["jsd_nats"].idxmax()]
        parts.append(f"{assignment} K16 rows: max {worst['jsd_nats']:.3f} nats "
                     f"({worst['jsd']:.3f} base {worst['base']:g}; {worst['group']} vs "
                     f"{worst['study']} {worst['kind']}) over {len(sub)} pairs")
        if assignment == "corrected" or verdict == NO_DATA:
            verdict = ("consistent" if worst["jsd_nats"] < PAPER_JSD_LIMIT_NATS
                       else "not reproduced")
    return Finding("4", claim, paper,
                   "; ".join(parts) + f" ({pattern_actions(tables)} actions)", verdict)


def matched_jsd(tables: Tables) -> pd.DataFrame:
    """JSD rows of the conditions compared with each infant group (6 and 9 mo)."""
    jsd = tables["jsd"]
    if jsd.empty:
        return jsd
    groups = infant_groups(tables["conditions"])
    keep = [groups.get(g) == c for c, g in zip(jsd["group"], jsd["infant_group"], strict=True)]
    return jsd[(jsd["scope"] == "condition") & pd.Series(keep, index=jsd.index)]


def one_sided(tables: Tables) -> Finding:
    """Every model rolls to one side only (|LI| = 1)."""
    runs = tables["runs"]
    rows = paper_task(runs[runs["laterality_index"].notna()])
    if rows.empty:
        return Finding("-", "Every model has an absolute laterality index of 1", "all models",
                       "n/a", NO_DATA)
    one = np.isclose(rows["laterality_index"].abs(), 1.0)
    return Finding("-", "Every model has an absolute laterality index of 1", "all models",
                   f"{int(one.sum())}/{len(rows)} models",
                   "consistent" if one.all() else "partly" if one.mean() >= 0.8
                   else "not reproduced")


def few_single_pattern(tables: Tables) -> Finding:
    """Fig. 5: fewer than 20 % of models show exactly one pattern."""
    runs = tables["runs"]
    groups = list(infant_groups(tables["conditions"]).values())
    rows = runs[runs["condition"].isin(groups) & (runs["n_included"].fillna(0) > 0)]
    claim = "Fewer than 20 % of models (6 and 9 mo) show exactly one unique pattern"
    if rows.empty:
        return Finding("5", claim, "< 20 %", "n/a", NO_DATA)
    movement = (rows["n_unique_movement"] == 1).mean()
    combined = (rows["n_unique_patterns"] == 1).mean()
    return Finding("5", claim, "< 20 %",
                   f"movement {pct(movement)}, support+movement {pct(combined)} of "
                   f"{len(rows)} models ({pattern_actions(tables)} actions)",
                   "consistent" if movement < 0.2 else "not reproduced")


def single_model_varies(tables: Tables) -> Finding:
    """Fig. 6a: one model uses several support and movement patterns."""
    patterns = tables["patterns"]
    # An undetermined roll shows no nameable pattern, so it is no pattern of its own.
    rows = patterns[(patterns["scope"] == "single_model") & (patterns["count"] > 0)
                    & (patterns["pattern"] != "undetermined")]
    claim = "A single 9-month model uses several support and movement patterns"
    if rows.empty:
        return Finding("6a", claim, "yes (1000 episodes)", "n/a", NO_DATA)
    n = rows.groupby("kind")["pattern"].nunique()
    support, movement = int(n.get("support", 0)), int(n.get("movement", 0))
    return Finding("6a", claim, "yes (1000 episodes)",
                   f"{support} support, {movement} movement patterns "
                   f"({rows['group'].iloc[0]}, {pattern_actions(tables)} actions)",
                   "consistent" if support > 1 and movement > 1 else "not reproduced")


def _sweep_rows(tables: Tables, parameter: str) -> pd.DataFrame:
    sweep = tables["sweep"]
    return sweep[(sweep["parameter"] == parameter) & sweep["n_models"].fillna(0).gt(0)]


def _sweep_listing(rows: pd.DataFrame) -> str:
    return ", ".join(f"{r.value:g}: {pct(r.share_successful_models)}"
                     for r in rows.itertuples())


def alpha_choice(tables: Tables) -> Finding:
    """Fig. 7a: the highest alpha with > 90 % successful models is 0.02."""
    rows = _sweep_rows(tables, "alpha")
    claim = "alpha = 0.02 is the highest value with > 90 % successful models"
    if rows["value"].nunique() < 2:
        return Finding("7a", claim, "0.02 (94 %)", "n/a", NO_DATA)
    listing = _sweep_listing(rows)
    if not np.isclose(rows["value"], 0.02).any():
        return Finding("7a", claim, "0.02 (94 %)", listing, NOT_TESTED)
    if _flat(rows["share_successful_models"]):
        return Finding("7a", claim, "0.02 (94 %)", listing, NO_CONTRAST)
    ok = rows[rows["share_successful_models"] > 0.9]
    best = ok["value"].max() if not ok.empty else math.nan
    verdict = "consistent" if best == 0.02 else "not reproduced"
    return Finding("7a", claim, "0.02 (94 %)", f"{listing}; highest > 90 %: "
                   f"{'none' if pd.isna(best) else f'{best:g}'}", verdict)


def lr_choice(tables: Tables) -> Finding:
    """Fig. 7b: lr 3e-4 balances training speed and final performance."""
    rows = _sweep_rows(tables, "lr")
    claim = "lr 3e-4 gives the best balance of training speed and end performance"
    if rows["value"].nunique() < 2:
        return Finding("7b", claim, "3e-4", "n/a", NO_DATA)
    listing = _sweep_listing(rows)
    if not np.isclose(rows["value"], 3e-4).any():
        return Finding("7b", claim, "3e-4", listing, NOT_TESTED)
    top = rows["share_successful_models"].max()
    chosen = rows.loc[rows["selected"].astype(bool), "share_successful_models"]
    if _flat(rows["share_successful_models"]):  # e.g. no learning rate gave a rolling model
        return Finding("7b", claim, "3e-4", listing, NO_CONTRAST)
    verdict = "consistent" if not chosen.empty and chosen.iloc[0] >= top else "partly"
    return Finding("7b", claim, "3e-4", listing, verdict)


FINDINGS: tuple[Callable[[Tables], Finding], ...] = (
    success_by_age, selected_alpha_success, faster_with_age, faster_than_infants,
    velocities_rise, weak_actuation_fails, body_size_matters_little, jsd_below, one_sided,
    few_single_pattern, single_model_varies, alpha_choice, lr_choice,
)


def findings(tables: Tables) -> list[Finding]:
    """Every claim of :data:`FINDINGS`, evaluated on ``tables``."""
    return [f(tables) for f in FINDINGS]
