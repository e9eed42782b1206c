"""Learning curves of finished (or partial) training runs, as the README tables give them.

For each run folder: training success (mean over the last 100 episodes, ``progress.csv``
``recent_success``) and episode rho_max at every 100k timesteps, the first timestep at
which training success reaches ``--threshold`` (0.7), wall time and timesteps/s from
``meta.json``, and the deterministic success of ``infantroll evaluate RUN`` (40 episodes,
seeds 1000-1039) where it has been run.

    python bench/learning.py runs/fast_s0 runs/fast_s1 runs/paper_s0 [--threshold 0.7]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

MARKS = range(100_000, 1_000_001, 100_000)


def first_reaching(progress: pd.DataFrame, threshold: float) -> int | None:
    """First logged timestep whose recent training success is >= ``threshold``."""
    hit = progress.loc[progress["recent_success"] >= threshold, "timesteps"]
    return int(hit.iloc[0]) if len(hit) else None


def _at(progress: pd.DataFrame, step: int) -> str:
    rows = progress[progress["timesteps"] <= step]
    if rows.empty or rows["timesteps"].iloc[-1] < step - 4096:
        return "-"
    row = rows.iloc[-1]
    return f"{row['recent_rho_max']:.2f}/{row['recent_success']:.2f}"


def _eval(run: Path) -> str:
    summaries = sorted(run.glob("eval/*/summary.json"))
    if not summaries:
        return "-"
    summary = json.loads(summaries[0].read_text())
    rolled = summary.get("rolled", summary.get("successes"))
    if rolled is None and "success_rate" in summary:
        rolled = round(summary["success_rate"] * summary["episodes"])
    return f"{rolled}/{summary['episodes']}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--threshold", type=float, default=0.7)
    args = parser.parse_args()
    print("| run | " + " | ".join(f"{m // 1000}k" for m in MARKS)
          + f" | first >= {args.threshold:.0%} | eval | timesteps | wall s | timesteps/s |")
    print("|---" * (len(MARKS) + 6) + "|")
    for run in args.runs:
        progress = pd.read_csv(run / "progress.csv")
        meta = json.loads((run / "meta.json").read_text())
        first = first_reaching(progress, args.threshold)
        wall = meta.get("wall_s_last_session")
        steps = int(meta.get("timesteps", progress["timesteps"].iloc[-1]))
        rate = f"{steps / wall:.0f}" if wall else "-"
        print(f"| {run.name} | " + " | ".join(_at(progress, m) for m in MARKS)
              + f" | {first if first is not None else 'not yet'} | {_eval(run)} | {steps} |"
              f" {wall if wall else '-'} | {rate} |")


if __name__ == "__main__":
    main()
