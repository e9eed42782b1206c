"""Time the analysis of 100 evaluation episodes (target: under 2 s).

Run: PYTHONPATH=src python bench/analysis.py [--episodes N] [--repeat R]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from infantroll.analysis.pipeline import analyze_run, episode_table
from infantroll.analysis.synthetic import PATTERN_LIMBS, synthetic_evaluation
from infantroll.rollouts.records import save_evaluation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    patterns = list(PATTERN_LIMBS)
    specs = [patterns[i % len(patterns)] for i in range(args.episodes)]
    record = synthetic_evaluation(specs, directions=["left", "right"] * (args.episodes // 2)
                                  + ["left"] * (args.episodes % 2))
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "bench_run"
        save_evaluation(run / "eval" / "body9_act9", record, {})
        analyze_run(run)  # warm-up: imports, caches
        full, classify = [], []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            analyze_run(run)
            full.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            table = episode_table(record, embodiment="body9_act9", run="bench_run")
            classify.append(time.perf_counter() - t0)
    # A fast run that classified nothing would be a broken benchmark.
    n_included = int(table["included"].sum())
    if n_included != args.episodes:
        raise SystemExit(f"only {n_included} of {args.episodes} episodes were classified")
    print(f"{args.episodes} episodes: analyze_run best {min(full):.3f} s "
          f"(load + classify + summaries + writes); classification only best "
          f"{min(classify):.3f} s; {args.repeat} repeats")


if __name__ == "__main__":
    main()
