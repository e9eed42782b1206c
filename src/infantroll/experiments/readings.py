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
file says which runs it covers.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

from infantroll.analysis.pipeline import AnalysisOptions
from infantroll.analysis.readings import (
    READINGS,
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
                   base: AnalysisOptions | None = None) -> Path:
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

    Returns
    -------
    pathlib.Path
        The ``readings/`` folder.
    """
    runs = sorted(Path(p) for p in run_dirs)
    rolls, reasons = relabel_rolls(runs, readings, base=base)
    out = Path(results) / READINGS_DIR
    infos = [run_info(p) for p in runs]
    ages = sorted({i.body_age for i in infos})
    coverage: dict[str, Any] = {
        "commit": commit,
        "runs": [p.name for p in runs],
        "seeds_by_age": {f"{age:g}": seed_ranges(i.seed for i in infos if i.body_age == age)
                         for age in ages},
        "skipped": sorted(Path(p).name for p in skipped),
        "n_rolls": int(len(rolls)),
        "base_settings": asdict(base or AnalysisOptions()),
        "readings": reading_parameters(readings),
        "files": {"shares": READING_SHARES_FILE, "reasons": READING_REASONS_FILE,
                  "rolls": READING_ROLLS_FILE},
    }
    atomic_write_text(out / READING_ROLLS_FILE, rolls.to_csv(index=False))
    atomic_write_text(out / READING_REASONS_FILE, reason_counts(reasons).to_csv(index=False))
    atomic_write_text(out / READING_SHARES_FILE,
                      reading_shares(rolls, readings).to_csv(index=False))
    # Last: a coverage file names a complete set of the files above.
    atomic_write_text(out / READING_COVERAGE_FILE, json.dumps(coverage, indent=2) + "\n")
    return out
