"""``docs/reproduction.md``: every finding of the paper as a row, with a 95 % interval.

Built from a compact results folder alone (:mod:`infantroll.experiments.results`)::

    infantroll report results/reproduction --markdown docs/reproduction.md

Each row says what the paper says (its text, or the authors' figure data and code
constants), what the study measured with a 95 % interval, and a verdict. Intervals:
Wilson score intervals for shares of models (``scipy.stats.binomtest``), percentile
bootstrap over models for medians, means, JSDs and the grid statistic
(``scipy.stats.bootstrap``, resampling whole models, so that an interval says how much
the answer would move with other seeds). The qualitative claims of
:mod:`infantroll.report.claims` follow in their own table.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from scipy import stats

from infantroll.experiments.costs import StudyCost, study_cost
from infantroll.experiments.spec import ExperimentSpec
from infantroll.figures.paper import infant_groups
from infantroll.figures.statistics import paper_task
from infantroll.report.claims import PAPER_JSD_LIMIT_NATS, findings, pattern_actions
from infantroll.report.document import Bullets, Document, Heading, Paragraph
from infantroll.report.study import preset_caveat

Tables = Mapping[str, pd.DataFrame]
#: The command that regenerates the committed document.
COMMAND = "infantroll report results/reproduction --markdown docs/reproduction.md"
CONFIDENCE = 0.95
N_RESAMPLES = 2000
#: Normalised velocities (1/s, mean and SD) of TR, CA, CL per age: the authors' figure
#: data (their plotting script for the ICDL figure).
PAPER_VELOCITY: Mapping[float, Mapping[str, tuple[float, float]]] = {
    1.0: {"TR": (2.46, 1.22), "CA": (2.25, 1.19), "CL": (2.34, 1.51)},
    3.0: {"TR": (3.54, 1.69), "CA": (3.36, 1.81), "CL": (4.24, 2.04)},
    6.0: {"TR": (5.76, 1.36), "CA": (5.99, 1.67), "CL": (4.67, 1.81)},
    9.0: {"TR": (5.67, 1.36), "CA": (6.00, 1.49), "CL": (6.30, 1.41)},
}
#: Minimum roll duration per age in the authors' duration plot (ms; probably full roll).
PAPER_MIN_MS: Mapping[float, float] = {1.0: 680, 3.0: 550, 6.0: 490, 9.0: 460}
#: Pooled JSDs (nats) of the authors' models, from their hard-coded pattern percentages
#: (final analysis settings): (age, kind, study) -> JSD.
PAPER_JSD_NATS: Mapping[tuple[float, str, str], float] = {
    (9.0, "support", "K16"): 0.146, (9.0, "movement", "K16"): 0.055,
    (9.0, "support", "K21"): 0.126, (9.0, "movement", "K21"): 0.058,
    (6.0, "support", "K16"): 0.097, (6.0, "movement", "K16"): 0.156,
    (6.0, "movement", "S24"): 0.243,
}
#: Share of models with exactly one unique pattern the paper stays below.
PAPER_ONE_PATTERN = 0.2
#: Relative distance from the authors' minimum duration still counted as consistent.
MIN_TOLERANCE = 0.2


@dataclass(frozen=True)
class Row:
    """One finding: the paper's statement, ours with its interval, and a verdict."""

    finding: str
    paper: str
    ours: str
    interval: str
    verdict: str


# -- intervals -------------------------------------------------------------------------
def wilson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval of a share ``k / n`` (NaN, NaN for ``n`` = 0)."""
    if n <= 0:
        return (np.nan, np.nan)
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence,
                                                       method="wilson")
    return (float(ci.low), float(ci.high))


def bootstrap_models(n_models: int, statistic: Callable[[np.ndarray], float], *,
                     confidence: float = CONFIDENCE, n_resamples: int = N_RESAMPLES,
                     seed: int = 0) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic(model indices)``, resampling models.

    ``statistic`` gets an integer array of model indices (with repeats) and pools those
    models' data. Fewer than two models, or a statistic that does not vary: the
    interval is that value (or NaN). A resample whose models have no data at all (the
    statistic is NaN, e.g. a pattern that only some models ever show) is left out:
    the interval is then conditional on a resample having data, and NaN when fewer
    than half of the resamples have any.
    """
    if n_models < 2:
        value = statistic(np.arange(n_models)) if n_models else np.nan
        return (value, value)

    def stat(idx: np.ndarray) -> float:
        return float(statistic(np.asarray(idx, dtype=int)))

    with warnings.catch_warnings():  # a constant or partly-NaN distribution is handled below
        warnings.simplefilter("ignore")
        res = stats.bootstrap((np.arange(n_models),), stat, vectorized=False, paired=False,
                              n_resamples=n_resamples, confidence_level=confidence,
                              method="percentile", rng=np.random.default_rng(seed))
    values = np.asarray(res.bootstrap_distribution, dtype=float)
    finite = values[np.isfinite(values)]
    if finite.size < values.size / 2:
        return (np.nan, np.nan)
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(finite, [tail, 100.0 - tail])
    return (float(low), float(high))


def pooled_statistic(values: Sequence[np.ndarray],
                     reduce: Callable[[np.ndarray], Any]) -> Callable[[np.ndarray], float]:
    """A :func:`bootstrap_models` statistic: ``reduce`` of the chosen models' values.

    ``values`` holds one array per model; models without values are skipped, and NaN
    comes back when every chosen model has none.
    """
    def statistic(idx: np.ndarray) -> float:
        chosen = [values[i] for i in idx if len(values[i])]
        return float(reduce(np.concatenate(chosen))) if chosen else float("nan")
    return statistic


def pooled_interval(values: Sequence[np.ndarray], reduce: Callable[[np.ndarray], Any]
                    ) -> tuple[float, float] | None:
    """:func:`bootstrap_models` of :func:`pooled_statistic`; None if under two models have values.

    Resampling models says nothing when one model holds every value: each resample with
    data is that model again, and the "interval" would be its own value.
    """
    if sum(1 for v in values if len(v)) < 2:
        return None
    return bootstrap_models(len(values), pooled_statistic(values, reduce))


#: What an interval row says where :func:`pooled_interval` has none.
ONE_MODEL = "none over models (one model rolled)"


def _pct(x: float) -> str:
    return "n/a" if pd.isna(x) else f"{100 * x:.0f} %"


def _range(low: float, high: float, fmt: Callable[[float], str]) -> str:
    return "n/a" if pd.isna(low) or pd.isna(high) else f"{fmt(low)}-{fmt(high)}"


def _ms(x: float) -> str:
    return "n/a" if pd.isna(x) else f"{1000 * x:.0f}"


# -- the study's models ----------------------------------------------------------------
def _main_runs(tables: Tables) -> pd.DataFrame:
    """Done runs of the main matched conditions of the paper's task."""
    runs = paper_task(tables["runs"])
    runs = runs[(runs["status"] == "done")
                & (runs["train_body_age"] == runs["train_actuation_age"])]
    return runs.sort_values(["train_body_age", "seed"])


def _ages(tables: Tables) -> list[float]:
    return sorted(_main_runs(tables)["train_body_age"].unique())


def _matched_success(tables: Tables) -> pd.DataFrame:
    ep = tables["episodes"]
    return ep[ep["matched"] & ep["success_set"] & ep["success"].astype(bool)]


# -- rows ------------------------------------------------------------------------------
def success_rows(tables: Tables) -> list[Row]:
    """Share of successful models per age, Wilson intervals."""
    runs = _main_runs(tables)
    rows = []
    for age, sub in runs.groupby("train_body_age"):
        k, n = int(sub["successful_model"].fillna(False).astype(bool).sum()), len(sub)
        low, high = wilson(k, n)
        if age == 1.0:
            paper, verdict = ("a fraction of the 1-month models roll",
                              "consistent" if k > 0 else "not reproduced")
        elif age == 9.0:
            paper = "94 % of the 9-month models (alpha 0.02, 36 models)"
            verdict = ("consistent" if high >= 0.94 and low <= 0.94 else
                       "not reproduced" if high < 0.94 else "higher")
        else:
            paper, verdict = "rises with age (figure values not published)", "see trend"
        # Whether more seeds change the share: the first half of the seeds alone.
        half = sub.nsmallest(max(1, n // 2), "seed")
        k_half = int(half["successful_model"].fillna(False).astype(bool).sum())
        ours = f"{k}/{n} ({_pct(k / n)})"
        if n >= 4:
            ours += f"; first {len(half)} seeds {k_half}/{len(half)}"
        episodes = (f"{int(sub['n_episodes'].max())} episodes"
                    if "n_episodes" in sub and sub["n_episodes"].notna().any()
                    else "the evaluation episodes")
        rows.append(Row(f"successful models (>= 75 % of {episodes}), {age:g} mo", paper,
                        ours, _range(low, high, _pct), verdict))
    return rows


def duration_rows(tables: Tables) -> list[Row]:
    """Times to side-lying and to full roll per age: median, IQR, minimum."""
    ep = _matched_success(tables)
    runs = _main_runs(tables)
    rows = []
    for age, sub in runs.groupby("train_body_age"):
        models = list(sub["run"])
        rolled = ep[ep["run"].isin(models)]
        if rolled.empty:
            rows.append(Row(f"time to side-lying / full roll, {age:g} mo",
                            f"minimum {PAPER_MIN_MS.get(age, np.nan):.0f} ms", "no rolls",
                            "n/a", "no data"))
            continue
        parts, intervals = [], []
        for col, label in (("t_side_lying", "side-lying"), ("t_success", "full roll")):
            if col not in rolled:
                continue
            values = [rolled.loc[rolled["run"] == m, col].dropna().to_numpy() for m in models]
            pooled = np.concatenate(values)
            q1, med, q3 = np.percentile(pooled, [25, 50, 75])
            rolling = sum(1 for v in values if len(v))
            parts.append(f"{label}: median {_ms(med)} ms (IQR {_ms(q1)}-{_ms(q3)}), "
                         f"min {_ms(pooled.min())} ms, {len(pooled)} rolls of {rolling} "
                         f"model{'s' if rolling != 1 else ''}")
            interval = pooled_interval(values, np.median)
            intervals.append(f"median {label}: {ONE_MODEL}" if interval is None
                             else f"median {label} {_range(*interval, _ms)} ms")
        full_min = float(rolled["t_success"].min()) if "t_success" in rolled else np.nan
        paper_min = PAPER_MIN_MS.get(age, np.nan)
        diff = 1000 * full_min - paper_min
        verdict = ("no data" if pd.isna(diff) else "consistent"
                   if abs(diff) <= MIN_TOLERANCE * paper_min
                   else f"{'slower' if diff > 0 else 'faster'} by {abs(diff):.0f} ms")
        rows.append(Row(f"time to side-lying / full roll, {age:g} mo",
                        f"minimum {paper_min:.0f} ms (authors' plot; probably full roll)",
                        "; ".join(parts), "; ".join(intervals),
                        f"{verdict} (full-roll minimum vs the authors')"))
    return rows


def velocity_rows(tables: Tables) -> list[Row]:
    """Normalised TR/CA/CL velocities per age (mean over rolls; bootstrap over models)."""
    ep = tables["episodes"]
    pattern = ep[ep["pattern_set"] & ep["included"].astype(bool)]
    rows = []
    for age, sub in _main_runs(tables).groupby("train_body_age"):
        models = list(sub["run"])
        rolls = pattern[pattern["run"].isin(models)]
        paper = PAPER_VELOCITY.get(age)
        if rolls.empty or paper is None:
            continue
        ours, intervals, inside, tested = [], [], 0, 0
        for limb, (p_mean, _sd) in paper.items():
            values = [rolls.loc[rolls["run"] == m, f"v_{limb}"].dropna().to_numpy()
                      for m in models]
            pooled = np.concatenate(values)
            if not len(pooled):
                continue
            ours.append(f"{limb} {pooled.mean():.2f} ({pooled.mean() - p_mean:+.2f})")
            interval = pooled_interval(values, np.mean)
            if interval is None:
                intervals.append(f"{limb}: {ONE_MODEL}")
                continue
            low, high = interval
            intervals.append(f"{limb} {low:.2f}-{high:.2f}")
            inside += int(low <= p_mean <= high)
            tested += 1
        verdict = (f"{inside}/{tested} paper means inside our interval" if tested
                   else "no interval (one model rolled)" if ours else "no data")
        rows.append(Row(f"normalised velocity (1/s; ours minus paper in brackets), "
                        f"{age:g} mo ({pattern_actions(tables)} actions)",
                        ", ".join(f"{k} {m:.2f} ± {s:.2f}" for k, (m, s) in paper.items()),
                        ", ".join(ours) or "n/a", ", ".join(intervals) or "n/a", verdict))
    return rows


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


def grid_row(tables: Tables) -> Row | None:
    """Body vs actuation age (Fig. 3) as one statistic with a bootstrap interval."""
    grid = tables["grid"]
    grid = grid[grid["run"].isin(_main_runs(tables)["run"])]
    effects = grid_effects(grid)
    if effects.empty:
        return None
    d = effects["difference"].to_numpy()
    low, high = bootstrap_models(len(d), lambda idx: float(d[idx].mean()))
    verdict = ("consistent" if low > 0 else "not reproduced" if high < 0 else "undecided")
    return Row("actuation age vs body age on success (cross-embodiment grid): mean over "
               "models of "
               "(actuation effect - body effect), episode success, oldest minus youngest",
               "actuation age matters more than body size (> 0)",
               f"{d.mean():+.2f} (actuation {effects['actuation_effect'].mean():+.2f}, body "
               f"{effects['body_effect'].mean():+.2f}; {len(d)} models)",
               f"{low:+.2f} to {high:+.2f}", verdict)


def _model_counts(rolls: pd.DataFrame, models: Sequence[str], kind: str) -> np.ndarray:
    from infantroll.analysis.summaries import pattern_counts

    return np.array([pattern_counts(rolls.loc[rolls["run"] == m, kind], kind,
                                    drop_other=True).to_numpy() for m in models], dtype=float)


def jsd_rows(tables: Tables, assignment: str = "corrected") -> list[Row]:
    """Pooled support and movement patterns vs K16/K21/S24 (nats, bits; model bootstrap).

    For each age-matched pair and each way of choosing actions in the pattern episodes.
    """
    from infantroll.analysis.divergence import jensen_shannon
    from infantroll.analysis.reference import real_infant_distribution, reference_sets

    ep = tables["episodes"]
    runs = _main_runs(tables)
    groups = infant_groups(tables["conditions"])
    out = []
    for infant_group, condition in groups.items():
        models = list(runs.loc[runs["condition"] == condition, "run"])
        age = float(runs.loc[runs["condition"] == condition, "train_body_age"].iloc[0]) \
            if models else np.nan
        for actions in sorted(set(ep["actions"].dropna()) if "actions" in ep else {"-"}):
            rolls = ep[ep["matched"] & ep["run"].isin(models) & ep["included"].astype(bool)
                       & (ep["episode"] < _pattern_episodes(tables))
                       & (ep.get("actions", "deterministic") == actions)]
            if rolls.empty:
                continue
            for study, group, kind in reference_sets(assignment):
                if group != infant_group:
                    continue
                ref = real_infant_distribution(study, group, kind,
                                               assignment=assignment).to_numpy()
                counts = _model_counts(rolls, models, kind)

                def jsd(idx: np.ndarray, c: np.ndarray = counts,
                        r: np.ndarray = ref) -> float:
                    pooled = c[idx].sum(axis=0)
                    return jensen_shannon(pooled, r, np.e) if pooled.sum() else np.nan

                n_rolls = int(counts.sum())
                value = jsd(np.arange(len(models)))
                low, high = bootstrap_models(len(models), jsd)
                paper = PAPER_JSD_NATS.get((age, kind, study))
                verdict = ("consistent" if high < PAPER_JSD_LIMIT_NATS else
                           "not reproduced" if low >= PAPER_JSD_LIMIT_NATS else "undecided")
                out.append(Row(
                    f"JSD {kind}, MIMo {age:g} mo vs {study} {group} ({actions} actions)",
                    f"< {PAPER_JSD_LIMIT_NATS} nats"
                    + (f"; authors' pooled models {paper:.3f} nats" if paper else ""),
                    f"{value:.3f} nats = {value / np.log(2):.3f} bits ({len(models)} models, "
                    f"{n_rolls} rolls)",
                    f"{low:.3f}-{high:.3f} nats = {low / np.log(2):.3f}-"
                    f"{high / np.log(2):.3f} bits" if np.isfinite(low) else
                    "not computable (too few models with such rolls)", verdict))
    return out


def _pattern_episodes(tables: Tables) -> int:
    """Pattern episodes per model (the largest episode index of the pattern set + 1)."""
    ep = tables["episodes"]
    sel = ep.loc[ep["pattern_set"], "episode"]
    return int(sel.max()) + 1 if len(sel) else 0


def unique_pattern_rows(tables: Tables) -> list[Row]:
    """Distribution of unique movement patterns per model (6 and 9 mo) and the share with one."""
    runs = _main_runs(tables)
    groups = list(infant_groups(tables["conditions"]).values())
    sub = runs[runs["condition"].isin(groups) & (runs["n_included"].fillna(0) > 0)]
    if sub.empty:
        return []
    rows = []
    for kind, col in (("movement", "n_unique_movement"), ("support", "n_unique_support"),
                      ("support+movement", "n_unique_patterns")):
        counts = sub[col].astype(int).value_counts().sort_index()
        k, n = int((sub[col] == 1).sum()), len(sub)
        low, high = wilson(k, n)
        verdict = ("consistent" if high < PAPER_ONE_PATTERN else
                   "not reproduced" if low >= PAPER_ONE_PATTERN else
                   "consistent (interval reaches 20 %)" if k / n < PAPER_ONE_PATTERN
                   else "undecided")
        rows.append(Row(f"models with exactly one unique {kind} pattern (6 and 9 mo, "
                        f"{pattern_actions(tables)} actions)",
                        "fewer than 20 % of models",
                        f"{k}/{n} ({_pct(k / n)}); models by number of patterns: "
                        + ", ".join(f"{i}: {c}" for i, c in counts.items()),
                        _range(low, high, _pct), verdict))
    return rows


def laterality_row(tables: Tables) -> Row | None:
    """Share of models that roll to one side only (|LI| = 1)."""
    runs = _main_runs(tables)
    runs = runs[runs["laterality_index"].notna()]
    if runs.empty:
        return None
    k, n = int(np.isclose(runs["laterality_index"].abs(), 1.0).sum()), len(runs)
    low, high = wilson(k, n)
    return Row("models with absolute laterality index 1 (rolled evaluation episodes)",
               "every model", f"{k}/{n} ({_pct(k / n)})", _range(low, high, _pct),
               "consistent" if k == n else "not reproduced")


def rho_rows(tables: Tables) -> list[Row]:
    """How far the models get: best rho of their training and evaluation, per age."""
    runs = _main_runs(tables)
    curves = tables["learning_curves"]
    ep = tables["episodes"]
    rows = []
    for age, sub in runs.groupby("train_body_age"):
        models = list(sub["run"])
        train = (curves[curves["run"].isin(models)].groupby("run")["recent_rho_max"].max()
                 if "recent_rho_max" in curves else pd.Series(dtype=float))
        evals = ep[ep["matched"] & ep["success_set"] & ep["run"].isin(models)]
        best = evals.groupby("run")["rho_max"].max() if "rho_max" in evals else train
        if best.empty:
            continue
        v = best.to_numpy()
        low, high = bootstrap_models(len(v), pooled_statistic([np.array([x]) for x in v],
                                                              np.median))
        side = int((best >= 0.5).sum())
        rows.append(Row(f"best rho per model, {age:g} mo (0.5 side-lying, 0.95 prone)",
                        "not reported",
                        f"median {np.median(v):.2f} (training {train.median():.2f}); "
                        f"{side}/{len(v)} models reach side-lying", _range(
                            low, high, lambda x: f"{x:.2f}"), "-"))
    return rows


#: Ages at which MIMo v2 reports the milestones (months; the issue's reading of it).
MIMO_V2_MILESTONES: Mapping[str, float] = {"head lift": 2.0, "leg lift": 4.0}


def milestone_rows(ages: Sequence[float]) -> list[Row]:
    """The strength milestones of ``infantroll body --validate`` at each study age.

    A property of the installed body model (not of the results), stated here because
    it bears on why young bodies roll or not.
    """
    from infantroll.body.validate import LIFT_CLEARANCE_M, lifts

    rows = []
    for age in ages:
        clearance = lifts(float(age))
        parts, verdicts = [], []
        for name, expected in MIMO_V2_MILESTONES.items():
            done = clearance[name] >= LIFT_CLEARANCE_M
            parts.append(f"{name} {'yes' if done else 'no'} "
                         f"({1000 * clearance[name]:.0f} mm clearance)")
            if done != (age >= expected):
                verdicts.append(f"{name} {'earlier than' if done else 'missing unlike'} "
                                "MIMo v2")
        rows.append(Row(f"strength milestones of the body model, {age:g} mo "
                        f"(`body --validate` procedure)",
                        ", ".join(f"{k} from about {v:g} mo" for k, v in
                                  MIMO_V2_MILESTONES.items()) + " (MIMo v2)",
                        "; ".join(parts), f"threshold {1000 * LIFT_CLEARANCE_M:.0f} mm",
                        ", ".join(verdicts) or "as MIMo v2"))
    return rows


def all_rows(tables: Tables) -> list[Row]:
    """Every row of the findings table, in the paper's order."""
    rows = [*success_rows(tables), *duration_rows(tables), *velocity_rows(tables)]
    rows += [r for r in (grid_row(tables),) if r is not None]
    rows += [*jsd_rows(tables), *unique_pattern_rows(tables)]
    rows += [r for r in (laterality_row(tables),) if r is not None]
    return rows + rho_rows(tables)


# -- the document ----------------------------------------------------------------------
def _overview(doc: Document, spec: ExperimentSpec, tables: Tables, source: str,
              command: str) -> None:
    runs = tables["runs"]
    main = _main_runs(tables)
    per_age = ", ".join(f"{a:g} mo {int((main['train_body_age'] == a).sum())}"
                        for a in _ages(tables))
    plan = spec.evaluation
    pattern_ages = (", ".join(f"{a:g}" for a in plan.pattern_ages) + " months"
                    if plan.pattern_ages else "every age")
    doc.add(Paragraph(f"Generated by `{command}` from the compact results in {source}; "
                      "do not edit by hand (docs/results.md says how to rerun or extend "
                      "the study)."),
            Heading("Study"), Bullets((
                f"study {spec.name!r}: {spec.timesteps:,} timesteps per model, PPO "
                f"preset(s) {', '.join(sorted({c.preset for c in spec.all_conditions()}))}",
                f"models done: {per_age} ({int((runs['status'] == 'done').sum())} of "
                f"{len(runs)} planned runs)",
                f"evaluation: {plan.episodes} episodes per model and embodiment "
                f"({plan.embodiments}, ages {', '.join(f'{a:g}' for a in plan.grid_ages)}); "
                f"{plan.analysed_episodes} pattern episodes ({plan.actions} actions) at "
                f"{pattern_ages}; "
                f"single model {plan.single_model or '-'} seed {plan.single_model_seed} "
                f"with {plan.single_model_episodes} episodes",
            )))
    jobs = tables["jobs"]
    if "trainer" in jobs:
        made = jobs.loc[jobs["status"] == "done", "trainer"].fillna("plain").value_counts()
        doc.add(Paragraph("Trainer: " + ", ".join(
            f"{n} model{'s' if n != 1 else ''} as {'plain runs' if t == 'plain' else t}"
            for t, n in made.items()) + " (each run's meta.json records it)."
            + (" How cohort-trained `paper` models learn against plain runs: "
               "docs/cohort.md (the learning check)."
               if any(str(t).startswith("cohort") for t in made.index) else "")
            if not made.empty else "Trainer: no finished runs yet."))
    caveat = preset_caveat({c.preset for c in spec.all_conditions()})
    doc.add(Paragraph(caveat or "Trained with the paper's own PPO settings (preset "
                      "`paper`: SB3 defaults, lr 3e-4)."))


def _cost(doc: Document, cost: StudyCost) -> None:
    doc.add(Heading("Cost"))
    if not cost.runs:
        doc.add(Paragraph("No finished runs yet."))
        return
    doc.add(Paragraph(cost.describe()))
    doc.table(("cores", "wall time (projected)"),
              [(n, f"{cost.projected_wall_s(n) / 3600:.1f} h") for n in (1, 2, 16, 64, 256)])


def reproduction_document(spec: ExperimentSpec, tables: Tables, *,
                          source: str = "results/reproduction/",
                          command: str = COMMAND, milestones: bool = True) -> Document:
    """The reproduction document (rows of :func:`all_rows`, claims, cost).

    ``command`` is the one named at its top, the one that regenerates it.
    """
    doc = Document(f"Reproduction of the paper's findings: {spec.name}")
    _overview(doc, spec, tables, source, command)
    doc.add(Heading("Findings with 95 % intervals"),
            Paragraph("Intervals: Wilson for shares of models; percentile bootstrap over "
                      f"models ({N_RESAMPLES} resamples; one whose models have no data for "
                      "the statistic is left out) for medians, means, JSDs and the "
                      "grid statistic. JSDs are in nats (the authors' natural log, so the "
                      f"paper's {PAPER_JSD_LIMIT_NATS} applies) and bits; K16 movement rows "
                      "in the corrected assignment. Durations: successful episodes of the "
                      f"{spec.evaluation.episodes} deterministic ones at the trained "
                      "embodiment; side-lying at rho "
                      ">= 0.5, full roll at rho >= 0.95."))
    doc.table(("finding", "paper", "this study", "95 % interval", "verdict"),
              [(r.finding, r.paper, r.ours, r.interval, r.verdict) for r in all_rows(tables)])
    doc.add(Heading("The paper's qualitative claims"))
    doc.table(("fig.", "claim", "paper", "this study", "verdict"),
              [(f.figure, f.claim, f.paper, f.ours, f.verdict) for f in findings(tables)])
    if milestones and _ages(tables):
        doc.add(Heading("Young bodies: what the body model can lift"),
                Paragraph("Computed from the installed body model when this document was "
                          "generated (versions.json names the versions the runs used); "
                          "together with the best rho per model above it bears on why "
                          "young bodies roll or not."))
        doc.table(("finding", "reference", "this body", "", "verdict"),
                  [(r.finding, r.paper, r.ours, r.interval, r.verdict)
                   for r in milestone_rows(_ages(tables))])
    _cost(doc, study_cost(tables["jobs"]))
    doc.add(Heading("Not covered here"), Bullets((
        "the hyperparameter sweep (Fig. 7) and the actuation profiles (Fig. 6b): "
        "`infantroll report` on the same folder draws every figure",
    )))
    return doc



def write_reproduction(path: str | Path, markdown: str | Path) -> Path:
    """Write the reproduction document of a results (or experiment) folder as Markdown.

    Returns
    -------
    pathlib.Path
        ``markdown``.

    Raises
    ------
    FileNotFoundError
        If ``path`` is neither a results nor an experiment folder.
    """
    from infantroll.atomic import atomic_write_text
    from infantroll.experiments.results import load_results
    from infantroll.report.study import results_of

    results = results_of(path)
    spec, tables = load_results(results)
    markdown = Path(markdown)
    try:
        source = f"{results.relative_to(Path.cwd().resolve())}/"
    except ValueError:
        source = f"{results}/"
    command = f"infantroll report {source.rstrip('/')} --markdown {markdown}"
    atomic_write_text(markdown, reproduction_document(spec, tables, source=source,
                                                      command=command).markdown())
    return markdown
