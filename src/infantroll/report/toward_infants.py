"""``docs/toward-infants.md``: which developmental ingredient brings the roll toward infants.

Built from the ``toward_infants`` study's compact results folder
(:mod:`infantroll.experiments.results`)::

    infantroll report results/toward_infants --markdown docs/toward-infants.md

Each condition is compared with a baseline of its age: the study's own condition without
any switch (``age9``, ``age6``: trained with the same code and package versions), or,
where the study has none, the models of another results folder
(:data:`~infantroll.experiments.presets.TOWARD_INFANTS_BASELINE`, the committed
reproduction), whose verdicts are withheld unless its settings and package versions
equal the study's apart from the switch.

For every condition: each measure of :mod:`infantroll.report.toward_measures` with its
95 % interval over models, its change against the baseline with a bootstrap interval
that resamples models within each group, and a verdict (toward the infants, away from
them, or no detectable change at the study's seeds), which the conclusion paragraph
then only collects (the comparisons: :mod:`infantroll.report.toward_baseline`). Figures
go into a folder beside the Markdown file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.experiments.costs import study_cost
from infantroll.experiments.presets import TOWARD_INFANTS_BASELINE, Baseline
from infantroll.experiments.spec import ExperimentSpec
from infantroll.report.document import (
    Bullets,
    Document,
    Heading,
    Image,
    Paragraph,
    report_command,
    shown_folder,
    span,
)
from infantroll.report.intervals import N_RESAMPLES
from infantroll.report.measures import done_runs, duration_rolls
from infantroll.report.toward_baseline import (
    Comparison,
    Group,
    compare,
    is_bare,
    trainer_kind,
    version_differences,
)
from infantroll.report.toward_measures import (
    AF_REFERENCE_STUDY,
    NOT_COMPARED,
    Change,
    Measure,
    condition_view,
    infant_time_to_side_lying,
    pattern_mode,
)
from infantroll.report.verdicts import AWAY, TOWARD

Tables = Mapping[str, pd.DataFrame]
#: The command that regenerates the committed document.
COMMAND = "infantroll report results/toward_infants --markdown docs/toward-infants.md"
#: Where the study's run folders are (``infantroll experiment run ... --out``), for the
#: inspector commands; the compact results hold no trajectories.
STUDY_RUNS = "runs/toward_infants"
#: The measures of the verdict table and the conclusion (the infants' and the costs).
SUMMARY_KEYS: Mapping[str, str] = {
    "t_side_lying": "time to side-lying", "jsd_support_K16": "support JSD vs K16",
    "jsd_movement_K16": "movement JSD vs K16", "af_paper": "A-F share (paper's wording)",
    "af_code": "A-F share (authors' code)", "success": "successful models",
    "time70": "timesteps to 70 % training success"}


# -- formatting -----------------------------------------------------------------------
def _fmt(unit: str) -> Any:
    if unit == "share":
        return lambda x: f"{100 * x:.0f} %"
    if unit == "steps":
        return lambda x: f"{x:,.0f}"
    if unit == "s":
        return lambda x: f"{x:.2f} s"
    return lambda x: f"{x:.3f}" if unit == "nats" else f"{x:.2f}"


def _value(unit: str, v: float, low: float, high: float) -> str:
    f = _fmt(unit)
    if pd.isna(v):
        return "n/a"
    return f"{f(v)} ({span(low, high, f)})"


def _signed(unit: str, v: float, low: float, high: float) -> str:
    if pd.isna(v):
        return "n/a"
    scale = 100.0 if unit == "share" else 1.0
    suffix = {"share": " points", "s": " s", "steps": ""}.get(unit, "")
    digits = 0 if unit in ("share", "steps") else 3 if unit == "nats" else 2
    f = f"{{:+,.{digits}f}}"
    text = f.format(scale * v) + suffix
    if pd.isna(low) or pd.isna(high):
        return f"{text} (no interval)"
    return f"{text} ({f.format(scale * low)} to {f.format(scale * high)})"


def _target(m: Measure) -> str:
    if m.target is None:
        return "-"
    return f"{_fmt(m.unit)(m.target)} ({m.source})"


# -- sections -------------------------------------------------------------------------
def _study(doc: Document, spec: ExperimentSpec, tables: Tables, comparisons: Sequence[
        Comparison], base_source: str, base_spec: ExperimentSpec | None,
           baseline: Baseline) -> None:
    runs = tables["runs"]
    done = done_runs(tables)
    plan = spec.evaluation
    doc.add(Heading("Study"), Bullets((
        f"study {spec.name!r}: {spec.total_timesteps:,} timesteps per model, preset "
        f"{spec.preset}, seeds {', '.join(str(s) for s in spec.seeds)} per condition; "
        f"{len(done)} of {len(runs)} planned runs done",
        f"evaluation at the trained embodiment: {plan.episodes} deterministic episodes "
        f"(success, durations), {plan.analysed_episodes} pattern episodes ({plan.actions} "
        f"actions; the pattern measures use the {pattern_mode(tables)} ones)",
        _baseline_line(spec, done, comparisons, base_source, base_spec, baseline),
    )))
    doc.table(("condition", "age", "switch", "models done", "baseline", "baseline models",
               "baseline settings"),
              [(c.condition.name, f"{c.condition.age:g} mo", c.condition.description,
                str(int((done["condition"] == c.condition.name).sum())),
                c.baseline.name if c.baseline else "-",
                str(c.baseline.n_models) if c.baseline else "-",
                "equal apart from the switch" if c.comparable else "; ".join(c.differences))
               for c in comparisons])
    equal = sum(c.comparable for c in comparisons)
    doc.add(Paragraph(
        f"Baseline check: {equal} of {len(comparisons)} conditions have a baseline whose "
        "training settings (every setting of the two specs' training configurations, "
        "seed aside), evaluation of the trained embodiment (episodes, pattern "
        "episodes, action modes) and package versions (versions.json) equal theirs "
        "apart from the switch. "
        + ("Every verdict below rests on that equality." if equal == len(comparisons) else
           f"Where they differ the verdict is withheld ({NOT_COMPARED!r}): a change "
           "against such a baseline mixes the switch with the other settings. Other "
           "package versions: run the study with the baseline's (docs/results.md, "
           "the toward_infants study).")))
    trainers = tables["jobs"]
    if "trainer" in trainers and len(done):
        made = trainers.loc[trainers["status"] == "done", "trainer"].fillna(
            "plain").value_counts()
        other = [c.condition.name for c in comparisons
                 if c.baseline_in_study and c.baseline is not None
                 and {trainer_kind(trainers, c.condition.name),
                      trainer_kind(trainers, c.baseline.name)} == {"plain", "cohort"}]
        doc.add(Paragraph(
            "Trainer: " + ", ".join(f"{n} as {t}" for t, n in made.items())
            + "; a baseline read from another folder is cohort-trained where its "
            "runs.csv says so. "
            + (f"Trained by the other trainer than their baseline (a plain run against "
               f"a cohort or the reverse, since the cohort trainer does not implement "
               f"every switch): {', '.join(other)}; their changes hold the trainer's as "
               "well, which docs/cohort.md's learning check (16 cohort against 34 plain "
               "9-month `paper` models, no difference found) bounds only for large "
               "differences. " if other else "")
            + "docs/cohort.md's learning check compares the two trainers."))


def _baseline_line(spec: ExperimentSpec, done: pd.DataFrame,
                   comparisons: Sequence[Comparison], base_source: str,
                   base_spec: ExperimentSpec | None, baseline: Baseline) -> str:
    """Where the baselines come from: the study's own conditions, another folder, or both."""
    own = [c for c in spec.conditions if is_bare(c)]
    parts = []
    if own:
        parts.append("trained in this study (same code and package versions): " + ", ".join(
            f"{c.name} at {c.body_age:g} mo ({_models(int((done['condition'] == c.name).sum()))}"
            " done)" for c in own))
    if not own or any(not c.baseline_in_study for c in comparisons):
        parts.append(f"not retrained, the models of {base_source} (study "
                     + (f"{base_spec.name!r}" if base_spec else "not found") + "), conditions "
                     + ", ".join(f"{b} at {a:g} mo"
                                 for a, b in baseline.conditions.items())
                     + (", for the conditions whose age has none of the study's own"
                        if own else ""))
    return "baseline: " + "; ".join(parts)


def _models(n: int) -> str:
    return f"{n} model{'' if n == 1 else 's'}"


def _verdict_table(doc: Document, comparisons: Sequence[Comparison]) -> None:
    keys = [k for k in SUMMARY_KEYS
            if any(ch.measure.key == k for c in comparisons for ch in c.changes)]
    doc.table(("condition", *(SUMMARY_KEYS[k] for k in keys)),
              [(c.condition.name, *(next((ch.verdict for ch in c.changes
                                          if ch.measure.key == k), "-") for k in keys))
               for c in comparisons])


def _decided(c: Comparison) -> str:
    """One condition's decided verdicts in words ("" if none)."""
    def labels(pick: Any) -> list[str]:
        return [ch.measure.label for ch in c.changes if pick(ch)]

    def moved(ch: Change) -> bool:
        return ch.verdict in ("lower", "higher")

    toward = labels(lambda ch: ch.verdict == TOWARD)
    away = labels(lambda ch: ch.verdict == AWAY)
    cost = [f"{ch.measure.label} {ch.verdict}" for ch in c.changes
            if ch.measure.learning and moved(ch)]
    other = [f"{ch.measure.label} {ch.verdict}" for ch in c.changes
             if not ch.measure.learning and moved(ch)]
    bits = ([f"toward the infants on {', '.join(toward)}"] if toward else []) + (
        [f"away from them on {', '.join(away)}"] if away else []) + (
        [f"learning: {', '.join(cost)}"] if cost else []) + (
        [f"also {', '.join(other)}"] if other else [])
    return f"{c.condition.name} ({c.condition.description}): " + "; ".join(bits) if bits else ""


def _sentence(head: str, names: Sequence[str]) -> list[str]:
    return [f"{head}: {', '.join(names)}."] if names else []


def conclusion(comparisons: Sequence[Comparison]) -> str:
    """The conclusion paragraph, collected from the verdicts alone."""
    if not any(c.changes for c in comparisons):
        return ("No condition could be compared with its baseline yet (no baseline "
                "models or no finished runs).")
    compared = [c for c in comparisons if c.changes and c.comparable]
    decided = [(c, _decided(c)) for c in compared]
    out = [f"{text}." for _, text in decided if text]
    quiet = [c for c, text in decided if not text]
    seeds = sorted({c.condition.n_models for c in quiet})
    out += _sentence(f"No detectable change on any measure at {' or '.join(map(str, seeds))} "
                     f"seed{'s' if seeds != [1] else ''}", [c.condition.name for c in quiet])
    out += _sentence("Not compared, since the baseline differs beyond the switch (settings "
                     "or package versions; Study above)",
                     [c.condition.name for c in comparisons if c.changes and not c.comparable])
    out += _sentence("No model rolled to side-lying in its evaluation, so the duration and "
                     "pattern measures are empty (n/a) for",
                     [c.condition.name for c in comparisons
                      if (found := c.condition.get("t_side_lying")) is not None
                      and found[1].n_with_data == 0])
    best = furthest_toward(comparisons)
    if best is not None:
        out.append(f"Furthest toward the infants on the time to side-lying: {best.condition}, "
                   f"median {best.value:.2f} s against the baseline's {best.base_value:.2f} s "
                   f"(infants {best.measure.target:g} s), the distance "
                   f"{_signed('s', best.distance, best.distance_low, best.distance_high)}.")
    return " ".join(out)


def furthest_toward(comparisons: Sequence[Comparison]) -> Change | None:
    """The time-to-side-lying change with the verdict toward the infants that moves furthest."""
    found = [ch for c in comparisons for ch in c.changes
             if ch.measure.key == "t_side_lying" and ch.verdict == TOWARD]
    return min(found, key=lambda ch: ch.distance) if found else None


def _measures_tables(doc: Document, comparisons: Sequence[Comparison]) -> None:
    """One table per age: its baseline first, then its conditions (targets are per age)."""
    for age in sorted({c.condition.age for c in comparisons}, reverse=True):
        at_age = [c for c in comparisons if c.condition.age == age]
        groups = list({(c.baseline_in_study, c.baseline.name): c.baseline
                       for c in at_age if c.baseline is not None}.values())
        groups += [c.condition for c in at_age]
        keys: list[str] = []
        for g in groups:
            keys += [m.key for m, _ in g.data if m.key not in keys]
        measures = {m.key: m for g in groups for m, _ in g.data}
        doc.add(Heading(f"{age:g} months", 3))
        doc.table(("measure", "infants", *(g.name for g in groups)),
                  [(measures[k].label + (f" ({measures[k].unit})" if measures[k].unit not in (
                      "share", "") else ""), _target(measures[k]),
                    *(_cell(g, k) for g in groups)) for k in keys])


def _cell(g: Group, key: str) -> str:
    found = g.get(key)
    if found is None:
        return "-"
    m, d = found
    text = _value(m.unit, d.value(), *d.interval())
    return f"{text}; {d.n_with_data}/{d.n_models} models" if d.counts is None else text


def _changes(doc: Document, c: Comparison) -> None:
    doc.add(Heading(f"{c.condition.name}: {c.condition.description}", 3))
    if c.baseline is None:
        doc.add(Paragraph("No baseline: " + "; ".join(c.differences) + "."))
        return
    doc.table(("measure", "infants", f"baseline {c.baseline.name}", c.condition.name,
               "change (95 %)", "change in distance to the infants (95 %)", "verdict"),
              [(ch.measure.label, _target(ch.measure),
                _value(ch.measure.unit, ch.base_value, ch.base_low, ch.base_high),
                _value(ch.measure.unit, ch.value, ch.low, ch.high),
                _signed(ch.measure.unit, ch.change, ch.change_low, ch.change_high),
                _signed(ch.measure.unit, ch.distance, ch.distance_low, ch.distance_high)
                if ch.measure.target is not None else "-", ch.verdict)
               for ch in c.changes])


# -- typical rolls ----------------------------------------------------------------------
def typical_roll(tables: Tables, condition: str) -> tuple[str, int] | None:
    """(run, episode) of a typical roll: the model and episode nearest the median time.

    The model whose median time to side-lying is nearest the condition's pooled median,
    and its successful evaluation episode nearest its own median.
    """
    view = condition_view(tables, condition)
    rolls = duration_rolls(view).dropna(subset=["t_side_lying"])
    if rolls.empty:
        return None
    pooled = float(rolls["t_side_lying"].median())
    per_model = rolls.groupby("run")["t_side_lying"].median()
    run = str((per_model - pooled).abs().idxmin())
    own = rolls[rolls["run"] == run]
    episode = int(own.loc[(own["t_side_lying"] - per_model[run]).abs().idxmin(), "episode"])
    return run, episode


def _inspect(doc: Document, tables: Tables, base_tables: Tables | None,
             comparisons: Sequence[Comparison], baseline: Baseline) -> None:
    first = comparisons[0] if comparisons else None
    own = first is not None and first.baseline_in_study
    folders = (f"the study's experiment folder ({STUDY_RUNS})" if own or first is None else
               f"the study's experiment folder ({STUDY_RUNS}) and the baseline's "
               f"({baseline.runs})")
    doc.add(Heading("Typical rolls in the inspector"), Paragraph(
        "The inspector replays trajectories, which only run folders hold (the compact "
        f"results do not): these commands need {folders} on this machine. Each "
        "opens the model whose median time to side-lying is nearest its condition's, at "
        "its episode nearest that median."))
    lines = []
    best = furthest_toward(comparisons)
    source, runs = (tables, STUDY_RUNS) if own else (base_tables, baseline.runs)
    if first is not None and first.baseline is not None and source is not None:
        typical = typical_roll(source, first.baseline.name)
        if typical is not None:
            lines.append(f"baseline {first.baseline.name}: `infantroll inspect "
                         f"{runs}/runs/{typical[0]} --episode {typical[1]}`")
    if best is not None:
        typical = typical_roll(tables, best.condition)
        if typical is not None:
            lines.append(f"furthest toward the infants, {best.condition}: `infantroll "
                         f"inspect {STUDY_RUNS}/runs/{typical[0]} --episode {typical[1]}`")
    else:
        lines.append("no condition moves detectably toward the infants on the time to "
                     "side-lying, so there is no such roll to show yet")
    doc.add(Bullets(tuple(lines)))


# -- figures ---------------------------------------------------------------------------
def figure_points(comparisons: Sequence[Comparison]) -> pd.DataFrame:
    """Time to side-lying and support JSD vs K16 of every group, with intervals."""
    rows = []
    seen: set[str] = set()
    for c in comparisons:
        for group, is_base in ((c.baseline, True), (c.condition, False)):
            if group is None or group.name in seen:
                continue
            seen.add(group.name)
            row: dict[str, Any] = {"label": group.name, "age": group.age, "baseline": is_base}
            for axis, key in (("x", "t_side_lying"), ("y", f"jsd_support_{AF_REFERENCE_STUDY}")):
                found = group.get(key)
                v, (lo, hi) = ((found[1].value(), found[1].interval()) if found
                               else (np.nan, (np.nan, np.nan)))
                row.update({axis: v, f"{axis}_low": lo, f"{axis}_high": hi})
            rows.append(row)
    return pd.DataFrame(rows, columns=["label", "age", "baseline", "x", "x_low", "x_high",
                                       "y", "y_low", "y_high"])


def learning_curves(tables: Tables, names: Sequence[str], *, points: int = 41,
                    n_resamples: int = N_RESAMPLES, seed: int = 0) -> pd.DataFrame:
    """Mean training success per group on a grid of timesteps, with a 95 % band.

    Each model's curve is interpolated onto the grid (0 before its first log); the band
    is the percentile bootstrap of the mean over models (models resampled).
    """
    curves = tables["learning_curves"]
    rows = []
    rng = np.random.default_rng(seed)
    for name in names:
        sub = curves[curves["condition"] == name] if len(curves) else curves
        if sub.empty:
            continue
        grid = np.linspace(0, float(sub["timesteps"].max()), points)
        per = np.array([np.interp(grid, c["timesteps"].to_numpy(float),
                                  c["recent_success"].to_numpy(float), left=0.0)
                        for _, c in sub.sort_values("timesteps").groupby("run")])
        means = per[rng.integers(0, len(per), (n_resamples, len(per)))].mean(axis=1)
        low, high = np.percentile(means, [2.5, 97.5], axis=0)
        rows += [{"label": name, "timesteps": t, "mean": m, "low": lo, "high": hi}
                 for t, m, lo, hi in zip(grid, per.mean(axis=0), low, high, strict=True)]
    return pd.DataFrame(rows, columns=["label", "timesteps", "mean", "low", "high"])


def _figures(doc: Document, comparisons: Sequence[Comparison], tables: Tables,
             base_tables: Tables | None, folder: Path, relative: str) -> None:
    from infantroll.figures.style import save_figure
    from infantroll.figures.toward_infants import ingredients_figure, learning_figure

    mean, sd = infant_time_to_side_lying()
    fig = ingredients_figure(figure_points(comparisons), (mean, max(mean - sd, 0.1),
                                                          mean + sd))
    save_figure(fig, folder / "ingredients", formats=("png",))
    curves = []
    for c in comparisons:
        one = learning_curves(tables, [c.condition.name])
        curves.append(one.assign(age=c.condition.age, baseline=False))
    found = {(c.baseline_in_study, c.baseline.name): c.baseline
             for c in comparisons if c.baseline is not None}
    for (in_study, name), b in found.items():
        source = tables if in_study else base_tables
        if source is not None:
            curves.insert(0, learning_curves(source, [name]).assign(age=b.age, baseline=True))
    frame = pd.concat(curves) if curves else pd.DataFrame(
        columns=["label", "timesteps", "mean", "low", "high", "age", "baseline"])
    save_figure(learning_figure(frame), folder / "learning", formats=("png",))
    doc.add(Image(f"{relative}/ingredients.png",
                  f"Every condition and baseline: median time to side-lying (log scale) and "
                  f"support JSD against K16's age-matched group, 95 % intervals over "
                  f"models; the star is the infants (S24 mean {mean:g} s, bar mean +- SD, "
                  "clipped at 0.1 s; JSD 0)."),
            Image(f"{relative}/learning.png",
                  "Training success (last 100 training episodes) against timesteps: mean "
                  "over models with its 95 % bootstrap band; baselines in black."))


# -- the document ----------------------------------------------------------------------
def toward_infants_document(spec: ExperimentSpec, tables: Tables,
                            base_spec: ExperimentSpec | None, base_tables: Tables | None, *,
                            source: str = "results/toward_infants/",
                            command: str = COMMAND, figures: Path | None = None,
                            figures_relative: str = "toward-infants",
                            baseline: Baseline = TOWARD_INFANTS_BASELINE,
                            n_resamples: int | None = None,
                            versions: Sequence[str] = ()) -> Document:
    """The document; ``figures`` (a folder) gets its figures, None leaves them out.

    ``n_resamples``: of every bootstrap (default :data:`N_RESAMPLES`, read when called).
    """
    n_resamples = N_RESAMPLES if n_resamples is None else n_resamples
    doc = Document(f"Toward the infants: {spec.name}")
    comparisons = compare(spec, tables, base_spec, base_tables, baseline,
                          n_resamples=n_resamples, versions=versions)
    # compare() already chose each condition's baseline: the other folder is named only
    # where some condition has none of the study's own.
    external = any(not c.baseline_in_study for c in comparisons)
    doc.add(Paragraph(f"Generated by `{command}` from the compact results in {source}"
                      + (f" and the baseline's in {baseline.results}/" if external else "")
                      + "; do not edit by hand (docs/results.md says how to run the study)."),
            Paragraph("Question: which developmental ingredient (sensorimotor delays, "
                      "growth during training, infant-like exploration noise, curiosity, "
                      "touch) brings the learned supine-to-prone roll toward real "
                      "infants, by how much, and at what cost to learning."))
    base_source = f"{baseline.results}/" if base_spec is not None else (
        f"{baseline.results}/ (missing)")
    _study(doc, spec, tables, comparisons, base_source, base_spec, baseline)
    doc.add(Heading("The answer"), Paragraph(conclusion(comparisons)))
    _verdict_table(doc, comparisons)
    n_verdicts = sum(len(c.changes) for c in comparisons)
    doc.add(Paragraph(
        "Verdict rule (infantroll.report.verdicts.verdict_of_change): for a measure with "
        "an infant value, the change in the distance to it (|condition - infants| - "
        "|baseline - infants|) gets a 95 % percentile bootstrap interval that resamples "
        f"models within each group ({n_resamples} resamples); 'toward the infants' only "
        "when the whole interval lies below zero, 'away from the infants' only when it "
        "lies wholly above, otherwise 'no detectable change at N seeds'. A measure "
        "without an infant value (the costs to learning, velocities, unique patterns, "
        "the leading contralateral leg, laterality) is judged by the change itself: "
        "'lower' or 'higher' by the same rule. Under two models with data in either "
        "group there is no interval and no decision. Each verdict is one 95 % "
        f"interval: of the {n_verdicts} verdicts above, about 5 % of those on measures a "
        "condition does not change would be decided by chance alone, so a single "
        "decided verdict on its own is weak evidence (and with 8 models a group, "
        "percentile intervals are somewhat narrower than their nominal 95 %); verdicts "
        "that agree across related measures (or across the two ages) are stronger."))
    if figures is not None:
        _figures(doc, comparisons, tables, base_tables, figures, figures_relative)
    doc.add(Heading("Measures per condition"), Paragraph(
        "Value (95 % interval over models: Wilson for the share of successful models, "
        "else a percentile bootstrap of whole models) and the models with data. "
        "Durations: successful deterministic evaluation episodes at the trained "
        "embodiment (side-lying at rho >= 0.5, full roll at rho >= 0.95); the other "
        f"pattern measures: included rolls of the {pattern_mode(tables)} pattern "
        "episodes. JSDs in nats against every age-matched real-infant distribution "
        f"(K16 movement rows in the corrected assignment); the infants' A-F share is "
        f"the sum of {AF_REFERENCE_STUDY}'s A-F percentages (shares of all its rolls). "
        "Unique patterns count A-F only (`other` and `undetermined` are no patterns). "
        "Real-infant durations: only S24's time to side-lying is stored; K16 gives no "
        "group duration (one example roll), so the full roll has no infant value."))
    _measures_tables(doc, comparisons)
    doc.add(Heading("Changes against the baseline"))
    for c in comparisons:
        _changes(doc, c)
    _inspect(doc, tables, base_tables, comparisons, baseline)
    cost = study_cost(tables["jobs"])
    doc.add(Heading("Cost"), Paragraph(cost.describe() if cost.runs else
                                       "No finished runs yet."))
    return doc


def write_toward_infants(path: str | Path, markdown: str | Path, *,
                         baseline: Baseline = TOWARD_INFANTS_BASELINE,
                         baseline_results: str | Path | None = None) -> Path:
    """Write the document of a ``toward_infants`` results (or experiment) folder.

    The baseline is read from ``baseline_results`` (default ``baseline.results``,
    relative to the working directory); a missing one is said in the document.
    Figures go into ``<markdown stem>/`` beside the file.

    Returns
    -------
    pathlib.Path
        ``markdown``.
    """
    from infantroll.atomic import atomic_write_text
    from infantroll.experiments.results import held_versions, is_results_folder, load_results
    from infantroll.report.study import results_of

    results = results_of(path)
    spec, tables = load_results(results)
    base_path = Path(baseline_results if baseline_results is not None else baseline.results)
    base_spec, base_tables = (load_results(base_path) if is_results_folder(base_path)
                              else (None, None))
    markdown = Path(markdown)
    source = shown_folder(results)
    command = report_command(source, markdown)
    versions = (version_differences(held_versions(results), held_versions(base_path))
                if base_spec is not None else [])
    doc = toward_infants_document(spec, tables, base_spec, base_tables, source=source,
                                  command=command, figures=markdown.parent / markdown.stem,
                                  figures_relative=markdown.stem,
                                  baseline=replace(baseline, results=str(base_path)),
                                  versions=versions)
    atomic_write_text(markdown, doc.markdown())
    return markdown
