"""``infantroll report DIR``: every paper figure plus report.md / report.html.

Reads only a compact results folder (:mod:`infantroll.experiments.results`): the one
an experiment folder keeps up to date, or one given directly (committed, copied from
another machine, merged), so a report renders without the run folders and can be
rebuilt at any time, also while runs are still missing (their absence is listed).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from infantroll.analysis.conditions import grid_shares, infant_groups, main_conditions
from infantroll.analysis.exploration import LEARNED_SUCCESS, exploration_summary, methods
from infantroll.atomic import atomic_write_text
from infantroll.experiments.costs import ANCHOR_COSTS, estimate_wall_time, measured_costs
from infantroll.experiments.presets import preset
from infantroll.experiments.progress import format_seconds
from infantroll.experiments.results import (
    check_whole,
    claim_results,
    is_results_folder,
    load_results,
    results_dir_for,
    sync_results,
)
from infantroll.experiments.spec import ExperimentSpec, read_spec_file
from infantroll.figures.exploration import exploration_comparison
from infantroll.figures.paper import paper_figures
from infantroll.figures.patterns import jsd_intervals
from infantroll.figures.style import save_figure
from infantroll.report.claims import PAPER_TR_VELOCITY, findings, matched_jsd, pct
from infantroll.report.document import Bullets, Document, Heading, Image, Links, Paragraph
from infantroll.report.sensitivity import sensitivity_table_section
from infantroll.runfolder import (
    FIGURES_DIR,
    REPORT_DIR,
    REPORT_HTML_FILE,
    REPORT_MD_FILE,
    SPEC_FILE,
)

#: Node counts for the wall-time estimate (19 = the authors' lab hosts).
ESTIMATE_NODES: tuple[int, ...] = (1, 4, 19, 64)
#: Measured runs shorter than this are not extrapolated to the paper's 1e6 timesteps.
MIN_EXTRAPOLATION_STEPS = 100_000
Tables = Mapping[str, pd.DataFrame]


def _num(value: float, fmt: str = ".2f") -> str:
    return "n/a" if value is None or pd.isna(value) else format(float(value), fmt)


def _mean_sd(mean: float, sd: float, fmt: str = ".2f") -> str:
    if pd.isna(mean):
        return "n/a"
    return f"{mean:{fmt}} ± {sd:{fmt}}" if not pd.isna(sd) else f"{mean:{fmt}}"


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


# -- sections --------------------------------------------------------------------------
def _overview(doc: Document, spec: ExperimentSpec, tables: Tables) -> None:
    runs = tables["runs"]
    plan = spec.evaluation
    conds = ", ".join(f"{c.name} ({_plural(len(c.seeds), 'seed')}"
                      + (f"; {spec.switches(c)})" if spec.switches(c) else ")")
                      for c in spec.all_conditions())
    doc.add(Heading("Experiment"), Bullets((
        f"conditions: {conds}",
        f"budget: {spec.total_timesteps:,} timesteps per run; presets: "
        f"{', '.join(sorted({c.preset for c in spec.all_conditions()}))}",
        f"evaluation: {_plural(plan.episodes, 'episode')} per model and embodiment "
        f"({plan.embodiments}); pattern episodes {plan.analysed_episodes}; "
        + _single_model(spec),
        f"actions: success rates and durations from the deterministic policy; pattern "
        f"episodes {plan.actions}",
        f"runs: {int((runs['status'] == 'done').sum())} of {len(runs)} done, "
        f"{int((runs['status'] == 'failed').sum())} failed",
    )))
    caveat = preset_caveat({c.preset for c in spec.all_conditions()})
    if caveat:
        doc.add(Paragraph(caveat))


def _single_model(spec: ExperimentSpec) -> str:
    chosen = spec.single_model_run()
    if chosen is None:
        return "no single-model evaluation (Fig. 6)"
    condition, seed = chosen
    return (f"single model (Fig. 6): {condition} seed {seed} with "
            f"{_plural(spec.evaluation.single_model_episodes, 'episode')}")


def preset_caveat(presets: set[str]) -> str | None:
    """A warning for a report whose runs did not all train with the paper's PPO settings.

    Success rates count the seeds that learned, so a preset that leaves more seeds on a
    plateau lowers them without any change of body: they are then no measure of the body.
    """
    others = sorted(presets - {"paper"})
    if not others:
        return None
    text = (f"Not the paper's training set-up: runs used the PPO preset(s) "
            f"{', '.join(others)}. Success rates and learning curves compare only with runs "
            "of the same preset.")
    if "fast" in others:
        # True of both settings `fast` has had: a study's runs may predate the change.
        text += (" On the 9-month body, `fast` (its present settings and those it had "
                 "before 2026-12-17 alike) left some seeds without a roll after 1e6 "
                 "timesteps where `paper` left none (docs/learning.md), which lowers a "
                 "success rate by itself; each run's settings are in its config.toml.")
    return text


def _findings(doc: Document, tables: Tables) -> None:
    doc.add(Heading("Findings next to the paper's claims"),
            Paragraph("Verdicts compare the direction or threshold of each claim; the "
                      "paper's figures are not available, so most of its numbers are "
                      "qualitative."))
    doc.table(("fig.", "paper's claim", "paper", "this experiment", "verdict"),
              [(f.figure, f.claim, f.paper, f.ours, f.verdict) for f in findings(tables)])


def _age_table(doc: Document, tables: Tables) -> None:
    rows = main_conditions(tables["conditions"])
    doc.table(("age", "models", "successful", "share", "mean episode success",
               "median side-lying", "mean ± SD (s)", "rolls"),
              [(f"{r.train_body_age:g} mo", _num(r.n_models, ".0f"),
                _num(r.n_successful_models, ".0f"), pct(r.share_successful_models),
                pct(r.mean_success_rate),
                "n/a" if pd.isna(r.duration_s_median) else f"{1000 * r.duration_s_median:.0f} ms",
                _mean_sd(r.duration_s_mean, r.duration_s_sd), _num(r.duration_s_n, ".0f"))
               for r in rows.itertuples()])


def _velocity_table(doc: Document, tables: Tables) -> None:
    rows = main_conditions(tables["conditions"])
    doc.table(("age", "TR", "CA", "CL", "TR (authors' figure data)"),
              [(f"{r.train_body_age:g} mo", _mean_sd(r.v_TR_mean, r.v_TR_sd),
                _mean_sd(r.v_CA_mean, r.v_CA_sd), _mean_sd(r.v_CL_mean, r.v_CL_sd),
                _num(PAPER_TR_VELOCITY.get(r.train_body_age, np.nan)))
               for r in rows.itertuples()])


def _grid_table(doc: Document, tables: Tables) -> None:
    cells = grid_shares(tables["grid"])
    if cells.empty:
        doc.add(Paragraph("No cross-embodiment evaluations in this experiment."))
        return
    bodies = sorted(cells["body_age"].unique())
    rows = []
    for (cond, act), sub in cells.groupby(["condition", "actuation_age"]):
        by_body = sub.set_index("body_age")["share_successful_models"]
        rows.append((cond, f"{act:g}", *[pct(by_body.get(b, np.nan)) for b in bodies]))
    doc.table(("trained", "actuation age", *[f"body {b:g}" for b in bodies]), rows)


def _jsd_table(doc: Document, tables: Tables) -> None:
    rows = matched_jsd(tables)
    if rows.empty:
        doc.add(Paragraph("No classified rolls at 6 or 9 months yet, so no JSDs."))
        return
    def bits(value: float, base: float) -> float:
        return value * np.log(base) / np.log(2.0)

    doc.table(("MIMo", "kind", "study", "group", "K16 rows", "rolls (MIMo)", "JSD (nats)",
               "JSD (bits)", "95 % interval (bits)"),
              [(r.group, r.kind, r.study, r.infant_group, r.assignment,
                _num(r.n_model, ".0f") + (" (< 20)" if bool(r.few_rolls) else ""),
                _num(r.jsd_nats, ".3f"), _num(bits(r.jsd, r.base), ".3f"),
                f"{_num(bits(r.jsd_low, r.base), '.3f')}-{_num(bits(r.jsd_high, r.base), '.3f')}")
               for r in rows.itertuples()])
    doc.add(Paragraph("Intervals: 95 % percentile bootstrap, resampling MIMo's rolls and the "
                      "real-infant rolls implied by each study's N. '< 20': fewer than 20 "
                      "MIMo rolls, too few for a six-category comparison."))


def _unique_table(doc: Document, tables: Tables) -> None:
    runs = tables["runs"]
    rows = []
    for cond in infant_groups(tables["conditions"]).values():
        sub = runs[(runs["condition"] == cond) & (runs["n_included"].fillna(0) > 0)]
        if sub.empty:
            continue
        rows.append((cond, len(sub), pct((sub["n_unique_movement"] == 1).mean()),
                     pct((sub["n_unique_support"] == 1).mean()),
                     pct((sub["n_unique_patterns"] == 1).mean()),
                     _num(sub["n_unique_movement"].mean())))
    if rows:
        doc.table(("condition", "models", "one movement pattern", "one support pattern",
                   "one combined", "mean movement patterns"), rows)


def _sweep_table(doc: Document, tables: Tables) -> None:
    sweep = tables["sweep"]
    if sweep.empty:
        doc.add(Paragraph("No sweep in this experiment."))
        return
    doc.table(("parameter", "value", "selected", "models", "successful", "share"),
              [(r.parameter, f"{r.value:g}", "yes" if r.selected else "",
                _num(r.n_models, ".0f"), _num(r.n_successful_models, ".0f"),
                pct(r.share_successful_models)) for r in sweep.itertuples()])


_FIGURE_TABLES = {"fig2a_success": _age_table, "fig2c_velocities": _velocity_table,
                  "fig3_cross_embodiment": _grid_table, "fig4_patterns": _jsd_table,
                  "fig5_unique_patterns": _unique_table, "fig7_sweep": _sweep_table}


def _figures(doc: Document, tables: Tables, out: Path, assignment: str) -> list[Path]:
    doc.add(Heading("Figures"))
    written = []
    for fig in paper_figures(assignment):
        written += save_figure(fig.build(tables), out / FIGURES_DIR / fig.key)
        doc.add(Heading(fig.title, level=3),
                Image(f"{FIGURES_DIR}/{fig.key}.png", fig.caption))
        if fig.key in _FIGURE_TABLES:
            _FIGURE_TABLES[fig.key](doc, tables)
        if fig.key == "fig4_patterns" and not tables["jsd"].empty:
            key = "fig4_jsd_intervals"
            written += save_figure(jsd_intervals(tables["jsd"], groups=infant_groups(
                tables["conditions"]), assignment=assignment), out / FIGURES_DIR / key)
            doc.add(Image(f"{FIGURES_DIR}/{key}.png", "Age-matched JSDs with 95 % "
                          "bootstrap intervals; hollow: fewer than 20 MIMo rolls."))
    return written


def _timing_rows(sub: pd.DataFrame, window_s: float) -> list[tuple[str, str, str]]:
    from infantroll.analysis.summaries import timing_cross_check

    rows = []
    for r in timing_cross_check(sub, window_s=window_s).itertuples():
        sources = ("-" if r.limb == "TR" else
                   " / ".join(str(int(getattr(r, f"n_{s}"))) for s in
                              ("fit", "velocity_peak", "stationary", "undetermined")))
        agree = f"{r.n_agree}/{r.n_compared}" if r.n_compared else "-"
        rows.append((r.limb, sources, agree))
    return rows


def _timings(doc: Document, tables: Tables) -> None:
    """Where each timing came from, fit vs model-free agreement, and why rolls are other."""
    from infantroll.analysis.pipeline import AnalysisOptions
    from infantroll.analysis.summaries import timing_shares, timing_tuples

    ep = tables["episodes"]
    doc.add(Heading("Timing labels: sources, cross-check, and why rolls are 'other'"))
    if ep.empty or "timing_source_CA" not in ep or not ep["pattern_set"].any():
        doc.add(Paragraph("No classified pattern episodes with timing sources."))
        return
    doc.add(Paragraph(
        "A limb's timing comes from its sigmoid fit only where that fit is determined "
        "(optimum off the search bounds, amplitude at most 5x the observed range, R² >= "
        "0.6); otherwise from the model-free velocity peak inside the crop; where neither "
        "exists the roll's movement label is 'undetermined'. Sources: fit / velocity peak "
        "/ stationary / undetermined. Agreement: rolls where a determined fit and a "
        "velocity peak give the same label (TR: the velocity peak within the window of "
        "T_TR)."))
    window = AnalysisOptions().window_s
    pattern = ep[ep["pattern_set"]]
    for cond, sub in pattern.groupby("condition", sort=True):
        rolls = sub[sub["included"].astype(bool)]
        undetermined = int((rolls["movement"] == "undetermined").sum())
        doc.add(Heading(f"{cond}: {len(rolls)} classified rolls, {undetermined} "
                        "undetermined", level=3))
        doc.table(("limb", "sources", "agree"), _timing_rows(sub, window))
        for label, swap in (("paper convention", False), ("authors' code convention", True)):
            top = list(timing_tuples(sub, swap=swap).items())[:5]
            shares = timing_shares(sub, swap=swap)
            doc.add(Paragraph(f"Timing tuples (IL, IA, CA, CL), {label}: " + "; ".join(
                f"{k} {pct(v['share'])}" for k, v in top)))
            doc.table(("limb", "stationary", "leading", "synchronous", "following",
                       "undetermined"),
                      [(limb, *[pct(shares[limb][t]) for t in
                                ("stationary", "leading", "synchronous", "following",
                                 "undetermined")]) for limb in shares])


def _sensitivity(doc: Document, tables: Tables, out: Path) -> list[Path]:
    """Figure and table from the runs' sensitivity tables (results folder), where present."""
    return sensitivity_table_section(
        doc, tables.get("sensitivity", pd.DataFrame()), out,
        "set `sensitivity = true` in the spec's [evaluation], or run `infantroll analyze "
        "RUN --sensitivity` on the runs of interest, then rebuild the report.")


def _switch_panels(doc: Document, tables: Tables, out: Path) -> list[Path]:
    """Conditions with task switches, and the start-posture panel."""
    from infantroll.analysis.conditions import start_conditions
    from infantroll.figures.switches import start_panel

    conditions = tables["conditions"]
    if "switches" not in conditions:
        return []
    switched = conditions[conditions["switches"].fillna("") != ""]
    if switched.empty:
        return []
    doc.add(Heading("Task switches"),
            Paragraph("Conditions that change the paper's task (each switch is named); "
                      "they are left out of the paper's figures above. Success: share of "
                      "models rolling in >= 75 % of their episodes; duration: time to "
                      "side-lying of rolled episodes."))
    doc.table(("condition", "switches", "age", "models", "successful", "mean episode success",
               "median side-lying"),
              [(r.condition, r.switches, f"{r.train_body_age:g} mo", _num(r.n_models, ".0f"),
                pct(r.share_successful_models), pct(r.mean_success_rate),
                "n/a" if pd.isna(r.duration_s_median) else f"{1000 * r.duration_s_median:.0f} ms")
               for r in switched.itertuples()])
    starts = start_conditions(conditions)
    if set(starts["start"]) != {"supine", "prone"}:
        return []
    written = save_figure(start_panel(conditions), out / FIGURES_DIR / "start_posture")
    doc.add(Heading("Supine-to-prone and prone-to-supine", level=3),
            Image(f"{FIGURES_DIR}/start_posture.png",
                  "Success (a) and median time to side-lying (b) by age for each start "
                  "posture (conditions whose only switch is the start)."))
    doc.table(("start", "age", "models", "successful", "mean episode success",
               "median side-lying", "rolls"),
              [(r.start, f"{r.train_body_age:g} mo", _num(r.n_models, ".0f"),
                pct(r.share_successful_models), pct(r.mean_success_rate),
                "n/a" if pd.isna(r.duration_s_median) else f"{1000 * r.duration_s_median:.0f} ms",
                _num(r.duration_s_n, ".0f")) for r in starts.itertuples()])
    return written


def _exploration(doc: Document, tables: Tables, out: Path) -> list[Path]:
    runs = tables["runs"]
    if "exploration" not in runs or len(methods(runs)) < 2:
        return []
    curves = tables["learning_curves"]
    key = "exploration_methods"
    written = save_figure(exploration_comparison(runs, curves), out / FIGURES_DIR / key)
    doc.add(Heading("Exploration methods", level=3),
            Image(f"{FIGURES_DIR}/{key}.png",
                  "Training success over timesteps (mean over seeds; dotted: "
                  f"{LEARNED_SUCCESS:.0%}), deterministic success, median time to "
                  "side-lying and unique patterns per model, per exploration method."))
    rows = exploration_summary(runs, curves)
    doc.table(("method", "age", "models", "mean success", "successful", "side-lying (s)",
               "unique patterns", f"reached {LEARNED_SUCCESS:.0%}", "median timesteps"),
              [(r.exploration, f"{r.train_body_age:g} mo", r.n_models,
                pct(r.mean_success_rate), pct(r.share_successful_models),
                _num(r.median_side_lying_s), _num(r.mean_unique_patterns),
                f"{r.n_reached}/{r.n_models}", _num(r.median_steps_to_success, ",.0f"))
               for r in rows.itertuples()])
    doc.add(Paragraph(f"Training success is the mean over the last 100 training episodes; "
                      f"'reached' counts runs where it got to {LEARNED_SUCCESS:.0%}. The "
                      "intrinsic (RND) reward never enters success or the extrinsic reward "
                      "terms."))
    return written


def _views(doc: Document, exp_dir: Path, tables: Tables, out: Path) -> None:
    """One inspector view (``infantroll inspect``) per main condition, linked."""
    from infantroll.inspector.view import condition_views

    doc.add(Heading("Inspect the rolls"))
    views = condition_views(exp_dir, tables["runs"], out / "inspect")
    if not views:
        doc.add(Paragraph("No main condition to show."))
        return
    doc.add(Paragraph("Each link opens a self-contained page: the roll in 3D beside the "
                      "curves behind its labels (`infantroll inspect RUN` browses all)."))
    doc.add(Links(tuple((c, None if p is None else p.relative_to(out).as_posix(), note)
                        for c, p, note in views)))


def _failures(doc: Document, tables: Tables) -> None:
    jobs = tables["jobs"]
    bad = jobs[jobs["status"] != "done"]
    doc.add(Heading("Failed or missing runs"))
    if bad.empty:
        doc.add(Paragraph("None: every planned run finished."))
        return
    doc.table(("run", "status", "attempts", "error"),
              [(r.run, r.status, r.attempts, r.error or "") for r in bad.itertuples()])


def _costs(doc: Document, tables: Tables) -> None:
    jobs = tables["jobs"]
    measured = measured_costs(jobs)
    doc.add(Heading("Compute cost"))
    spent = float(jobs["total_s"].sum())
    text = (f"This experiment: {format_seconds(spent)} of job time ({spent / 3600:.2f} "
            "core-hours).")
    costs = measured or ANCHOR_COSTS
    trained = jobs.loc[jobs["trained_steps"] > 0, "trained_steps"]
    if measured is not None and trained.median() < MIN_EXTRAPOLATION_STEPS:
        # Short runs are dominated by start-up costs; scaled to 1e6 steps they mislead.
        text += (f" Its runs are too short to extrapolate from (median "
                 f"{trained.median():,.0f} timesteps, measured "
                 f"{1e6 * measured.train_s_per_timestep:,.0f} s per 1e6 timesteps), so "
                 "the estimate uses the project's performance anchors.")
        costs = ANCHOR_COSTS
    doc.add(Paragraph(
        f"{text} Per-unit costs used below ({costs.source}): "
        f"{1e6 * costs.train_s_per_timestep:.0f} s per 1e6 timesteps, "
        f"{costs.eval_s_per_episode:.2f} s per evaluation episode, "
        f"{costs.analysis_s_per_episode:.3f} s per analysed episode, "
        f"{costs.overhead_s:.0f} s per job."))
    paper = preset("paper")
    rows = []
    for nodes in ESTIMATE_NODES:
        est = estimate_wall_time(paper, costs, nodes=nodes)
        rows.append((nodes, est.jobs, f"{est.core_hours:.0f}", format_seconds(est.wall_s)))
    doc.table(("nodes (1 job each)", "jobs", "core-hours", "wall time of the paper grid"),
              rows)


def _notes(doc: Document) -> None:
    doc.add(Heading("Conventions"), Bullets((
        "A model is successful if it rolls in at least 75 % of its evaluation episodes "
        "(paper: 30 of 40); the authors' later tools use > 75 %.",
        "Roll duration: episode start to first sample with rho >= 0.5, successful "
        "episodes only; the policy is deterministic, evaluation seeds 1000, 1001, ...",
        "Pattern statistics use the first pattern episodes of each model's trained "
        "embodiment; movement shares are renormalised over A-F ('other' and "
        "'undetermined' dropped), as the authors do before computing JSDs.",
        "JSDs are given in nats (the authors' natural log, so the paper's 0.3 applies) "
        "and bits (bounded by 1, as the paper's wording assumes).",
        "K16 movement rows: 'corrected' swaps the age groups of the authors' hard-coded "
        "rows (consistent with K16's roll counts); 'paper' keeps the authors' labelling. "
        "Fig. 4 uses 'corrected'; the JSD table lists both.",
    )))


# -- entry point -----------------------------------------------------------------------
def _load_spec(exp_dir: Path) -> ExperimentSpec:
    path = exp_dir / SPEC_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: {exp_dir} is neither an experiment nor "
                                "a results folder (run `infantroll experiment run SPEC "
                                "--out DIR` first)")
    return read_spec_file(path)


def _run_versions(exp_dir: Path) -> dict[str, str] | None:
    """Versions of a finished run of an experiment folder (None: no run has any)."""
    for meta in sorted((exp_dir / "runs").glob("*/meta.json")):
        try:
            versions = json.loads(meta.read_text()).get("versions")
        except (OSError, json.JSONDecodeError):
            continue
        if versions:
            return versions
    return None


def results_of(path: Path | str) -> Path:
    """The results folder behind ``path`` (a results folder, or an experiment folder).

    An experiment folder made before results folders existed gets one, from its run
    folders, so that every report is built from the same compact tables.

    Raises
    ------
    FileNotFoundError
        If ``path`` is neither.
    """
    from infantroll.experiments.jobs import expand_jobs, is_done

    path = Path(path).resolve()
    check_whole(path)
    if is_results_folder(path):
        return path
    spec = _load_spec(path)
    results = results_dir_for(path)
    if not is_results_folder(results):
        claim_results(results, spec, versions=_run_versions(path))
        jobs = expand_jobs(spec, path)
        sync_results(spec, jobs, results, [j.job_id for j in jobs if is_done(j)])
    return results


def build_report(exp_dir: Path, tables: Tables, spec: ExperimentSpec, *,
                 assignment: str = "corrected", out: Path | None = None,
                 experiment: Path | None = None) -> Document:
    """The report document; figures are written into ``out`` (default ``exp_dir/report``).

    ``exp_dir`` is the results folder the tables come from; ``experiment`` the
    experiment folder whose run folders the inspector views replay (None: ``exp_dir``).
    """
    out = out or exp_dir / REPORT_DIR
    doc = Document(f"infantroll study report: {spec.name}")
    doc.add(Paragraph("Reproduction of Philipp, López & Triesch (ICDL 2026), 'Embodiment "
                      "Shapes Rolling Behavior in a Multimodal Infant Model', from the "
                      f"compact results in {exp_dir.name}/."))
    _overview(doc, spec, tables)
    _findings(doc, tables)
    _figures(doc, tables, out, assignment)
    _switch_panels(doc, tables, out)
    _exploration(doc, tables, out)
    _timings(doc, tables)
    _sensitivity(doc, tables, out)
    # The inspector replays trajectories, which only the run folders hold.
    _views(doc, experiment or exp_dir, tables, out)
    _failures(doc, tables)
    _costs(doc, tables)
    _notes(doc)
    return doc


def write_report(path: Path | str, *, assignment: str = "corrected",
                 out: Path | str | None = None) -> Path:
    """Write every paper figure (PNG and PDF), ``report.md`` and ``report.html``.

    Parameters
    ----------
    path : pathlib.Path or str
        A results folder, or an experiment folder (its results folder is read).
    assignment : {"corrected", "paper"}
        K16 movement-row assignment used in Fig. 4.
    out : pathlib.Path, str or None
        Report folder; default ``report/`` in ``path``.

    Returns
    -------
    pathlib.Path
        The report folder.

    Raises
    ------
    FileNotFoundError
        If ``path`` is neither an experiment nor a results folder.
    """
    path = Path(path).resolve()
    results = results_of(path)
    spec, tables = load_results(results)
    out = Path(out).resolve() if out is not None else path / REPORT_DIR
    doc = build_report(results, tables, spec, assignment=assignment, out=out,
                       experiment=None if path == results else path)
    atomic_write_text(out / REPORT_MD_FILE, doc.markdown())
    atomic_write_text(out / REPORT_HTML_FILE, doc.html())
    return out
