"""``docs/milestones.md``: the milestone ladder, the model's onsets against the infants'.

Built from the ladder study's compact results (the ``milestones`` preset)::

    infantroll report results/milestones --markdown docs/milestones.md

It reads each results folder's summary (:func:`infantroll.experiments.stored.read_summary`:
``experiment.toml``, ``runs.csv``, the runs' curves and configs), so it needs no typed
model of the milestone tasks: a condition's milestone is read from its task settings
(``env.task``, ``env.start``; :data:`~infantroll.experiments.presets.MILESTONE_TASKS`).
The supine-to-prone roll at 1-9 months comes from the committed ``reproduction`` study
beside it (:data:`~infantroll.experiments.presets.MILESTONE_REUSED`), each of its runs
used only if its saved training config equals the one the ladder gives that condition
(:func:`infantroll.experiments.reuse.reuse_differences`). The onsets and intervals are
:mod:`infantroll.report.onset`'s; the infants' windows are
:func:`infantroll.analysis.reference.infant_milestones`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis.reference import MilestoneReference, infant_milestones
from infantroll.experiments.presets import (
    MILESTONE_HOLD_S,
    MILESTONE_MAX_STEPS,
    MILESTONE_REUSED,
    MILESTONE_TASKS,
    milestone_condition_name,
    milestone_of,
    milestones_reused_values,
)
from infantroll.experiments.stored import StudySummary, read_summary
from infantroll.experiments.versions import held_versions, version_pairs
from infantroll.report.document import (
    Document,
    Heading,
    Image,
    Paragraph,
    report_command,
    shown_folder,
)
from infantroll.report.document import percent as _pct
from infantroll.report.intervals import N_RESAMPLES
from infantroll.report.onset import (
    ONSET_SHARE,
    Onset,
    mean_curves,
    onsets,
    order_pairs,
    success_shares,
    window_verdict,
)

#: The command that regenerates the committed document.
COMMAND = "infantroll report results/milestones --markdown docs/milestones.md"
#: Folder of the document's figures, beside the Markdown file.
FIGURE_DIR = "milestones"
LADDER_FIGURE = "ladder.png"
CURVES_FIGURE = "curves.png"
#: Studies whose results are a ladder (the ``milestones`` preset and its quick variant).
LADDER_STUDIES: tuple[str, ...] = ("milestones", "milestones_quick")


@dataclass(frozen=True)
class Reuse:
    """The reused runs of another study: which were used, and why others were not."""

    source: str  #: the folder they were read from, as the document names it
    used: tuple[str, ...] = ()
    refused: Mapping[str, str] = field(default_factory=dict)  #: run -> reason
    #: (package, the reused runs' version, the ladder's) where the two folders differ
    versions: tuple[tuple[str, str, str], ...] = ()


@dataclass(frozen=True)
class Ladder:
    """Every model of the ladder and their mean learning curves."""

    spec: dict[str, Any]  #: the study's experiment.toml as plain values
    models: pd.DataFrame  #: milestone, age, seed, successful, run, study
    curves: pd.DataFrame  #: :func:`infantroll.report.onset.mean_curves`
    reuse: Reuse | None  #: None where the study reuses nothing


def _done(runs: pd.DataFrame) -> pd.DataFrame:
    done = runs[runs["status"] == "done"].copy()
    done["successful"] = done["successful_model"].map(
        lambda v: str(v).strip().lower() == "true")
    return done


def _study_models(summary: StudySummary) -> tuple[pd.DataFrame, dict[str, tuple[str, float]]]:
    names = {str(c["name"]): milestone_of(c) for c in summary.spec.get("conditions", [])}
    done = _done(summary.runs)
    done["milestone"] = done["condition"].map(names)
    done = done[done["milestone"].notna()]
    models = pd.DataFrame({"milestone": done["milestone"], "age": done["body_age"].astype(float),
                           "seed": done["seed"].astype(int), "successful": done["successful"],
                           "run": done["run"], "study": str(summary.spec.get("name", ""))})
    return models, {str(r): (str(m), float(a)) for r, m, a in
                    zip(models["run"], models["milestone"], models["age"], strict=True)}


def _reused_models(summary: StudySummary, seeds: Sequence[int], source: str
                   ) -> tuple[pd.DataFrame, dict[str, tuple[str, float]], Reuse]:
    from infantroll.experiments.reuse import reuse_differences
    from infantroll.experiments.spec import spec_from_dict

    check = spec_from_dict(milestones_reused_values())
    key = str(MILESTONE_REUSED["milestone"])
    done = _done(summary.runs).set_index("run")
    rows, used, refused = [], [], {}
    for age, condition in MILESTONE_REUSED["conditions"].items():
        for seed in seeds:
            run = f"{condition}_seed{seed}"
            if run not in done.index or run not in summary.configs:
                refused[run] = "not in the folder (or not done)"
                continue
            diff = reuse_differences(check, milestone_condition_name(key, age), seed,
                                     summary.configs[run])
            if diff:
                refused[run] = "; ".join(diff)
                continue
            used.append(run)
            rows.append({"milestone": key, "age": float(age), "seed": int(seed),
                         "successful": bool(done.loc[run, "successful"]),
                         "run": f"{MILESTONE_REUSED['study']}/{run}",
                         "study": str(MILESTONE_REUSED["study"])})
    models = pd.DataFrame(rows, columns=["milestone", "age", "seed", "successful", "run",
                                         "study"])
    labels = {str(r): (key, float(a)) for r, a in zip(models["run"], models["age"],
                                                      strict=True)}
    return models, labels, Reuse(source, tuple(used), refused)


def load_ladder(results: Path | str, reproduction: Path | str | None = None,
                source: str | None = None) -> Ladder:
    """The ladder of a results folder (and, for ``milestones``, the reused runs).

    ``reproduction``: the folder of the reused study, default the folder beside
    ``results`` named after it (``results/reproduction`` beside ``results/milestones``);
    ``source`` is how the document names it (default its path).
    """
    summary = read_summary(results)
    models, labels = _study_models(summary)
    curves = summary.curves
    reuse = None
    if summary.spec.get("name") == "milestones":
        folder = (Path(reproduction) if reproduction is not None
                  else Path(results).resolve().parent / str(MILESTONE_REUSED["study"]))
        shown = source or str(folder)
        other = read_summary(folder) if (folder / "runs.csv").is_file() else None
        if other is not None and other.spec.get("name") != MILESTONE_REUSED["study"]:
            reuse = Reuse(shown, (), {"*": f"{folder} holds the study "
                                           f"{other.spec.get('name')!r}, not "
                                           f"{MILESTONE_REUSED['study']!r}"})
        elif other is not None:
            extra, extra_labels, reuse = _reused_models(other, summary.spec["seeds"], shown)
            reuse = replace(reuse, versions=tuple(version_pairs(held_versions(folder),
                                                                held_versions(results))))
            models = pd.concat([extra, models], ignore_index=True)
            labels.update(extra_labels)
            prefix = f"{MILESTONE_REUSED['study']}/"
            curves = pd.concat([curves, other.curves.assign(run=prefix + other.curves["run"])],
                               ignore_index=True)
        else:
            reuse = Reuse(shown, (), {"*": f"{folder} is not there"})
    return Ladder(summary.spec, models.sort_values(["milestone", "age", "seed"])
                  .reset_index(drop=True), mean_curves(curves, labels), reuse)


# -- formatting ------------------------------------------------------------------------
def _months(x: float | None) -> str:
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return "not reached"
    return "not reached" if np.isinf(x) else f"{x:g} mo"


def _onset_span(o: Onset) -> str:
    if o.n_models == 0:
        return "n/a"
    if o.low == o.high:
        return _months(o.low)
    return f"{_months(o.low)} - {_months(o.high)}"


def _window(m: Any) -> str:
    return ("window not stated" if m.window is None
            else f"{m.window[0]:g}-{m.window[1]:g} mo ({m.statistic})")


def _label(ref: MilestoneReference, key: str) -> str:
    return ref.milestone(key).label


def _budget(spec: dict[str, Any]) -> int:
    # A spec written before the budget's one name was ``total_timesteps`` calls it ``timesteps``.
    return int(spec.get("total_timesteps", spec.get("timesteps", 0)))


def _ages(spec: Mapping[str, Any], models: pd.DataFrame) -> list[float]:
    ages = {float(c["body_age"]) for c in spec.get("conditions", []) if milestone_of(c)}
    return sorted(ages | set(models["age"].astype(float)))


# -- sections --------------------------------------------------------------------------
def _plan(doc: Document, ladder: Ladder, ref: MilestoneReference) -> None:
    spec = ladder.spec
    plan = spec.get("evaluation", {})
    tasks = [(_label(ref, m.key), MILESTONE_TASKS[m.key]["task"],
              MILESTONE_TASKS[m.key]["start"],
              f"{MILESTONE_HOLD_S[m.key]:g} s" if m.key in MILESTONE_HOLD_S else "task default",
              str(MILESTONE_MAX_STEPS.get(m.key, "task default")))
             for m in ref.milestones]
    seeds = spec.get("seeds", [])
    doc.add(Heading("The plan"), Paragraph(
        f"Study {spec.get('name')!r}: each milestone is its own task, trained from scratch "
        f"at body ages {', '.join(f'{a:g}' for a in _ages(spec, ladder.models))} months "
        f"with actuation of the same age, seeds {', '.join(str(s) for s in seeds)}, "
        f"PPO preset {spec.get('preset')!r}, {_budget(spec):,} timesteps "
        f"(checkpoints every {int(spec.get('checkpoint_every', 0)):,}). Evaluation: "
        f"{plan.get('episodes')} episodes of the trained embodiment "
        f"({plan.get('embodiments')}), deterministic for success, "
        f"{'sampled too' if plan.get('actions') == 'both' else plan.get('actions')}. "
        "What counts as success in each task (and how long it must hold) is in "
        "docs/tasks.md. A model is successful when at least 30 of its 40 deterministic "
        "episodes succeed (75 %, as in the reproduction)."))
    doc.table(("milestone", "task", "start", "hold", "episode steps"), tasks)
    doc.add(Paragraph(
        f"Onset: the youngest age at which more than {100 * ONSET_SHARE:.0f} % of the models "
        "are successful; \"not reached\" where no age qualifies. The ages are a grid, so an "
        "onset of 6 months means: after 3 months and by 6. Its 95 % interval resamples "
        f"each age's models with replacement ({N_RESAMPLES} resamples), recomputes the "
        "onset and takes the 2.5th and 97.5th percentiles; a resample without an onset "
        "counts as later than every age. Shares of successful models get Wilson "
        "intervals."))
    _reuse_paragraph(doc, ladder.reuse)


def _reuse_paragraph(doc: Document, reuse: Reuse | None) -> None:
    if reuse is None:
        return
    ages = ", ".join(f"{a:g}" for a in MILESTONE_REUSED["conditions"])
    text = (f"The supine-to-prone roll at {ages} months is not trained again: those runs "
            f"are read from the committed `{MILESTONE_REUSED['study']}` study "
            f"({reuse.source}, conditions "
            f"{', '.join(MILESTONE_REUSED['conditions'].values())}, the ladder's seeds), "
            "which trained them with the same settings. Checked when this document was "
            "generated: each run's saved config.toml, read with this code, equals the "
            "config the ladder gives that condition and seed in every setting "
            "(infantroll.experiments.reuse). ")
    text += f"{len(reuse.used)} run(s) pass and are used"
    text += (", none is left out." if not reuse.refused else
             "; left out: " + "; ".join(f"{r} ({why})" for r, why in
                                       sorted(reuse.refused.items())) + ".")
    if reuse.versions:
        text += (" Their package versions (versions.json) differ from this study's: "
                 + ", ".join(f"{k} {theirs} there, {ours} here"
                             for k, theirs, ours in reuse.versions)
                 + "; so the roll's reused rows and the ladder's other rows were not made "
                 "with one set of versions (docs/results.md says how to run the ladder "
                 "with the reproduction's).")
    elif reuse.used:
        text += " They were made with the same package versions as this study's runs."
    doc.add(Paragraph(text))


def _success_tables(doc: Document, shares: pd.DataFrame, models: pd.DataFrame,
                    ref: MilestoneReference) -> None:
    doc.add(Heading("Successful models by age"))
    for m in ref.milestones:
        sub = shares[shares["milestone"] == m.key]
        doc.add(Heading(m.label, level=3))
        if sub.empty:
            doc.add(Paragraph("No finished models yet."))
            continue
        rows = []
        for r in sub.itertuples():
            studies = sorted(set(models.loc[(models["milestone"] == m.key)
                                            & (models["age"] == r.age), "study"]))
            rows.append((f"{r.age:g} mo", f"{r.n_successful} of {r.n_models}", _pct(r.share),
                         f"{_pct(r.low)}-{_pct(r.high)}", ", ".join(studies)))
        doc.table(("age", "successful models", "share", "95 % interval (Wilson)", "study"),
                  rows)


def _onset_table(doc: Document, found: Sequence[Onset], ref: MilestoneReference) -> None:
    doc.add(Heading("Onset ages"))
    rows = []
    for o in found:
        m = ref.milestone(o.milestone)
        rows.append((m.label, _months(o.age) if o.n_models else "n/a", _onset_span(o),
                     _window(m), m.source, window_verdict(o.age, m.window)
                     if o.n_models else "n/a"))
    doc.table(("milestone", "model onset", "95 % interval", "infants' window",
               "infants' source", "model onset in window"), rows)
    low, high = ref.rolling_ages
    rolls = [o for o in found if o.milestone in ("roll_supine", "roll_prone")]
    doc.add(Paragraph(
        f"The paper: \"{ref.rolling_text}\" ({low:g}-{high:g} months). The model's rolling "
        "onsets: " + "; ".join(
            f"{_label(ref, o.milestone)} {_months(o.age)}"
            + ("" if o.age is None else " (inside)" if low <= o.age <= high else " (outside)")
            for o in rolls) + ". Windows not stated: the Alberta Infant Motor Scale's item "
        "age ranges are in its manual (Piper & Darrah 1994), which we have not "
        "transcribed; docs/reference.md#motor-milestones lists every source."))


def _order_section(doc: Document, found: Sequence[Onset], ref: MilestoneReference) -> None:
    doc.add(Heading("The order of the milestones"))
    ranks = {m.key: m.rank for m in ref.milestones}
    by_rank: dict[int, list[str]] = {}
    for m in ref.milestones:
        by_rank.setdefault(m.rank, []).append(m.label)
    infants = " < ".join(" = ".join(v) for _, v in sorted(by_rank.items()))
    model = sorted((o for o in found if o.n_models), key=lambda o: (
        np.inf if o.age is None else o.age))
    doc.add(Paragraph(
        f"Infants: {infants} (the order of the Alberta Infant Motor Scale's items, and the "
        f"paper: rolling comes \"{ref.order_text}\"; which roll comes first the sources we "
        "hold do not fix, so the two rolls are not compared). The model, by onset: "
        + (", ".join(f"{_label(ref, o.milestone)} {_months(o.age)}" for o in model)
           or "no finished models") + "."))
    onset_ages = {o.milestone: o.age for o in found if o.n_models}
    doc.table(("infants: first", "then", "the model reaches the first", "verdict"),
              [(_label(ref, p.first), _label(ref, p.second), p.model, p.verdict)
               for p in order_pairs(onset_ages, ranks)])


def _figures(doc: Document, figures: Mapping[str, str] | None) -> None:
    doc.add(Heading("The ladder"))
    if figures and "ladder" in figures:
        doc.add(Image(figures["ladder"], "The milestone ladder: infants' windows (grey bars), "
                      "the share of successful models per age (dots, larger and more orange "
                      "with the share; k/n below), the model's onset (triangle) and its 95 % "
                      "interval (line; dashed where it ends in not reached)."))
    else:
        doc.add(Paragraph("(figure not drawn: no figure folder given)"))
    doc.add(Heading("Learning curves"))
    if figures and "curves" in figures:
        doc.add(Image(figures["curves"], "Training success (the last 100 episodes) over "
                      "timesteps, mean over each age's seeds, per milestone."))
    else:
        doc.add(Paragraph("(figure not drawn: no figure folder given)"))


def static_head_lift(ages: Sequence[float]) -> dict[float, float]:
    """The ``body --validate`` head-lift clearance (m) at each age, from the body model."""
    from infantroll.body.validate import lifts

    return {float(a): lifts(float(a))["head lift"] for a in ages}


def strength_rows(shares: pd.DataFrame, clearances: Mapping[float, float]
                  ) -> list[tuple[str, str, str]]:
    """Per age: the static head lift (clearance) beside the learned one (successful models)."""
    from infantroll.body.validate import LIFT_CLEARANCE_M

    learned = shares[shares["milestone"] == "head_lift"].set_index("age")
    rows = []
    for age in sorted(set(clearances) | set(learned.index)):
        c = clearances.get(age)
        static = ("not computed" if c is None else
                  # rounded to whole mm, so a clearance of -0.3 mm reads 0 mm, not -0
                  f"{'lifts' if c >= LIFT_CLEARANCE_M else 'no lift'} "
                  f"({int(round(1000 * c))} mm)")
        if age in learned.index:
            r = learned.loc[age]
            got = f"{int(r['n_successful'])} of {int(r['n_models'])} models ({_pct(r['share'])})"
        else:
            got = "no models"
        rows.append((f"{age:g} mo", static, got))
    return rows


def _strength_section(doc: Document, shares: pd.DataFrame,
                      clearances: Mapping[float, float]) -> None:
    from infantroll.body.validate import HOLD_S, LIFT_CLEARANCE_M

    doc.add(Heading("The strength check, reconsidered"), Paragraph(
        "`infantroll body --validate` holds the three neck motors at full command for "
        f"{HOLD_S:g} s from prone, every other motor at 0, and calls it a head lift when the "
        f"lowest point of the head sphere clears the floor by {1000 * LIFT_CLEARANCE_M:.0f} "
        "mm: the body model never lifts its head that way (the neck props up the upper "
        "trunk instead). The learned head lift uses every motor and the task's own success "
        "rule (docs/tasks.md). Side by side, per age (the static check computed from the "
        "installed body model when this document was generated):"))
    doc.table(("age", "static head lift (body --validate)", "learned head lift"),
              strength_rows(shares, clearances))
    doc.add(Paragraph(
        "Which motors the learned head-lift policies use most the compact results cannot "
        "say: they keep per-episode outcomes, patterns and learning curves, and actuation "
        "traces only of the reproduction's single model, not the commands per motor. It "
        "would need, per model, the mean absolute command of each of the 46 motors over its "
        "evaluation episodes (from the `ctrl` array of eval/<embodiment>/trajectories.npz "
        "in the run folders, which the results folder does not hold), stored as a small "
        "per-run table in the results folder; then the neck motors' share of the effort "
        "could be set against the arms' and the trunk's."))


# -- the document ----------------------------------------------------------------------
def milestones_document(ladder: Ladder, *, source: str = "results/milestones/",
                        command: str = COMMAND,
                        clearances: Mapping[float, float] | None = None,
                        figures: Mapping[str, str] | None = None,
                        found: Sequence[Onset] | None = None,
                        n_resamples: int = N_RESAMPLES) -> Document:
    """The milestone document of a :class:`Ladder`.

    ``clearances``: the static head-lift clearance (m) per age, default
    :func:`static_head_lift` at the study's ages; ``figures``: relative paths of the
    ``ladder`` and ``curves`` images; ``found``: the onsets, default
    :func:`ladder_onsets` with ``n_resamples``.
    """
    ref = infant_milestones()
    shares = success_shares(ladder.models)
    if found is None:
        found = ladder_onsets(ladder, n_resamples=n_resamples)
    if clearances is None:
        clearances = static_head_lift(_ages(ladder.spec, ladder.models))
    doc = Document("The milestone ladder: when the model learns each motor milestone")
    doc.add(Paragraph(f"Generated by `{command}` from the compact results in {source}; do not "
                      "edit by hand (docs/results.md says how to run the study)."))
    _plan(doc, ladder, ref)
    _success_tables(doc, shares, ladder.models, ref)
    _onset_table(doc, found, ref)
    _order_section(doc, found, ref)
    _figures(doc, figures)
    _strength_section(doc, shares, clearances)
    return doc


def onset_frame(found: Sequence[Onset]) -> pd.DataFrame:
    """Onsets as the ladder figure's table (``onset`` NaN where not reached)."""
    return pd.DataFrame([{"milestone": o.milestone,
                          "onset": np.nan if o.age is None else o.age,
                          "low": o.low, "high": o.high} for o in found],
                        columns=["milestone", "onset", "low", "high"])


def ladder_onsets(ladder: Ladder, *, n_resamples: int = N_RESAMPLES) -> list[Onset]:
    """The onset of every milestone, in the infants' order."""
    return onsets(ladder.models, [m.key for m in infant_milestones().milestones],
                  n_resamples=n_resamples)


def write_figures(ladder: Ladder, folder: Path, found: Sequence[Onset]) -> dict[str, Path]:
    """The ladder and learning-curve figures as PNG in ``folder``."""
    from infantroll.figures.milestones import milestone_curves, milestone_ladder
    from infantroll.figures.style import save_figure

    ref = infant_milestones()
    rolls = {k: ref.rolling_ages for k in ("roll_supine", "roll_prone")}
    ladder_fig = milestone_ladder(ref.milestones, success_shares(ladder.models),
                                  onset_frame(found), _ages(ladder.spec, ladder.models),
                                  paper=rolls)
    out = {"ladder": save_figure(ladder_fig, folder / Path(LADDER_FIGURE).stem,
                                 formats=("png",))[0],
           "curves": save_figure(milestone_curves(ladder.curves, ref.milestones),
                                 folder / Path(CURVES_FIGURE).stem, formats=("png",))[0]}
    return out


def write_milestones(path: str | Path, markdown: str | Path, *,
                     reproduction: str | Path | None = None,
                     clearances: Mapping[float, float] | None = None) -> Path:
    """Write the milestone document of a ladder results folder as Markdown, with figures.

    The figures go to ``milestones/`` beside ``markdown``. Returns ``markdown``.
    """
    from infantroll.atomic import atomic_write_text
    from infantroll.report.study import results_of

    results = results_of(path)
    markdown = Path(markdown)
    source = shown_folder(results)
    folder = (Path(reproduction) if reproduction is not None
              else results.parent / str(MILESTONE_REUSED["study"]))
    ladder = load_ladder(results, folder, source=shown_folder(folder))
    found = ladder_onsets(ladder)
    written = write_figures(ladder, markdown.parent / FIGURE_DIR, found)
    figures = {k: f"{FIGURE_DIR}/{p.name}" for k, p in written.items()}
    command = report_command(source, markdown)
    atomic_write_text(markdown, milestones_document(
        ladder, source=source, command=command, clearances=clearances,
        figures=figures, found=found).markdown())
    return markdown


def head_lift_lines(results: str | Path, clearances: Mapping[float, float]) -> list[str]:
    """``body --validate --results``: the learned head lift per age beside the static check.

    ``clearances``: the static check's head clearance (m) per age; ages it lacks are
    computed.
    """
    ladder = load_ladder(results)
    shares = success_shares(ladder.models)
    ages = sorted(shares.loc[shares["milestone"] == "head_lift", "age"])
    static = {a: clearances[a] if a in clearances else static_head_lift([a])[a]
              for a in ages}
    lines = [f"learned head lift ({results}): successful head-lift models per age "
             "(>= 30 of 40 deterministic episodes), beside the static check"]
    if not ages:
        return [*lines, "  no finished head-lift models in that folder"]
    lines += [f"  {age}: static {static_text}; learned {learned}"
              for age, static_text, learned in strength_rows(shares, static)]
    return lines
