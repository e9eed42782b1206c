"""The reproduction document's sections on the readings of the movement method.

Every reading side by side (action mode x timing convention, against the authors'
A-F shares) and why rolls fall outside A-F; the tables come from
:mod:`infantroll.report.readings`.
"""

from __future__ import annotations

from collections.abc import Mapping

import pandas as pd

from infantroll.analysis.reference import paper_numbers
from infantroll.report.document import Document, Heading, Paragraph
from infantroll.report.document import percent as _pct
from infantroll.report.document import span as _range
from infantroll.report.measures import action_modes, pattern_rolls
from infantroll.report.readings import (
    CONVENTION_COLUMNS,
    LabelShares,
    breaking_timings,
    closest_reading,
    limb_timing_shares,
    reading_table,
    undetermined_reasons,
    unrecorded_midpoints,
)

Tables = Mapping[str, pd.DataFrame]
PAPER = paper_numbers()

#: Ages whose movement patterns the paper compares with infants.
READING_AGES: tuple[float, ...] = (6.0, 9.0)
_CONVENTION_NAMES: Mapping[str, str] = {"paper": "paper's wording", "code": "authors' code"}


def reading_rolls(tables: Tables) -> pd.DataFrame:
    """Included pattern rolls of both action modes at the ages of :data:`READING_AGES`."""
    rolls = [pattern_rolls(tables, actions) for actions in action_modes(tables)]
    out = pd.concat(rolls) if rolls else pd.DataFrame()
    return out[out["train_body_age"].isin(READING_AGES)] if len(out) else out


def _reading_row(r: LabelShares) -> tuple[str, ...]:
    authors = PAPER.authors_af_share.get(r.age)
    return (f"{r.age:g} mo", r.actions, _CONVENTION_NAMES[r.convention],
            f"{r.n} ({r.n_models})", str(r.n_af), str(r.n_other), str(r.n_undetermined),
            f"{100 * r.af_share:.1f} % ({_range(r.low, r.high, _pct)})",
            f"{100 * r.undetermined_min:.0f}-{100 * r.undetermined_max:.0f} %",
            "-" if authors is None else f"{100 * authors:.0f} %")


def readings_sections(doc: Document, tables: Tables) -> None:
    """Every reading of the movement method side by side, and why rolls leave A-F."""
    rolls = reading_rolls(tables)
    doc.add(Heading("Every reading of the movement method"))
    if rolls.empty or not set(CONVENTION_COLUMNS.values()) <= set(rolls.columns):
        doc.add(Paragraph("No included 6- or 9-month rolls with both movement labels."))
        return
    tries = PAPER.authors_tries_per_model
    doc.add(Paragraph(
        "Included pattern rolls at the trained embodiment (the rolls of the pattern rows "
        "above), by age, action mode and timing convention: the paper's wording "
        "(`movement_paper_timing`: a limb peaking more than 83 ms before T_TR is "
        "leading) and the authors' code's reversed wording (`movement_code_timing`). "
        "A-F share with a 95 % percentile bootstrap interval over models (whole models "
        "resampled, since one model's rolls are not independent); the range of the "
        "share undetermined is over the models of the row. The authors' shares are of "
        f"their pooled episodes (their code, sampled actions, {tries} tries per model), "
        "which labels every roll from whatever its fit returns."))
    table = reading_table(rolls)
    doc.table(("age", "actions", "timing", "rolls (models)", "A-F", "other",
               "undetermined", "A-F share (95 % interval)", "undetermined per model",
               "authors' A-F share"), [_reading_row(r) for r in table])
    lacking, lacking_rolls = unrecorded_midpoints(rolls)
    doc.add(Paragraph(
        "**Authors' labelling of undetermined fits: not computable from these "
        "episodes.** The authors' code labels each limb from its fit's midpoint whether "
        "or not the fit is determined. The episodes' `t_peak_<limb>` is the time the "
        "label used: a determined fit's midpoint, else the velocity peak, else empty; "
        "the midpoint of a fit that is not determined is not recorded. Here "
        f"{lacking} limb timings in {lacking_rolls} of the {len(rolls)} rolls above come "
        "from a fit that is not determined (timed by the velocity peak or undetermined), "
        "so these rows cannot be given without re-analysing the trajectories, which the "
        "compact results do not hold. A rerun of the analysis that records every fit's "
        "midpoint would give them."))
    closest = closest_reading(table, PAPER.authors_af_share)
    doc.add(Paragraph(
        "Closest to the authors' A-F shares: " + "; ".join(
            f"{age:g} mo the {_CONVENTION_NAMES[r.convention]} with {r.actions} actions, "
            f"{100 * r.af_share:.1f} % against {100 * PAPER.authors_af_share[age]:.0f} %"
            for age, r in sorted(closest.items()))
        + ". No reading these episodes hold reaches the authors' shares; counting every "
        "`undetermined` roll as A-F (an upper bound for those rolls only, not a "
        "reading) would give " + "; ".join(
            f"{age:g} mo {100 * (r.n_af + r.n_undetermined) / r.n:.0f} %"
            for age, r in sorted(closest.items()))
        + " in the same reading, so the undetermined fits could hold the difference, "
        "and only a re-analysis that keeps their midpoints can say. The verdicts "
        "above use the paper's wording (`movement`, the analysis default): it is the "
        "method the paper states, and the reversed wording is the authors' code's "
        "departure from it (docs/analysis.md#movement-patterns), shown here to say how "
        "much the figures depend on it."))
    _reasons(doc, rolls)


def _reasons(doc: Document, rolls: pd.DataFrame) -> None:
    doc.add(Heading("Why rolls fall outside A-F"), Paragraph(
        "Per limb, the share of included rolls with each timing (the paper's wording: "
        "leading is more than 83 ms before T_TR), and for the limbs whose timing is "
        "undetermined which reasons their fits give (not exclusive; the midpoint's "
        "position is in the fit's reason where it sits on the search bound, half a crop "
        "beyond either end)."))
    rows = []
    for (age, actions), sub in rolls.groupby(["train_body_age", "actions"]):
        shares = limb_timing_shares(sub)
        for limb, s in shares.iterrows():
            reasons = undetermined_reasons(sub, str(limb))
            rows.append((f"{age:g} mo", actions, limb,
                         *(f"{100 * v:.1f} %" for v in s),
                         ", ".join(f"{k} {100 * v:.0f} %" for k, v in reasons.items()
                                   if round(100 * v))
                         or "-"))
    doc.table(("age", "actions", "limb", *limb_timing_shares(rolls).columns,
               "reasons of the undetermined"), rows)
    doc.add(Paragraph(
        "Among the `other` rolls, the timings that no A-F row allows for that limb "
        "(each convention in its own wording; a roll may have several; \"combination "
        "only\": every limb's timing appears in some row, but in no row together):"))
    breaks = []
    for (age, actions), sub in rolls.groupby(["train_body_age", "actions"]):
        for convention in CONVENTION_COLUMNS:
            b = breaking_timings(sub, convention)
            n_other = int((sub[CONVENTION_COLUMNS[convention]] == "other").sum())
            breaks.append((f"{age:g} mo", actions, _CONVENTION_NAMES[convention],
                           str(n_other), ", ".join(f"{k} {100 * v:.0f} %"
                                                   for k, v in b.items() if v) or "-"))
    doc.table(("age", "actions", "timing", "other rolls", "timings outside every A-F row"),
              breaks)
    doc.add(Paragraph(
        "Whether a longer crop (past side-lying, where most undetermined fits put their "
        "midpoint), another window half-width or the sampling rate changes these shares "
        "needs the trajectories, which the compact results do not hold "
        "(`infantroll analyze RUN --sensitivity` on a run folder measures the window, "
        "threshold, convention, F rule, fit and 60 Hz variants; docs/analysis.md)."))
