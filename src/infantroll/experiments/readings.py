"""The readings of the movement method, re-measured on an experiment's run folders.

:func:`write_readings` re-labels the rolls of the evaluated run folders that exist on
this machine (:func:`~infantroll.analysis.readings.relabel_rolls`) and writes into the
results folder's ``readings/`` (``tools/readings.py``; the report reads them):

``shares.csv``
    :func:`~infantroll.analysis.readings.reading_shares`: per reading, age and action
    mode the included rolls by movement label, and the runs (seeds) they come from.
``reasons.csv``
    :func:`~infantroll.analysis.readings.reason_counts`: why rolls are ``undetermined``
    or ``other``, by limb and rule.
``rolls.csv``
    One row per roll, its label under every reading.
``coverage.json``
    The code commit, each reading's settings, the runs read (and their seeds by
    trained body age) and those skipped.

Only the runs whose folders (with ``eval/``) are on this machine can be read, so every
file says which runs it covers. A study trained over several sittings on machines that
do not keep their run folders adds each sitting's runs to the files already there
(``add=True``; ``tools/readings.py --add``): the files are then those of one measurement
of all the runs, and ``coverage.json`` names the commit that read each.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd

from infantroll.analysis.pipeline import AnalysisOptions
from infantroll.analysis.readings import (
    READINGS,
    REASON_KEYS,
    ordered_reason_counts,
    reading_parameters,
    reading_shares,
    reason_counts,
    relabel_rolls,
    run_info,
    seed_ranges,
)
from infantroll.atomic import atomic_write_text
from infantroll.runfolder import (
    CONFIG_FILE,
    EVAL_DIR,
    READING_COVERAGE_FILE,
    READING_REASONS_FILE,
    READING_ROLLS_FILE,
    READING_SHARES_FILE,
    READINGS_DIR,
    RUNS_DIR,
    TRAJECTORIES_FILE,
)

#: The run folders read by default: the 6- and 9-month runs of the reproduction study.
DEFAULT_RUN_PATTERNS: tuple[str, ...] = ("age6_seed*", "age9_seed*")


def readable(run_dir: Path) -> bool:
    """True if ``run_dir`` has a config and at least one recorded evaluation."""
    return (run_dir / CONFIG_FILE).is_file() and any(
        (run_dir / EVAL_DIR).glob(f"*/{TRAJECTORIES_FILE}"))


def reading_runs(exp_dir: Path | str, patterns: Sequence[str] = DEFAULT_RUN_PATTERNS
                 ) -> tuple[list[Path], list[Path]]:
    """The run folders of ``exp_dir/runs/`` matching ``patterns``: readable and not.

    Returns
    -------
    tuple of list of pathlib.Path
        Folders with a config and trajectories (:func:`readable`), and the others
        (still training, not evaluated, or their evaluation removed).
    """
    found = sorted({p for pattern in patterns for p in (Path(exp_dir) / RUNS_DIR).glob(pattern)
                    if p.is_dir()})
    return [p for p in found if readable(p)], [p for p in found if not readable(p)]


def write_readings(results: Path | str, run_dirs: Iterable[Path], *, commit: str | None,
                   readings: Sequence[str] = tuple(READINGS),
                   skipped: Iterable[Path] = (),
                   base: AnalysisOptions | None = None, add: bool = False) -> Path:
    """Re-label the rolls of ``run_dirs`` and write ``results/readings/`` (atomically).

    Parameters
    ----------
    results : pathlib.Path or str
        The results folder; ``readings/`` is created in it.
    run_dirs : iterable of pathlib.Path
        Evaluated run folders (:func:`reading_runs`).
    commit : str or None
        The code commit that measured them (recorded in ``coverage.json``).
    readings : sequence of str
        Names from :data:`~infantroll.analysis.readings.READINGS`.
    skipped : iterable of pathlib.Path
        Run folders that were asked for but could not be read (recorded).
    base : AnalysisOptions or None
        Settings the readings change; None: the analysis defaults.
    add : bool
        Keep the runs already in ``readings/`` and add these (none of them read before,
        the same readings and settings): the files become those of one measurement of
        both sets of runs. False: the files hold ``run_dirs`` only.

    Returns
    -------
    pathlib.Path
        The ``readings/`` folder.

    Raises
    ------
    ValueError
        With ``add``, if a run was read before, or the readings or settings differ.
    """
    runs = sorted(Path(p) for p in run_dirs)
    out = Path(results) / READINGS_DIR
    settings = _json(asdict(base or AnalysisOptions()))
    parameters = _json(reading_parameters(readings))
    before = _previous(out, runs, settings, parameters) if add else None
    rolls, reasons = relabel_rolls(runs, readings, base=base)
    counts = reason_counts(reasons)
    infos = [run_info(p) for p in runs]
    seeds: dict[str, set[int]] = {}
    for i in infos:
        seeds.setdefault(f"{i.body_age:g}", set()).add(i.seed)
    read = [p.name for p in runs]
    unread = {Path(p).name for p in skipped}
    earlier: list[dict[str, Any]] = []
    if before is not None:
        old_rolls, old_counts, cov = before
        rolls = pd.concat([old_rolls, rolls], ignore_index=True).sort_values(
            "run", kind="stable", ignore_index=True)
        counts = _summed(old_counts, counts)
        for age, ranges in cov.get("seeds_by_age", {}).items():
            seeds.setdefault(age, set()).update(_seeds_of(ranges))
        earlier = [{"commit": c, "runs": r} for c, r in sittings(cov)]
        read = sorted({*read, *cov.get("runs", [])})
        unread |= set(cov.get("skipped", []))
    coverage: dict[str, Any] = {
        "commit": commit,
        "runs": read,
        "seeds_by_age": {age: seed_ranges(seeds[age])
                         for age in sorted(seeds, key=float)},
        "skipped": sorted(unread - set(read)),
        "n_rolls": int(len(rolls)),
        "base_settings": settings,
        "readings": parameters,
        "files": {"shares": READING_SHARES_FILE, "reasons": READING_REASONS_FILE,
                  "rolls": READING_ROLLS_FILE},
    }
    if earlier:  # the runs read before, by the commit that read them
        coverage["earlier"] = earlier
    atomic_write_text(out / READING_ROLLS_FILE, rolls.to_csv(index=False))
    atomic_write_text(out / READING_REASONS_FILE, counts.to_csv(index=False))
    atomic_write_text(out / READING_SHARES_FILE,
                      reading_shares(rolls, readings).to_csv(index=False))
    # Last: a coverage file names a complete set of the files above.
    atomic_write_text(out / READING_COVERAGE_FILE, json.dumps(coverage, indent=2) + "\n")
    return out


def sittings(coverage: Mapping[str, Any]) -> list[tuple[str | None, list[str]]]:
    """``(commit, runs it read)`` per sitting of a ``coverage.json``, oldest first."""
    earlier = [(e.get("commit"), list(e["runs"])) for e in coverage.get("earlier", [])]
    before = {r for _, runs in earlier for r in runs}
    return [*earlier, (coverage.get("commit"),
                       [r for r in coverage.get("runs", []) if r not in before])]


def _json(values: Any) -> Any:
    """``values`` as ``coverage.json`` holds them (tuples as lists), to compare."""
    return json.loads(json.dumps(values))


def _previous(out: Path, runs: Sequence[Path], settings: Any, parameters: Any
              ) -> tuple[pd.DataFrame, pd.DataFrame, Mapping[str, Any]] | None:
    """The rolls, reason counts and coverage already in ``out``, checked for ``add``."""
    if not (out / READING_COVERAGE_FILE).is_file():
        return None
    cov = json.loads((out / READING_COVERAGE_FILE).read_text(encoding="utf-8"))
    again = sorted({p.name for p in runs} & set(cov.get("runs", [])))
    if again:
        raise ValueError(f"{out} already holds the readings of {', '.join(again)}; "
                         "add only runs not read before, or re-read every run without "
                         "--add")
    if cov.get("readings") != parameters or cov.get("base_settings") != settings:
        raise ValueError(f"{out} was measured with other readings or analysis settings; "
                         "add runs with the same --readings, or re-read every run "
                         "without --add")
    rolls = pd.read_csv(out / READING_ROLLS_FILE)
    counts = pd.read_csv(out / READING_REASONS_FILE, keep_default_na=False)
    return rolls, counts, cov


def _summed(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """Two reason-count tables as one count of both sets of runs."""
    both = pd.concat([a, b], ignore_index=True)
    if both.empty:
        return b
    summed = both.groupby(list(REASON_KEYS), sort=True)["count"].sum().reset_index()
    return ordered_reason_counts(summed)


def _seeds_of(ranges: str) -> set[int]:
    """The seeds of :func:`~infantroll.analysis.readings.seed_ranges`' text."""
    out: set[int] = set()
    for part in ranges.split():
        low, _, high = part.partition("-")
        out.update(range(int(low), int(high or low) + 1))
    return out
