"""Learning curves of finished (or partial) training runs, as the README tables give them.

For each run folder: training success (mean over the last 100 episodes, ``progress.csv``
``recent_success``) and episode rho_max at every 100k timesteps, the first timestep at
which training success reaches ``--threshold`` (0.7), timesteps (``meta.json``), wall
time and timesteps/s, and the deterministic success of ``infantroll evaluate RUN`` (40
episodes, seeds 1000-1039) where it has been run. Wall time is the sum over the run's
sessions (``progress.csv``'s ``wall_s`` restarts at each resume, and ends at the last
saved row), so a resumed run counts whole.

    python bench/learning.py runs/fast_s0 runs/fast_s1 runs/paper_s0 [--threshold 0.7]
                             [--plot curves.png]

``--plot`` also draws every run's training-success curve (one colour per preset, one
line per run, the threshold dashed).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pandas as pd

from infantroll.train import load_config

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


def total_wall(progress: pd.DataFrame) -> float:
    """Training wall seconds summed over sessions (``wall_s`` restarts after a resume)."""
    wall = progress["wall_s"]
    session_ends = wall[wall.diff().shift(-1, fill_value=-1.0) < 0]
    return float(session_ends.sum())


def _eval(run: Path) -> str:
    summaries = sorted(run.glob("eval/*/summary.json"))
    if not summaries:
        return "-"
    summary = json.loads(summaries[0].read_text())
    rolled = summary.get("rolled", summary.get("successes"))
    if rolled is None and "success_rate" in summary:
        rolled = round(summary["success_rate"] * summary["episodes"])
    return f"{rolled}/{summary['episodes']}"


def plot(runs: list[Path], threshold: float, path: Path) -> None:
    """Training success against timesteps, one line per run, coloured by preset."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.6), constrained_layout=True)
    colours: dict[str, str] = {}
    for run in runs:
        progress = pd.read_csv(run / "progress.csv")
        preset = load_config(run / "config.toml").preset
        first = preset not in colours  # one legend entry per preset
        colour = colours.setdefault(preset, f"C{len(colours)}")
        ax.plot(progress["timesteps"] / 1e3, progress["recent_success"], color=colour,
                lw=1.2, label=preset if first else None)
    ax.axhline(threshold, color="0.5", ls="--", lw=0.8)
    ax.set(xlabel="timesteps (thousands)", ylabel="training success (last 100 episodes)",
           ylim=(-0.02, 1.02))
    ax.legend(frameon=False, loc="lower right")
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--threshold", type=float, default=0.7)
    parser.add_argument("--plot", type=Path, help="also draw the curves into this image")
    args = parser.parse_args()
    if args.plot:
        plot(args.runs, args.threshold, args.plot)
    print("| run | " + " | ".join(f"{m // 1000}k" for m in MARKS)
          + f" | first >= {args.threshold:.0%} | eval | timesteps | wall s | timesteps/s |")
    print("|---" * (len(MARKS) + 6) + "|")
    for run in args.runs:
        progress = pd.read_csv(run / "progress.csv")
        meta = json.loads((run / "meta.json").read_text())
        first = first_reaching(progress, args.threshold)
        wall = total_wall(progress)
        steps = int(meta.get("timesteps", progress["timesteps"].iloc[-1]))
        rate = f"{steps / wall:.0f}" if wall else "-"
        print(f"| {run.name} | " + " | ".join(_at(progress, m) for m in MARKS)
              + f" | {first if first is not None else 'not yet'} | {_eval(run)} | {steps} |"
              f" {wall:.0f} | {rate} |")


if __name__ == "__main__":
    main()
