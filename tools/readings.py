"""Re-measure every reading of the movement method on an experiment's run folders.

Reads the 6- and 9-month run folders of an experiment folder that exist on this
machine (``runs/age6_seed*/`` and ``runs/age9_seed*/`` with ``eval/`` inside), re-labels
their rolls under every reading (infantroll.analysis.readings) and writes
``readings/shares.csv``, ``reasons.csv``, ``rolls.csv`` and ``coverage.json`` into the
results folder (infantroll.experiments.readings), which the reproduction document then
shows::

    PYTHONPATH=src python tools/readings.py /work/runs/reproduction --results results/reproduction
    # a later sitting's runs, added to those read before:
    PYTHONPATH=src python tools/readings.py /work/runs/reproduction \
        --results results/reproduction --add
    PYTHONPATH=src python -m infantroll report results/reproduction --markdown docs/reproduction.md

Read-only on the run folders; run it only after their training and evaluation finished.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    """Parse the command line, re-label the runs, write the files; the exit status."""
    from infantroll.analysis.readings import READINGS
    from infantroll.experiments.readings import (
        DEFAULT_RUN_PATTERNS,
        reading_runs,
        write_readings,
    )
    from infantroll.experiments.results import results_dir_for
    from infantroll.train.provenance import git_commit

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("experiment", type=Path, help="experiment folder (holds runs/)")
    parser.add_argument("--results", type=Path, default=None,
                        help="results folder to write readings/ into (default: the "
                             "experiment's own)")
    parser.add_argument("--runs", nargs="+", default=list(DEFAULT_RUN_PATTERNS),
                        help="run folder name patterns under runs/ (default: %(default)s)")
    parser.add_argument("--readings", nargs="+", default=list(READINGS),
                        choices=list(READINGS), help="readings to measure (default: all)")
    parser.add_argument("--add", action="store_true",
                        help="add these runs to the readings already in the results "
                             "folder (runs not read before; same readings), as when a "
                             "study's sittings ran on machines that kept no run folders")
    args = parser.parse_args(argv)
    runs, skipped = reading_runs(args.experiment, args.runs)
    if not runs:
        print(f"no evaluated run folders matching {args.runs} under "
              f"{args.experiment / 'runs'}", file=sys.stderr)
        return 2
    results = args.results or results_dir_for(args.experiment)
    try:
        out = write_readings(results, runs, commit=git_commit(), readings=args.readings,
                             skipped=skipped, add=args.add)
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"wrote {out} from {len(runs)} runs ({len(skipped)} not readable)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
