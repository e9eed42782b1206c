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

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from infantroll.analysis.reference import paper_numbers
from infantroll.experiments.costs import StudyCost, study_cost
from infantroll.experiments.spec import ExperimentSpec
from infantroll.report.claims import findings, rule_model
from infantroll.report.document import (
    Bullets,
    Document,
    Heading,
    Paragraph,
    report_command,
    shown_folder,
)
from infantroll.report.document import percent as _pct
from infantroll.report.document import span as _range
from infantroll.report.intervals import (
    CONFIDENCE,
    N_RESAMPLES,
    bootstrap_models,
    pooled_interval,
    pooled_statistic,
    wilson,
)
from infantroll.report.measures import (
    PAPER_JSD_LIMIT_NATS,
    PAPER_ONE_PATTERN,
    AgeTrend,
    action_modes,
    describe_trend,
    duration_rolls,
    duration_trend,
    grid_effects,
    jsd_pairs,
    laterality,
    main_grid_effects,
    main_runs,
    mode_episodes,
    pattern_rolls,
    success_pairs,
    success_trend,
    unique_patterns,
    velocity_trend,
)
from infantroll.report.reading_sections import (
    MeasuredReadings,
    load_measured_readings,
    readings_sections,
)
from infantroll.report.strength import lift_section
from infantroll.report.study import preset_caveat
from infantroll.report.sweep import SweepResults, sweep_beside, sweep_section
from infantroll.report.verdicts import (
    verdict_from_interval,
    verdict_within_tolerance,
)

__all__ = ["CONFIDENCE", "N_RESAMPLES", "Row", "all_rows", "bootstrap_models",
           "duration_rows", "grid_effects", "grid_row", "pooled_interval",
           "pooled_statistic", "reproduction_document", "success_rows", "velocity_rows",
           "wilson", "write_reproduction"]

Tables = Mapping[str, pd.DataFrame]
#: The command that regenerates the committed document.
COMMAND = "infantroll report results/reproduction --markdown docs/reproduction.md"
#: The paper's numbers (``data/paper/paper.toml``, the one place they are written).
PAPER = paper_numbers()
#: Normalised velocities (1/s, mean and SD) of TR, CA, CL per age: the authors' figure
#: data (their plotting script for the ICDL figure).
PAPER_VELOCITY: Mapping[float, Mapping[str, tuple[float, float]]] = PAPER.velocity
#: Minimum roll duration per age, hard-coded in the authors' bar-chart script (ms).
#: Which time it is (side-lying or full roll) their code does not record
#: (docs/reference.md#authors-figure-data); the paper defines duration as the time to
#: side-lying, so that is what the rows compare it with.
PAPER_MIN_MS: Mapping[float, float] = PAPER.min_duration_ms
#: Pooled JSDs (nats) of the authors' models, from their hard-coded pattern percentages
#: (final analysis settings): (age, kind, study) -> JSD.
PAPER_JSD_NATS: Mapping[tuple[float, str, str], float] = PAPER.pooled_jsd_nats
#: Relative distance from the authors' minimum duration still counted as consistent
#: (:func:`~infantroll.report.verdicts.verdict_within_tolerance`: a minimum over rolls
#: has no useful bootstrap interval).
MIN_TOLERANCE = 0.2
#: The paper's share of successful 9-month models (34 of 36).
PAPER_NINE_MONTH_SHARE = PAPER.nine_month_share


@dataclass(frozen=True)
class Row:
    """One finding: the paper's statement, ours with its interval, and a verdict."""

    finding: str
    paper: str
    ours: str
    interval: str
    verdict: str


#: What an interval row says where :func:`pooled_interval` has none.
ONE_MODEL = "none over models (one model rolled)"


def _ms(x: float) -> str:
    return "n/a" if pd.isna(x) else f"{1000 * x:.0f}"


# -- the study's models ----------------------------------------------------------------
_main_runs = main_runs


def _ages(tables: Tables) -> list[float]:
    return sorted(main_runs(tables)["train_body_age"].unique())


# -- rows ------------------------------------------------------------------------------
def success_rows(tables: Tables) -> list[Row]:
    """Share of successful models per age, Wilson intervals."""
    runs = main_runs(tables)
    rows = []
    for age, sub in runs.groupby("train_body_age"):
        k, n = int(sub["successful_model"].fillna(False).astype(bool).sum()), len(sub)
        low, high = wilson(k, n)
        if age == 1.0:
            paper = "a fraction of the 1-month models roll (share > 0)"
            verdict = verdict_from_interval(low, high, above=0.0)
        elif age == 9.0:
            paper = (f"{100 * PAPER.nine_month_share:.0f} % of the 9-month models (alpha "
                     f"{PAPER.selected_alpha:g}, {PAPER.nine_month_models} models)")
            verdict = verdict_from_interval(low, high, value=PAPER_NINE_MONTH_SHARE)
        else:
            paper, verdict = "rises with age (figure values not published)", "see trend"
        # Whether more seeds change the share: the first half of the seeds alone.
        half = sub.nsmallest(max(1, n // 2), "seed")
        k_half = int(half["successful_model"].fillna(False).astype(bool).sum())
        ours = f"{k}/{n} ({_pct(k / n)})"
        by_trainer = _success_by_trainer(tables, sub)
        if by_trainer:
            ours += f"; {by_trainer}"
        elif n >= 4:
            ours += f"; first {len(half)} seeds {k_half}/{len(half)}"
        episodes = (f"{int(sub['n_episodes'].max())} episodes"
                    if "n_episodes" in sub and sub["n_episodes"].notna().any()
                    else "the evaluation episodes")
        rows.append(Row(f"successful models (>= 75 % of {episodes}), {age:g} mo", paper,
                        ours, _range(low, high, _pct), verdict))
    return rows


def _success_by_trainer(tables: Tables, runs: pd.DataFrame) -> str:
    """Successful models per trainer record (e.g. two sittings' cohorts), or "" if one.

    Seeds added later were trained in other cohorts (another cohort size, and the
    trainer's code and CPU of their sitting; docs/reproduction-plan.md), so the share is
    given per trainer as well as pooled.
    """
    jobs = tables.get("jobs")
    if jobs is None or "trainer" not in jobs or runs.empty:
        return ""
    trainer = runs["run"].map(jobs.set_index("run")["trainer"]).fillna("plain")
    if trainer.nunique() < 2:
        return ""
    parts = []
    for name, group in runs.groupby(trainer, sort=False):
        k = int(group["successful_model"].fillna(False).astype(bool).sum())
        seeds = group["seed"].astype(int)
        parts.append(f"{name} (seeds {seeds.min()}-{seeds.max()}) {k}/{len(group)}")
    return "by trainer: " + ", ".join(parts)


def success_contrast_rows(tables: Tables) -> list[Row]:
    """Success between ages: the trend test and Fisher's test between neighbouring ages.

    Each row states the smallest difference its test detects with 80 % power at the
    study's numbers of models, so that an undecided verdict says how large a difference
    it leaves open.
    """
    trend = success_trend(tables)
    contrasts = ([trend] if trend is not None else []) + success_pairs(tables)
    return [Row(f"successful models rise with age: {c.label}",
                "rises with age (Fig. 2a)",
                f"p = {c.p_value:.2g}, {'rising' if c.rising else 'not rising'}",
                f"detectable at 80 % power (alpha 0.05): {c.detectable}", c.verdict)
            for c in contrasts]


def _min_verdict(ours_s: float, paper_ms: float) -> str:
    verdict = verdict_within_tolerance(1000 * ours_s, paper_ms, MIN_TOLERANCE)
    diff = 1000 * ours_s - paper_ms
    return f"{verdict} ({diff:+.0f} ms, {100 * diff / paper_ms:+.0f} %)"


def duration_rows(tables: Tables) -> list[Row]:
    """Times to side-lying and to full roll per age: median, IQR, minimum.

    The verdict compares the authors' minimum with our side-lying minimum (the paper's
    definition of duration) within :data:`MIN_TOLERANCE`; the full-roll minimum is
    compared beside it, labelled.
    """
    ep = duration_rolls(tables)
    rows = []
    for age, sub in main_runs(tables).groupby("train_body_age"):
        models = list(sub["run"])
        rolled = ep[ep["run"].isin(models)]
        paper_min = PAPER_MIN_MS.get(age, np.nan)
        finding = f"time to side-lying / full roll, {age:g} mo"
        paper = (f"minimum {paper_min:.0f} ms (authors' figure script; side-lying or full "
                 "roll not recorded, note below)")
        if rolled.empty:
            rows.append(Row(finding, paper, "no rolls", "n/a", "no data"))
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
        sampled = mode_episodes(tables, "sampled")
        sampled = sampled[sampled["run"].isin(models) & sampled["success"].astype(bool)]
        if not sampled.empty:
            parts.append(f"sampled actions: side-lying min {_ms(sampled['t_side_lying'].min())}"
                         f" ms, full roll min {_ms(sampled['t_success'].min())} ms "
                         f"({len(sampled)} rolls)")
        verdict = (f"side-lying (the paper's definition): "
                   f"{_min_verdict(rolled['t_side_lying'].min(), paper_min)}")
        if "t_success" in rolled:
            verdict += f"; full roll: {_min_verdict(rolled['t_success'].min(), paper_min)}"
        rows.append(Row(finding, paper, "; ".join(parts), "; ".join(intervals), verdict))
    return rows


def _trend_row(finding: str, paper: str, t: AgeTrend, unit: str) -> Row:
    interval = ("n/a" if t.trend is None else
                f"slope {t.trend.low:+.3g} to {t.trend.high:+.3g} {unit}/month")
    return Row(finding, paper, describe_trend(t, unit, "{:.3f} s" if unit == "s" else "{:.2f}"),
               interval, t.verdict)


def velocity_rows(tables: Tables) -> list[Row]:
    """Normalised TR/CA/CL velocities per age and action mode (bootstrap over models).

    Each limb's verdict: the paper's mean inside our 95 % interval or not.
    """
    rows = []
    for actions in action_modes(tables):
        rolls_all = pattern_rolls(tables, actions)
        for age, sub in main_runs(tables).groupby("train_body_age"):
            models = list(sub["run"])
            rolls = rolls_all[rolls_all["run"].isin(models)]
            paper = PAPER_VELOCITY.get(age)
            if rolls.empty or paper is None:
                continue
            ours, intervals, verdicts = [], [], []
            for limb, (p_mean, _sd) in paper.items():
                values = [rolls.loc[rolls["run"] == m, f"v_{limb}"].dropna().to_numpy()
                          for m in models]
                pooled = np.concatenate(values)
                if not len(pooled):
                    continue
                ours.append(f"{limb} {pooled.mean():.2f} ({pooled.mean() - p_mean:+.2f})")
                interval = pooled_interval(values, np.mean)
                low, high = interval if interval is not None else (np.nan, np.nan)
                intervals.append(f"{limb}: {ONE_MODEL}" if interval is None
                                 else f"{limb} {low:.2f}-{high:.2f}")
                verdicts.append(f"{limb} {verdict_from_interval(low, high, value=p_mean)}")
            rows.append(Row(f"normalised velocity (1/s; ours minus paper in brackets), "
                            f"{age:g} mo ({actions} actions)",
                            ", ".join(f"{k} {m:.2f} ± {s:.2f}" for k, (m, s) in paper.items()),
                            ", ".join(ours) or "n/a", ", ".join(intervals) or "n/a",
                            ", ".join(verdicts) or "no data"))
    return rows


def trend_rows(tables: Tables) -> list[Row]:
    """Fig. 2b and 2c as trends over every age at which models roll (models as units)."""
    rows = [_trend_row("median time to side-lying falls with age (per-model medians; "
                       "deterministic actions)", "older bodies roll faster (Fig. 2b)",
                       duration_trend(tables), "s")]
    paper = ", ".join(f"{a:g} mo {v['TR'][0]:.2f}" for a, v in PAPER_VELOCITY.items())
    for actions in action_modes(tables):
        t = velocity_trend(tables, actions)
        if t.per_age.empty:
            continue
        rows.append(_trend_row(f"normalised TR velocity rises with age (per-model means; "
                               f"{actions} actions)", f"rises with age: {paper}", t, "1/s"))
    return rows


def grid_row(tables: Tables) -> Row | None:
    """Body vs actuation age (Fig. 3) as one statistic with a bootstrap interval."""
    effects = main_grid_effects(tables)
    if effects.empty:
        return None
    d = effects["difference"].to_numpy()
    low, high = bootstrap_models(len(d), lambda idx: float(d[idx].mean()))
    return Row("actuation age vs body age on success (cross-embodiment grid): mean over "
               "models of "
               "(actuation effect - body effect), episode success, oldest minus youngest",
               "actuation age matters more than body size (> 0)",
               f"{d.mean():+.2f} (actuation {effects['actuation_effect'].mean():+.2f}, body "
               f"{effects['body_effect'].mean():+.2f}; {len(d)} models)",
               f"{low:+.2f} to {high:+.2f}", verdict_from_interval(low, high, above=0.0))


def jsd_rows(tables: Tables, assignment: str = "corrected") -> list[Row]:
    """Pooled support and movement patterns vs K16/K21/S24 (nats, bits; model bootstrap).

    For each age-matched pair and each way of choosing actions in the pattern episodes.
    """
    out = []
    for j in jsd_pairs(tables, assignment):
        paper = PAPER_JSD_NATS.get((j.age, j.kind, j.study))
        out.append(Row(
            f"JSD {j.kind}, MIMo {j.age:g} mo vs {j.study} {j.group} ({j.actions} actions)",
            f"< {PAPER_JSD_LIMIT_NATS} nats"
            + (f"; authors' pooled models {paper:.3f} nats" if paper else ""),
            f"{j.value:.3f} nats = {j.value / np.log(2):.3f} bits ({j.n_models} models, "
            f"{j.n_rolls} rolls)",
            f"{j.low:.3f}-{j.high:.3f} nats = {j.low / np.log(2):.3f}-"
            f"{j.high / np.log(2):.3f} bits" if np.isfinite(j.low) else
            "not computable (too few models with such rolls)", j.verdict))
    return out


def _histogram(counts: pd.Series) -> str:
    return ", ".join(f"{i}: {c}" for i, c in counts.value_counts().sort_index().items())


def unique_pattern_rows(tables: Tables) -> list[Row]:
    """Models (6 and 9 mo) with exactly one unique pattern, per kind and action mode.

    ``other`` and ``undetermined`` are no patterns: the share counts A-F only; the row
    gives the count with them as well.
    """
    rows = []
    for actions in action_modes(tables):
        for kind in ("movement", "support", "support+movement"):
            u = unique_patterns(tables, kind, actions)
            if u is None:
                continue
            ours = (f"{u.k}/{u.n} ({_pct(u.k / u.n)}); models by number of patterns: "
                    f"{_histogram(u.named)}")
            if kind != "support":
                with_other = int((u.labels == 1).sum())
                ours += (f"; {u.n_named_rolls} A-F rolls in all, {u.none_named} models "
                         f"with none; counting other and undetermined as patterns: "
                         f"{with_other}/{u.n} with one "
                         f"({_histogram(u.labels)})")
            rows.append(Row(f"models with exactly one unique {kind} pattern (6 and 9 mo, "
                            f"{actions} actions{'; A-F only' if kind != 'support' else ''})",
                            f"fewer than {100 * PAPER_ONE_PATTERN:.0f} % of models",
                            ours, _range(u.low, u.high, _pct), u.verdict))
    return rows


def laterality_rows(tables: Tables) -> list[Row]:
    """Share of models that roll to one side only (|LI| = 1), per action mode."""
    rows = []
    for actions in action_modes(tables):
        lat = laterality(tables, actions)
        if lat is None:
            continue
        both = lat.index[~np.isclose(lat.index.abs(), 1.0)]
        ours = f"{lat.k}/{lat.n} ({_pct(lat.k / lat.n)})"
        if len(both):
            ours += "; " + ", ".join(f"{r} LI {v:+.2f}" for r, v in both.items())
        rows.append(Row(f"models with absolute laterality index 1 (rolled episodes of the "
                        f"first {_mode_span(tables)} at the trained embodiment, {actions} "
                        "actions)", "every model", ours, _range(lat.low, lat.high, _pct),
                        lat.verdict))
    return rows


def _mode_span(tables: Tables) -> str:
    from infantroll.report.measures import pattern_episodes

    n = pattern_episodes(tables)
    return f"{n} episodes" if n else "episodes"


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


def all_rows(tables: Tables) -> list[Row]:
    """Every row of the findings table, in the paper's order."""
    rows = [*success_rows(tables), *success_contrast_rows(tables), *duration_rows(tables),
            *velocity_rows(tables), *trend_rows(tables)]
    rows += [r for r in (grid_row(tables),) if r is not None]
    rows += [*jsd_rows(tables), *unique_pattern_rows(tables), *laterality_rows(tables)]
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
                f"study {spec.name!r}: {spec.total_timesteps:,} timesteps per model, PPO "
                f"preset(s) {', '.join(sorted({c.preset for c in spec.all_conditions()}))}",
                f"models done: {per_age} ({int((runs['status'] == 'done').sum())} of "
                f"{len(runs)} planned runs)",
                f"evaluation: {plan.episodes} episodes per model and embodiment "
                f"({plan.embodiments}, ages {', '.join(f'{a:g}' for a in plan.grid_ages)}); "
                f"{plan.analysed_episodes} pattern episodes ({plan.actions} actions) at "
                f"{pattern_ages}; "
                f"single model {plan.single_model or '-'} seed {plan.single_model_seed} "
                f"with {plan.single_model_episodes} episodes (fixed in advance)"
                + _rule_text(plan.single_model_rule, rule_model(tables)),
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


def _rule_text(rule: str, run: str | None) -> str:
    """The evaluation line's words on Fig. 6's rule (``run``: :func:`rule_model`)."""
    if run is None:
        return ""
    picked = f"{run}, from its pattern episodes" if run else "no successful model"
    return (f"; Fig. 6's verdict model by the rule {rule} (the lowest seed successful at "
            f"the trained embodiment): {picked}")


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
                          command: str = COMMAND, milestones: bool = True,
                          readings: MeasuredReadings | None = None,
                          sweep: SweepResults | None = None) -> Document:
    """The reproduction document (rows of :func:`all_rows`, claims, cost).

    ``command`` is the one named at its top, the one that regenerates it; ``readings``
    the readings re-measured on run folders, None where they were not
    (:func:`~infantroll.report.reading_sections.load_measured_readings`); ``sweep`` the
    sweep study's spec, tables and folder as named, None where it has no results yet.
    """
    doc = Document(f"Reproduction of the paper's findings: {spec.name}")
    _overview(doc, spec, tables, source, command)
    doc.add(Heading("Findings with 95 % intervals"),
            Paragraph("Intervals: Wilson for shares of models; percentile bootstrap over "
                      f"models ({N_RESAMPLES} resamples; one whose models have no data for "
                      "the statistic is left out) for medians, means, JSDs and the "
                      "grid statistic; age trends as the slope over per-model values "
                      "with models resampled within age. JSDs are in nats (the authors' "
                      f"natural log, so the paper's {PAPER_JSD_LIMIT_NATS} applies) and bits; "
                      "K16 movement rows in the corrected assignment. Durations: successful "
                      f"episodes of the {spec.evaluation.episodes} deterministic ones at the "
                      "trained embodiment; side-lying at rho >= 0.5, full roll at rho >= "
                      "0.95. Patterns, velocities and laterality: the first pattern "
                      "episodes of each action mode at the trained embodiment (at 1 and 3 "
                      "months the deterministic evaluation episodes); unique patterns count "
                      "A-F only (`other` and `undetermined` are no patterns)."),
            Paragraph("Verdicts (one rule for both tables, infantroll.report.verdicts): "
                      "a paper value is consistent inside our 95 % interval and not "
                      "reproduced outside it; a paper inequality is consistent if it holds "
                      "for the whole interval, not reproduced if it fails for the whole "
                      "interval, else undecided; a named test (Cochran-Armitage, Fisher) "
                      "is consistent if significant (two-sided p < 0.05) in the paper's "
                      "direction, not reproduced if significant the other way, else "
                      "undecided, and its row states the smallest difference it detects "
                      "with 80 % power (exact binomial enumeration). A claim read in "
                      "several ways (both action modes) is decided only where the readings "
                      "agree. Minimum durations have no useful interval: within "
                      f"{100 * MIN_TOLERANCE:.0f} % of the authors' minimum is consistent."),
            Paragraph("The authors' minimum durations are hard-coded in their bar-chart "
                      "script; their duration script prints the minimum over the "
                      "successful episodes of all an age's models of either the time to "
                      "full roll (its default) or, with `--side_lying`, the time to "
                      "side-lying, with sampled actions, and which of the two gave the "
                      "plotted numbers is not recorded (docs/reference.md#authors-figure-"
                      "data). The paper defines duration as the time to side-lying, so the "
                      "verdict compares our side-lying minimum; the full roll is compared "
                      "beside it, labelled."))
    doc.table(("finding", "paper", "this study", "95 % interval", "verdict"),
              [(r.finding, r.paper, r.ours, r.interval, r.verdict) for r in all_rows(tables)])
    doc.add(Heading("The paper's qualitative claims"))
    doc.table(("fig.", "claim", "paper", "this study", "verdict"),
              [(f.figure, f.claim, f.paper, f.ours, f.verdict) for f in findings(tables)])
    readings_sections(doc, tables, readings)
    if milestones and _ages(tables):
        lift_section(doc, _ages(tables))
    if sweep is not None:
        sweep_section(doc, *sweep)
    _cost(doc, study_cost(tables["jobs"]))
    missing = "the actuation profiles (Fig. 6b)" if sweep is not None else (
        "the hyperparameter sweep (Fig. 7) and the actuation profiles (Fig. 6b)")
    doc.add(Heading("Not covered here"), Bullets((
        f"{missing}: `infantroll report` on the same folder draws every figure",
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
    source = shown_folder(results)
    command = report_command(source, markdown)
    atomic_write_text(markdown, reproduction_document(
        spec, tables, source=source, command=command,
        readings=load_measured_readings(results), sweep=sweep_beside(results)).markdown())
    return markdown
