"""How much the pattern conclusions depend on the analysis choices.

:func:`sensitivity_table` re-analyses a run's evaluations under each reasonable
variant of the method, one choice at a time from the paper's defaults, and tabulates
the support and movement distributions and their JSDs against every real-infant
distribution. :func:`write_sensitivity` writes it to ``<run>/analysis/sensitivity.csv``
(``infantroll analyze RUN --sensitivity``). A finding that holds in every row does not
hang on a window, a threshold, a label convention, the F rule, the fit or the rate.

Variants (:data:`VARIANTS`)
---------------------------
``window_s`` 0.05 / 0.083 / 0.12 s; ``threshold_mm_s`` 250 / 300 / 350 mm/s;
``timing_convention`` paper / code; ``f_rule`` strict / loose; ``fit_method`` ours
(bounded least squares) / the authors' logit regression; ``resample_hz`` native 100 Hz
/ 60 Hz.
"""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import pandas as pd

from infantroll.analysis._checks import one_of
from infantroll.analysis.patterns import MOVEMENT_PATTERNS
from infantroll.analysis.pipeline import (
    AnalysisOptions,
    episode_table,
    find_evaluations,
)
from infantroll.analysis.reference import ASSIGNMENTS, DEFAULT_ASSIGNMENT
from infantroll.analysis.summaries import (
    PATTERN_KINDS,
    jsd_table,
    pattern_categories,
    pattern_counts,
)
from infantroll.atomic import atomic_write_text
from infantroll.rollouts.records import actions_of, load_evaluation
from infantroll.runfolder import ANALYSIS_DIR, SENSITIVITY_FILE

DEFAULT_VARIANT = "default"
#: (parameter, values other than the default): every variant changes one setting.
VARIANTS: tuple[tuple[str, tuple[Any, ...]], ...] = (
    ("window_s", (0.05, 0.12)),
    ("threshold_mm_s", (250.0, 350.0)),
    ("timing_convention", ("code",)),
    ("f_rule", ("loose",)),
    ("fit_method", ("logit",)),
    ("resample_hz", (60.0,)),
)


def analysis_variants(
    base: AnalysisOptions | None = None,
) -> list[tuple[str, str, AnalysisOptions]]:
    """``(variant, parameter, options)`` for the default and every one-setting change."""
    base = base or AnalysisOptions()
    known = {f.name for f in fields(AnalysisOptions)}
    out = [(DEFAULT_VARIANT, "", base)]
    for parameter, values in VARIANTS:
        if parameter not in known:
            raise RuntimeError(f"sensitivity variant {parameter!r} is not an AnalysisOptions "
                               "field")
        for value in values:
            if getattr(base, parameter) == value:
                continue
            label = f"{parameter}={value:g}" if isinstance(value, float) else f"{parameter}={value}"
            out.append((label, parameter, replace(base, **{parameter: value})))
    return out


def _distribution_columns(sub: pd.DataFrame, kind: str) -> dict[str, Any]:
    labels = sub.loc[sub["included"].astype(bool), kind]
    counts = pattern_counts(labels, kind)
    total = int(counts.sum())
    row: dict[str, Any] = {"n_rolls": total}
    if kind == "movement":
        row["n_a_to_f"] = int(counts[list(MOVEMENT_PATTERNS)].sum())
    for cat in pattern_categories(kind):
        row[f"share_{cat}"] = counts[cat] / total if total else float("nan")
    return row


def sensitivity_table(
    run_dir: Path | str,
    embodiment: str | None = None,
    *,
    base: AnalysisOptions | None = None,
    assignment: str = DEFAULT_ASSIGNMENT,
) -> pd.DataFrame:
    """One row per analysis variant and distribution (embodiment x pattern kind).

    Parameters
    ----------
    run_dir : pathlib.Path or str
        Run folder with ``eval/<embodiment>/`` evaluations.
    embodiment : str or None
        Only this evaluation (see :func:`~infantroll.analysis.evaluations.find_evaluations`).
    base : AnalysisOptions or None
        Settings the variants depart from; None: the paper's.
    assignment : {"corrected", "paper"}
        K16 movement-row assignment for the JSDs.

    Returns
    -------
    pandas.DataFrame
        ``variant``, ``parameter`` (the changed setting, "" for the default), ``value``,
        ``is_default``, ``embodiment``, ``actions``, ``kind``, ``n_rolls`` (included
        rolls), for movement ``n_a_to_f`` (rolls entering the JSD), ``share_<category>``
        (over included rolls; movement categories include ``other`` and
        ``undetermined``), and per real-infant distribution of that kind
        ``jsd_<study>_<group>`` with ``..._low`` / ``..._high`` (95 % bootstrap) and
        ``few_rolls``.
    """
    one_of(assignment, "assignment", ASSIGNMENTS)
    run_dir = Path(run_dir)
    records = {name: load_evaluation(path)
               for name, path in find_evaluations(run_dir, embodiment).items()}
    rows = []
    for variant, parameter, opts in analysis_variants(base):
        value = getattr(opts, parameter) if parameter else ""
        for name, record in records.items():
            table = episode_table(record, embodiment=name, run=run_dir.name, options=opts)
            jsd = jsd_table(table, assignment=assignment, base=opts.jsd_base)
            for kind in PATTERN_KINDS:
                row: dict[str, Any] = {"variant": variant, "parameter": parameter,
                                       "value": value, "is_default": not parameter,
                                       "embodiment": name, "actions": actions_of(name),
                                       "kind": kind}
                row.update(_distribution_columns(table, kind))
                for r in jsd[jsd["kind"] == kind].itertuples():
                    key = f"jsd_{r.study}_{r.infant_group}"
                    row.update({key: r.jsd, f"{key}_low": r.jsd_low, f"{key}_high": r.jsd_high})
                    row["few_rolls"] = bool(r.few_rolls)
                rows.append(row)
    return pd.DataFrame(rows)


def write_sensitivity(
    run_dir: Path | str,
    embodiment: str | None = None,
    *,
    base: AnalysisOptions | None = None,
    assignment: str = DEFAULT_ASSIGNMENT,
) -> Path:
    """Write :func:`sensitivity_table` to ``<run_dir>/analysis/sensitivity.csv`` (atomic)."""
    table = sensitivity_table(run_dir, embodiment, base=base, assignment=assignment)
    path = Path(run_dir) / ANALYSIS_DIR / SENSITIVITY_FILE
    atomic_write_text(path, table.to_csv(index=False))
    return path
