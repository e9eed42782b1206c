"""Every reading of the movement-pattern method, re-measured on recorded trajectories.

The compact results keep one row per roll under the analysis defaults; they do not keep
the midpoints of fits that are not determined, nor the trajectories. These functions
re-label the rolls of evaluated run folders (``eval/<embodiment>/trajectories.npz``)
under each named reading of :data:`READINGS`, with the analysis itself
(:func:`~infantroll.analysis.pipeline.analyze_episode`: one classifier, one fit), and
say for every roll outside A-F why: which limb, which rule.

Readings (:data:`READINGS`, each a change of
:class:`~infantroll.analysis.pipeline.AnalysisOptions` from the defaults)
---------------------------------------------------------------------------
``paper``
    The defaults: the paper's wording of leading / following (what ``analyze`` writes).
``code``
    The authors' code's reversed wording (``timing_convention="code"``).
``authors_undetermined``
    The authors' labelling of a fit that is not determined: its midpoint is used
    anyway (``undetermined_timing="fit_midpoint"``, timing source
    ``"undetermined_fit"``), so no roll is ``undetermined``; paper's wording.
``authors_undetermined_code``
    Both of the authors' choices: their code's labelling as far as these two go.
``authors_code``
    As close to the authors' code as the analysis settings reach: ``authors_undetermined_code``
    with their logit regression (``fit_method="logit"``) after resampling to 60 Hz
    (``resample_hz=60``). Their stationary test (``|mean v|`` instead of the mean
    speed) is not among the settings; the two agree when a limb moves one way within
    the window.
``authors_code_loose``
    ``authors_code`` with the newest code's F rule (``f_rule="loose"``: every roll
    without a stationary ipsilateral limb is F).
``crop_x1.5``, ``crop_x2``
    1.5 and 2 times the samples before side-lying (``crop_scale``), at most the whole
    episode.
``window_41.5ms``
    The window read as 83 ms in all, i.e. T_TR +- 41.5 ms (``window_s=0.0415``),
    instead of 83 ms on each side.
``rate_50hz``
    50 Hz by decimation (``resample_hz=50``: at an integer divisor of the 100 Hz
    rate the linear resampling keeps every second sample).

Reasons (:func:`outside_reasons`)
---------------------------------
An ``undetermined`` roll gets one reason per limb whose timing is undetermined: the rule
``"fit not determined: <why there is no velocity peak>"`` (one of
:data:`~infantroll.analysis.limbs.PEAK_FAILURES`) and the fit's own reason in kinds
(:data:`~infantroll.analysis.sigmoid.FIT_REASON_KINDS`). An ``other`` roll gets one
reason per limb whose timing no A-F row allows (``"<timing> in no A-F row"``), or a
single ``"combination in no A-F row"`` (limb ``"all"``) when every limb's timing
appears in some row but in none together.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis.limbs import main_excursion, oriented_limbs, velocity_peak_failure
from infantroll.analysis.patterns import (
    ALLOWED_TIMINGS,
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    TIMED_LIMBS,
    UNDETERMINED,
    UNDETERMINED_FIT,
)
from infantroll.analysis.pipeline import (
    AnalysisOptions,
    analysed_series,
    analyze_episode,
    find_evaluations,
)
from infantroll.analysis.sigmoid import fit_reason_kinds
from infantroll.rollouts.records import EvaluationRecord, actions_of, load_evaluation
from infantroll.runfolder import RunFolder

#: Each reading as its change of the analysis defaults (module docstring).
READINGS: Mapping[str, Mapping[str, Any]] = MappingProxyType({
    "paper": MappingProxyType({}),
    "code": MappingProxyType({"timing_convention": "code"}),
    "authors_undetermined": MappingProxyType({"undetermined_timing": "fit_midpoint"}),
    "authors_undetermined_code": MappingProxyType({"undetermined_timing": "fit_midpoint",
                                                   "timing_convention": "code"}),
    "authors_code": MappingProxyType({"undetermined_timing": "fit_midpoint",
                                      "timing_convention": "code", "fit_method": "logit",
                                      "resample_hz": 60.0}),
    "authors_code_loose": MappingProxyType({"undetermined_timing": "fit_midpoint",
                                            "timing_convention": "code",
                                            "fit_method": "logit", "resample_hz": 60.0,
                                            "f_rule": "loose"}),
    "crop_x1.5": MappingProxyType({"crop_scale": 1.5}),
    "crop_x2": MappingProxyType({"crop_scale": 2.0}),
    "window_41.5ms": MappingProxyType({"window_s": 0.0415}),
    "rate_50hz": MappingProxyType({"resample_hz": 50.0}),
})
#: The readings of the labelling itself (wording, undetermined fits), set beside the
#: authors' A-F shares.
LABELLING_READINGS: tuple[str, ...] = ("paper", "code", "authors_undetermined",
                                       "authors_undetermined_code", "authors_code",
                                       "authors_code_loose")
#: The readings that vary one measurement setting of the ``paper`` reading.
SENSITIVITY_READINGS: tuple[str, ...] = tuple(r for r in READINGS
                                              if r not in LABELLING_READINGS)
#: Rule of an ``other`` roll in which every limb's timing is allowed, but not together.
COMBINATION_RULE = "combination in no A-F row"
#: Limb of :data:`COMBINATION_RULE` (the whole roll).
ALL_LIMBS = "all"
#: Columns of :func:`relabel_rolls`'s roll table before the reading columns.
ROLL_KEYS: tuple[str, ...] = ("run", "seed", "age", "embodiment", "actions", "episode")


@dataclass(frozen=True)
class Reason:
    """Why one roll is ``undetermined`` or ``other`` under one reading: limb and rule."""

    limb: str
    rule: str
    fit_reason: str  #: the fit's reason in kinds (``"; "``-joined), "" for ``other``


def reading_options(name: str, base: AnalysisOptions | None = None) -> AnalysisOptions:
    """The analysis settings of the reading ``name`` (:data:`READINGS`) from ``base``."""
    if name not in READINGS:
        raise ValueError(f"unknown reading {name!r}; expected one of {list(READINGS)}")
    return replace(base or AnalysisOptions(), **READINGS[name])


def outside_reasons(row: Mapping[str, Any],
                    peak_failures: Mapping[str, str | None]) -> list[Reason]:
    """Why the roll of ``row`` (an :func:`analyze_episode` row) is outside A-F.

    Parameters
    ----------
    row : mapping
        ``movement``, ``timing_<limb>`` (in the reading's wording) and
        ``fit_reason_<limb>`` of one classified roll.
    peak_failures : mapping of str to str or None
        Per limb whose timing is undetermined, why it has no velocity peak
        (:func:`~infantroll.analysis.limbs.velocity_peak_failure`).

    Returns
    -------
    list of Reason
        Empty for a roll in A-F (module docstring).
    """
    movement = row["movement"]
    if movement == UNDETERMINED:
        out = []
        for limb in TIMED_LIMBS:
            if row[f"timing_{limb}"] != UNDETERMINED:
                continue
            failure = peak_failures.get(limb) or "no velocity peak"
            kinds = fit_reason_kinds(row.get(f"fit_reason_{limb}") or "")
            out.append(Reason(limb, f"fit not determined: {failure}", "; ".join(kinds)))
        return out
    if movement != OTHER_MOVEMENT:
        return []
    broken = [Reason(limb, f"{row[f'timing_{limb}']} in no A-F row", "")
              for limb in TIMED_LIMBS if row[f"timing_{limb}"] not in ALLOWED_TIMINGS[limb]]
    return broken or [Reason(ALL_LIMBS, COMBINATION_RULE, "")]


def _peak_failures(record: EvaluationRecord, index: int, row: Mapping[str, Any],
                   opts: AnalysisOptions) -> dict[str, str | None]:
    """Why each undetermined limb of a classified roll has no velocity peak."""
    limbs = [limb for limb in TIMED_LIMBS if row[f"timing_{limb}"] == UNDETERMINED]
    if not limbs:
        return {}
    # The series and orientation classify_roll used, so the peaks are the ones it sought.
    t, lateral = analysed_series(record, index, options=opts)
    _, oriented, _ = oriented_limbs(t, lateral, cutoff_hz=opts.cutoff_hz,
                                    direction=row["direction"])
    return {limb: velocity_peak_failure(t, oriented[limb], main_excursion(oriented[limb]) or 1)
            for limb in limbs}


def relabel_record(record: EvaluationRecord, options: AnalysisOptions
                   ) -> tuple[list[dict[str, Any]], list[list[Reason]]]:
    """Every successful episode of ``record`` labelled under ``options``.

    Returns
    -------
    tuple
        Per successful episode, ``{episode, classified, included, movement,
        n_samples, n_undetermined_fits, reason}`` (``movement`` None unless classified;
        ``n_samples``: samples analysed, before any resampling;
        ``n_undetermined_fits``: limbs timed by the midpoint of a fit that is not
        determined) and the roll's :class:`Reason` list (empty unless it is included
        and outside A-F).
    """
    rows, reasons = [], []
    for index in range(record.n_episodes):
        if not bool(record.episodes["success"].iloc[index]):
            continue
        row = analyze_episode(record, index, options=options)
        n_fit = sum(row[f"timing_source_{limb}"] == UNDETERMINED_FIT for limb in TIMED_LIMBS)
        rows.append({"episode": index, "classified": bool(row["classified"]),
                     "included": bool(row["included"]), "movement": row["movement"],
                     "n_samples": int(row["n_samples"]),
                     "n_undetermined_fits": int(n_fit), "reason": row["reason"]})
        outside = row["included"] and row["movement"] in (UNDETERMINED, OTHER_MOVEMENT)
        reasons.append(outside_reasons(row, _peak_failures(record, index, row, options))
                       if outside else [])
    return rows, reasons


@dataclass(frozen=True)
class RunInfo:
    """What the readings need to know of one run folder: its name, seed and age."""

    path: Path
    run: str
    seed: int
    body_age: float
    actuation_age: float


def run_info(run_dir: Path | str) -> RunInfo:
    """Name, seed and trained ages of a run folder, from its ``config.toml``."""
    folder = RunFolder(Path(run_dir))
    config = tomllib.loads(folder.config.read_text(encoding="utf-8"))
    env = config.get("env", {})
    body = float(env["body_age"])
    act = env.get("actuation_age")
    return RunInfo(folder.path, folder.path.name, int(config.get("seed", 0)), body,
                   body if act is None else float(act))


def trained_evaluations(info: RunInfo) -> dict[str, Path]:
    """The run's evaluations at its trained embodiment, in either action mode."""
    from infantroll.rollouts.records import parse_embodiment

    out = {}
    for name, path in find_evaluations(info.path).items():
        try:
            ages = parse_embodiment(name)
        except ValueError:
            continue
        if ages == (info.body_age, info.actuation_age):
            out[name] = path
    return out


def relabel_rolls(run_dirs: Iterable[Path | str], readings: Sequence[str] = tuple(READINGS),
                  *, base: AnalysisOptions | None = None
                  ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Re-label every roll of ``run_dirs`` under each of ``readings``.

    Parameters
    ----------
    run_dirs : iterable of pathlib.Path or str
        Evaluated run folders (``config.toml`` and ``eval/<embodiment>/``); only the
        evaluations at the trained embodiment are read (:func:`trained_evaluations`).
    readings : sequence of str
        Names from :data:`READINGS`.
    base : AnalysisOptions or None
        The settings the readings change; None: the analysis defaults.

    Returns
    -------
    tuple of pandas.DataFrame
        ``rolls``: one row per successful episode, the :data:`ROLL_KEYS` then per
        reading its label (the movement pattern of an included roll; "" for a roll the
        reading excludes or cannot classify), ``<reading>_samples`` (samples analysed)
        and ``<reading>_undetermined_fits``.
        ``reasons``: one row per reason of an included roll outside A-F: the roll keys,
        ``reading``, ``movement``, ``limb``, ``rule``, ``fit_reason``.
    """
    options = {name: reading_options(name, base) for name in readings}
    keyed: dict[tuple[Any, ...], dict[str, Any]] = {}
    reason_rows = []
    for run_dir in run_dirs:
        info = run_info(run_dir)
        for name, path in trained_evaluations(info).items():
            record = load_evaluation(path)
            keys = (info.run, info.seed, info.body_age, name, actions_of(name))
            for reading, opts in options.items():
                rows, reasons = relabel_record(record, opts)
                for row, why in zip(rows, reasons, strict=True):
                    roll = keyed.setdefault((*keys, row["episode"]),
                                            dict(zip(ROLL_KEYS, (*keys, row["episode"]),
                                                     strict=True)))
                    roll[reading] = row["movement"] if row["included"] else ""
                    roll[f"{reading}_samples"] = row["n_samples"]
                    roll[f"{reading}_undetermined_fits"] = row["n_undetermined_fits"]
                    reason_rows += [{**dict(zip(ROLL_KEYS, (*keys, row["episode"]),
                                                strict=True)),
                                     "reading": reading, "movement": row["movement"],
                                     "limb": r.limb, "rule": r.rule,
                                     "fit_reason": r.fit_reason} for r in why]
    columns = [*ROLL_KEYS, *(c for r in readings
                             for c in (r, f"{r}_samples", f"{r}_undetermined_fits"))]
    reason_columns = [*ROLL_KEYS, "reading", "movement", "limb", "rule", "fit_reason"]
    return (pd.DataFrame(list(keyed.values()), columns=columns),
            pd.DataFrame(reason_rows, columns=reason_columns))


def seed_ranges(seeds: Iterable[int]) -> str:
    """Seeds as runs of consecutive values, e.g. ``"0-3 7 16-35"``."""
    values = sorted({int(s) for s in seeds})
    parts = []
    i = 0
    while i < len(values):
        j = i
        while j + 1 < len(values) and values[j + 1] == values[j] + 1:
            j += 1
        parts.append(str(values[i]) if i == j else f"{values[i]}-{values[j]}")
        i = j + 1
    return " ".join(parts)


def reading_shares(rolls: pd.DataFrame, readings: Sequence[str] = tuple(READINGS)
                   ) -> pd.DataFrame:
    """Per reading, age and action mode: included rolls by movement label.

    Returns
    -------
    pandas.DataFrame
        ``reading``, ``age``, ``actions``, ``n_runs``, ``seeds`` (the runs with rolls
        in the row, as ranges), ``n_rolls`` (included under the reading), ``share_AF``,
        ``share_other``, ``share_undetermined`` (NaN without rolls), ``n_<pattern>``
        for A-F, ``n_other``, ``n_undetermined``, ``n_undetermined_fits`` (rolls
        labelled with at least one midpoint of a fit that is not determined) and
        ``median_samples`` (samples analysed per included roll, before resampling: a
        longer crop is at most the whole episode).
    """
    out = []
    for reading in readings:
        for (age, actions), sub in rolls.groupby(["age", "actions"], sort=True):
            labels = sub[reading].fillna("")
            inc = sub[labels != ""]
            lab = labels[labels != ""]
            n = len(lab)
            counts = {p: int((lab == p).sum()) for p in (*MOVEMENT_PATTERNS, OTHER_MOVEMENT,
                                                        UNDETERMINED)}
            n_af = sum(counts[p] for p in MOVEMENT_PATTERNS)

            def share(k: int, n: int = n) -> float:
                return k / n if n else float("nan")

            out.append({
                "reading": reading, "age": float(age), "actions": actions,
                "n_runs": int(sub["run"].nunique()), "seeds": seed_ranges(sub["seed"]),
                "n_rolls": n, "share_AF": share(n_af),
                "share_other": share(counts[OTHER_MOVEMENT]),
                "share_undetermined": share(counts[UNDETERMINED]),
                **{f"n_{p}": c for p, c in counts.items()},
                "n_undetermined_fits": int(
                    (inc[f"{reading}_undetermined_fits"] > 0).sum()),
                "median_samples": (float(inc[f"{reading}_samples"].median()) if n
                                   else float("nan")),
            })
    return pd.DataFrame(out)


#: The columns a reason is counted by (:func:`reason_counts`).
REASON_KEYS: tuple[str, ...] = ("reading", "age", "actions", "movement", "limb", "rule",
                                "fit_reason")


def reason_counts(reasons: pd.DataFrame) -> pd.DataFrame:
    """Reasons counted by reading, age, action mode, movement label, limb and rule.

    Returns
    -------
    pandas.DataFrame
        ``reading``, ``age``, ``actions``, ``movement``, ``limb``, ``rule``,
        ``fit_reason``, ``count`` (rolls; a roll counts once per reason), in the
        order of :data:`READINGS` then by count, largest first.
    """
    if reasons.empty:
        return pd.DataFrame(columns=[*REASON_KEYS, "count"])
    return ordered_reason_counts(
        reasons.groupby(list(REASON_KEYS), sort=True).size().rename("count").reset_index())


def ordered_reason_counts(counts: pd.DataFrame) -> pd.DataFrame:
    """Reason counts (grouped by :data:`REASON_KEYS`) in :func:`reason_counts`' order.

    So that counts summed over two sets of runs come out as one count of both.
    """
    order = {r: i for i, r in enumerate(READINGS)}
    counts["_order"] = counts["reading"].map(order).fillna(len(order))
    counts = counts.sort_values(["_order", "age", "actions", "count"],
                                ascending=[True, True, True, False], kind="stable")
    return counts.drop(columns="_order").reset_index(drop=True)


def reading_parameters(readings: Sequence[str] = tuple(READINGS)) -> dict[str, dict[str, Any]]:
    """Each reading's changed settings, for the record of what was measured."""
    return {name: {k: (float(v) if isinstance(v, float | np.floating) else v)
                   for k, v in READINGS[name].items()} for name in readings}
