"""The Fig. 7 sweep in ``docs/reproduction.md``, from the sweep's own results folder.

The sweep is a study of its own (``reproduction_sweep``, its results beside the
reproduction's in ``results/reproduction_sweep``): a results folder holds one study, and
the reproduction's spec has no sweep. Per swept value: the share of successful models with
a Wilson interval, and the median timesteps to 70 % training success with a bootstrap
interval over models. A model that never reached 70 % counts as the budget (as in the
``toward_infants`` document), so a median is a lower bound where fewer than half the
models reached it; the row says how many did.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from infantroll.experiments.results_files import is_results_folder
from infantroll.experiments.spec import ExperimentSpec
from infantroll.report.claims import alpha_choice, lr_choice, selected_alpha_success
from infantroll.report.document import Document, Heading, Paragraph, shown_folder, span
from infantroll.report.document import percent as _pct
from infantroll.report.intervals import bootstrap_models, pooled_statistic, wilson
from infantroll.report.measures import done_runs

Tables = Mapping[str, pd.DataFrame]
#: The sweep study's spec, its tables and its folder as the document names it.
SweepResults = tuple[ExperimentSpec, Tables, str]

#: The sweep's results folder, beside the reproduction's.
SWEEP_FOLDER = "reproduction_sweep"


def sweep_folder(results: Path) -> Path | None:
    """The sweep's results folder beside ``results``, or None where there is none."""
    folder = results.parent / SWEEP_FOLDER
    return folder if is_results_folder(folder) else None


def sweep_beside(results: Path) -> SweepResults | None:
    """The sweep study beside ``results`` as the reproduction document shows it, or None."""
    from infantroll.experiments.results import load_results

    folder = sweep_folder(results)
    if folder is None:
        return None
    spec, tables = load_results(folder)
    return spec, tables, shown_folder(folder)


def _steps(x: float) -> str:
    return "n/a" if pd.isna(x) else f"{x / 1e3:.0f}k"


def sweep_rows(tables: Tables, budget: int,
               planned: Mapping[str, int] | None = None) -> list[tuple[str, ...]]:
    """One row per swept value: value, models, successful models, time to 70 %.

    ``budget`` is the runs' training budget: the time of a model that never reached 70 %.
    ``planned``: the models the spec plans per condition; a value with fewer says how
    many of them are done, one with none gets a row that says so (without ``planned``
    it is left out).
    """
    runs = done_runs(tables)
    planned = planned or {}
    rows: list[tuple[str, ...]] = []
    for r in tables["sweep"].itertuples():
        parameter = "alpha" if r.parameter == "alpha" else "learning rate"
        value = f"{r.value:g}" + (" (selected)" if r.selected else "")
        of = runs[runs["condition"] == r.condition]
        want = planned.get(r.condition)
        if of.empty:
            if want:
                rows.append((parameter, value, f"none of {want} planned run yet", "n/a",
                             "n/a", "n/a"))
            continue
        ok = of["successful_model"].fillna(False).astype(bool)
        k, n = int(ok.sum()), len(of)
        done = f" ({n} of {want} planned)" if want and n < want else ""
        low, high = wilson(k, n)
        reached = of["first_70_timestep"]
        steps = reached.fillna(budget).to_numpy(dtype=float)
        median = float(np.median(steps))
        lo, hi = bootstrap_models(len(steps), pooled_statistic([np.array([x]) for x in steps],
                                                               np.median))
        rows.append((
            parameter, value, f"{k}/{n} = {_pct(k / n)}{done}", span(low, high, _pct),
            f"{_steps(median)} ({int(reached.notna().sum())}/{n} reached)",
            span(lo, hi, _steps)))
    return rows


def sweep_section(doc: Document, spec: ExperimentSpec, tables: Tables,
                  source: str) -> None:
    """Add the sweep's table and its three claims to ``doc``."""
    age = f" at {spec.sweep.body_age:g} months" if spec.sweep is not None else ""
    planned = {c.name: len(c.seeds) for c in spec.all_conditions()}
    done = int(done_runs(tables)["condition"].isin(list(planned)).sum())
    total = sum(planned.values())
    doc.add(Heading("Fig. 7: the hyperparameter sweep"))
    if done < total:
        doc.add(Paragraph(f"**Incomplete: {done} of the {total} planned runs are in "
                          f"`{source}`.** The rows are of the models done so far, whose "
                          "intervals are wider than the full sweep's will be; a claim is "
                          "consistent only once every value it compares has models."))
    doc.add(Paragraph(f"From `{source}` (the study `{spec.name}`: its own models{age}, the "
                      "selected value included, each evaluated on "
                      f"{spec.evaluation.episodes} deterministic episodes of its trained "
                      "embodiment). Time to 70 %: the first logged timestep at which "
                      "training success reached 70 %; a model that never did counts as "
                      f"the budget ({spec.total_timesteps:,} timesteps), so a median is a "
                      "lower bound where fewer than half reached it. Claims: alpha 0.02 is "
                      "the highest value with > 90 % if its Wilson interval lies wholly "
                      "above 90 % and every larger alpha's wholly below (either wholly on "
                      "the wrong side: not reproduced); the paper gives no rule for the "
                      "learning rate's \"best balance\", so ours compares 3e-4 with each "
                      "other rate, end performance first (successful models, Fisher) and "
                      "training speed second (time to 70 %, Mann-Whitney): consistent if "
                      "every other rate is significantly worse, not reproduced if one is "
                      "significantly better, else undecided."))
    doc.table(("parameter", "value", "successful models", "95 % interval",
               "median time to 70 %", "95 % interval"),
              sweep_rows(tables, spec.total_timesteps, planned))
    doc.table(("figure", "claim", "paper", "sweep", "verdict"),
              [(f.figure, f.claim, f.paper, f.ours, f.verdict)
               for f in (selected_alpha_success(tables), alpha_choice(tables),
                         lr_choice(tables))])
