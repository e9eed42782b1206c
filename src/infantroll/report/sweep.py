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


def sweep_rows(tables: Tables, budget: int) -> list[tuple[str, ...]]:
    """One row per swept value: value, models, successful models, time to 70 %.

    ``budget`` is the runs' training budget: the time of a model that never reached 70 %.
    """
    runs = tables["runs"]
    rows: list[tuple[str, ...]] = []
    for r in tables["sweep"].itertuples():
        of = runs[runs["condition"] == r.condition]
        if of.empty:
            continue
        ok = of["successful_model"].fillna(False).astype(bool)
        k, n = int(ok.sum()), len(of)
        low, high = wilson(k, n)
        reached = of["first_70_timestep"]
        steps = reached.fillna(budget).to_numpy(dtype=float)
        median = float(np.median(steps))
        lo, hi = bootstrap_models(len(steps), pooled_statistic([np.array([x]) for x in steps],
                                                               np.median))
        rows.append((
            "alpha" if r.parameter == "alpha" else "learning rate",
            f"{r.value:g}" + (" (selected)" if r.selected else ""),
            f"{k}/{n} = {_pct(k / n)}", span(low, high, _pct),
            f"{_steps(median)} ({int(reached.notna().sum())}/{n} reached)",
            span(lo, hi, _steps)))
    return rows


def sweep_section(doc: Document, spec: ExperimentSpec, tables: Tables,
                  source: str) -> None:
    """Add the sweep's table and its three claims to ``doc``."""
    age = f" at {spec.sweep.body_age:g} months" if spec.sweep is not None else ""
    doc.add(Heading("Fig. 7: the hyperparameter sweep"),
            Paragraph(f"From `{source}` (the study `{spec.name}`: its own models{age}, the "
                      "selected value included, each evaluated on "
                      f"{spec.evaluation.episodes} deterministic episodes of its trained "
                      "embodiment). Time to 70 %: the first logged timestep at which "
                      "training success reached 70 %; a model that never did counts as "
                      f"the budget ({spec.total_timesteps:,} timesteps), so a median is a "
                      "lower bound where fewer than half reached it."))
    doc.table(("parameter", "value", "successful models", "95 % interval",
               "median time to 70 %", "95 % interval"),
              sweep_rows(tables, spec.total_timesteps))
    doc.table(("figure", "claim", "paper", "sweep", "verdict"),
              [(f.figure, f.claim, f.paper, f.ours, f.verdict)
               for f in (selected_alpha_success(tables), alpha_choice(tables),
                         lr_choice(tables))])
