"""The reproduction document's sections on the readings of the movement method.

Every reading side by side (action mode x timing convention, against the authors'
A-F shares) and why rolls fall outside A-F; the tables come from
:mod:`infantroll.report.readings`. The readings the compact episodes cannot give (the
authors' labelling of undetermined fits, crop, window and rate) come from the results
folder's ``readings/`` (``tools/readings.py``, :mod:`infantroll.experiments.readings`)
where it has been measured (:func:`measured_readings_section`).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from infantroll.analysis.patterns import MOVEMENT_PATTERNS
from infantroll.analysis.readings import LABELLING_READINGS, SENSITIVITY_READINGS
from infantroll.analysis.reference import paper_numbers
from infantroll.experiments.readings import sittings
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
from infantroll.runfolder import (
    READING_COVERAGE_FILE,
    READING_REASONS_FILE,
    READING_SHARES_FILE,
    READINGS_DIR,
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


def readings_sections(doc: Document, tables: Tables,
                      measured: MeasuredReadings | None = None) -> None:
    """Every reading of the movement method side by side, and why rolls leave A-F.

    ``measured``: the readings re-measured on run folders, None where they were not
    (:func:`load_measured_readings`).
    """
    _compact_readings(doc, tables)
    measured_readings_section(doc, measured)


def _compact_readings(doc: Document, tables: Tables) -> None:
    """The readings the compact episodes hold: both conventions in both action modes."""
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


# -- the readings re-measured on run folders (results/<study>/readings/) --------------
@dataclass(frozen=True)
class MeasuredReadings:
    """The reading files of a results folder (:mod:`infantroll.experiments.readings`)."""

    shares: pd.DataFrame
    reasons: pd.DataFrame
    coverage: Mapping[str, Any]


def load_measured_readings(results: Path | str) -> MeasuredReadings | None:
    """``results/readings/``'s tables, or None where they have not been measured."""
    folder = Path(results) / READINGS_DIR
    if not (folder / READING_COVERAGE_FILE).is_file():
        return None
    shares = pd.read_csv(folder / READING_SHARES_FILE, dtype={"seeds": str},
                         keep_default_na=False, na_values=[""])
    reasons = pd.read_csv(folder / READING_REASONS_FILE, keep_default_na=False)
    coverage = json.loads((folder / READING_COVERAGE_FILE).read_text(encoding="utf-8"))
    return MeasuredReadings(shares, reasons, coverage)


NOT_MEASURED = (
    "Not yet measured: needs run folders. `tools/readings.py EXPERIMENT --results "
    "RESULTS` re-labels the rolls of the 6- and 9-month run folders that exist on a "
    "machine (their `eval/` trajectories) under every reading: the paper's wording, the "
    "authors' code's, the authors' labelling of fits that are not determined (each "
    "limb's fit midpoint used anyway), that with their logit fit at 60 Hz (and their "
    "newest F rule), a 1.5x and 2x crop, the window read as 83 ms in all (T_TR +- "
    "41.5 ms) and 50 Hz, and writes `readings/` into the results folder, which this "
    "section then shows.")


def _share(k: float, n: float) -> str:
    return f"{k:.0f} ({100 * k / n:.1f} %)" if n else f"{k:.0f}"


def _setting(changes: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                     for k, v in changes.items()) or "defaults"


def _coverage_text(measured: MeasuredReadings) -> str:
    cov = measured.coverage
    paper = measured.shares[measured.shares["reading"] == "paper"]
    with_rolls = {f"{age:g}": int(sub["n_runs"].max()) for age, sub in paper.groupby("age")}
    by_age = "; ".join(f"{age} mo seeds {seeds} ({with_rolls.get(age, 0)} with rolls)"
                       for age, seeds in cov.get("seeds_by_age", {}).items())
    skipped = cov.get("skipped", [])
    read = sittings(cov)
    at = (f"at commit {(read[0][0] or 'unknown')[:10]}" if len(read) == 1 else
          "at commits " + ", ".join(f"{(c or 'unknown')[:10]} ({len(r)} runs)"
                                    for c, r in read))
    where = "on that machine" if len(read) == 1 else "on the machines of their sittings"
    return (f"Re-labelled by `tools/readings.py` {at} from the "
            f"trajectories of the {len(cov.get('runs', []))} run folders {where} "
            f"({by_age or 'no rolls'}); {len(skipped)} asked-for folders could not be read"
            + (f" ({', '.join(skipped)})" if skipped else "") + ". Shares are of each "
            "reading's included rolls at the trained embodiment; a reading that changes "
            "the crop or the rate may include other rolls.")


def measured_readings_section(doc: Document, measured: MeasuredReadings | None) -> None:
    """The readings re-measured on run folders, or that they are not yet measured."""
    doc.add(Heading("Every reading re-measured on the run folders"))
    if measured is None:
        doc.add(Paragraph(NOT_MEASURED))
        return
    doc.add(Paragraph(_coverage_text(measured)))
    shares = measured.shares
    doc.add(Paragraph(
        "The labelling: the paper's wording (`paper`, the analysis default), the authors' "
        "code's reversed wording (`code`), and the authors' way with a fit that is not "
        "determined: its midpoint used all the same (`authors_undetermined`; with the "
        "code's wording `authors_undetermined_code`; with also their logit fit after "
        "resampling to 60 Hz `authors_code`, the closest to their code these settings "
        "reach, and `authors_code_loose` with their newest F rule, every roll without a "
        "stationary ipsilateral limb F). \"from undetermined fits\": rolls whose label "
        "used at least one such midpoint."))
    doc.table(("age", "actions", "reading", "rolls", "A-F", "other", "undetermined",
               "from undetermined fits", "authors' A-F share"),
              [_labelling_row(r) for r in _rows(shares, LABELLING_READINGS)])
    settings = measured.coverage.get("readings", {})
    paper = {(r.age, r.actions): r for r in _rows(shares, ("paper",))}
    doc.add(Paragraph(
        "The sensitivity of the `paper` reading: each row changes one setting (a 1.5x "
        "and 2x crop, at most the whole episode; the window read as 83 ms in all, i.e. "
        "T_TR +- 41.5 ms; 50 Hz by taking every second sample). Median samples: "
        "analysed per roll before resampling, the paper reading's in brackets (an "
        "episode ends at the full roll, so a longer crop stops there)."))
    doc.table(("age", "actions", "reading", "setting", "rolls", "median samples", "A-F",
               "other", "undetermined", "A-F share minus paper's"),
              [_sensitivity_row(r, settings.get(r.reading, {}),
                                paper.get((r.age, r.actions)))
               for r in _rows(shares, SENSITIVITY_READINGS)])
    doc.add(Paragraph(
        "Why rolls are `undetermined` or `other`, per reading: for an undetermined roll "
        "each limb whose timing is undetermined, why it has no velocity peak and what "
        "its fit's reason names; for an `other` roll each limb whose timing no A-F row "
        "allows (\"all\": every timing is allowed somewhere, but in no row together)."))
    doc.table(("reading", "age", "actions", "label", "limb", "rule", "fit's reason", "rolls"),
              [(r.reading, f"{r.age:g} mo", r.actions, r.movement, r.limb, r.rule,
                r.fit_reason or "-", str(r.count))
               for r in measured.reasons.itertuples()])


def _rows(shares: pd.DataFrame, readings: tuple[str, ...]) -> list[Any]:
    order = {r: i for i, r in enumerate(readings)}
    sub = shares[shares["reading"].isin(readings)]
    sub = sub.assign(_order=sub["reading"].map(order)).sort_values(
        ["age", "actions", "_order"], kind="stable")
    return list(sub.itertuples())


def _n_af(r: Any) -> int:
    return int(sum(getattr(r, f"n_{p}") for p in MOVEMENT_PATTERNS))


def _labelling_row(r: Any) -> tuple[str, ...]:
    authors = PAPER.authors_af_share.get(float(r.age))
    return (f"{r.age:g} mo", r.actions, r.reading, str(r.n_rolls), _share(_n_af(r), r.n_rolls),
            _share(r.n_other, r.n_rolls), _share(r.n_undetermined, r.n_rolls),
            str(r.n_undetermined_fits), "-" if authors is None else f"{100 * authors:.0f} %")


def _sensitivity_row(r: Any, changes: Mapping[str, Any], paper: Any) -> tuple[str, ...]:
    diff = ("-" if paper is None or not r.n_rolls or not paper.n_rolls
            else f"{100 * (r.share_AF - paper.share_AF):+.1f} points")
    samples = ("-" if pd.isna(r.median_samples) else f"{r.median_samples:g}"
               + ("" if paper is None or pd.isna(paper.median_samples)
                  else f" ({paper.median_samples:g})"))
    return (f"{r.age:g} mo", r.actions, r.reading, _setting(changes), str(r.n_rolls), samples,
            _share(_n_af(r), r.n_rolls), _share(r.n_other, r.n_rolls),
            _share(r.n_undetermined, r.n_rolls), diff)
