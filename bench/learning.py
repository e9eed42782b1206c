"""Learning curves of finished (or partial) training runs, as docs/learning.md gives them.

For each run folder: training success (mean over the last 100 episodes, ``progress.csv``
``recent_success``) and episode rho_max at every 100k timesteps, the first timestep at
which training success reaches ``--threshold`` (0.7), timesteps (``meta.json``), wall
time and timesteps/s, and the deterministic success of ``infantroll evaluate RUN`` at the
trained embodiment (40 episodes, seeds 1000-1039, or as many as were run there) where it
has been run. Wall time is the sum over the run's
sessions (``progress.csv``'s ``wall_s`` restarts at each resume, and ends at the last
saved row), so a resumed run counts whole.

    python bench/learning.py runs/fast_s0 runs/fast_s1 runs/paper_s0 [--threshold 0.7]
                             [--plot curves.png]

A second table has one row per setting (the preset plus any PPO field set away from
it): each seed's first step at the threshold, their median (a run that never got
there counts as later than every other), and how many never got there by their last
logged step. Unfinished runs are censored at their last step, so a "not by" is no
failure until the run has reached its end. Last, seed by seed against ``--reference``
(default ``paper``): on how many shared seeds each other setting got there no later,
with two tests of whether the difference is more than seed noise: a sign test over the
decided seeds (``scipy.stats.binomtest``, two-sided, p = 0.5) and a log-rank test of the
two settings' times to the threshold (``scipy.stats.logrank``, two-sided), in which a run
that has not got there is right-censored at its last step. With each setting's misses
comes the exact 95 % interval of its miss rate (``binomtest(...).proportion_ci``): with
ten seeds, 0 misses is consistent with a true miss rate up to 31 %; and Fisher's exact
test (``scipy.stats.fisher_exact``, two-sided) of whether the two settings' miss counts,
over all their runs, differ by more than chance (it counts every run not yet there as a
miss, so read it once the runs have ended).

A run trained by the cohort trainer (``meta.json`` has a ``cohort`` record) is its own
setting, ``<setting> (cohort)``, so a cohort can be compared with plain runs of its
preset. ``--reference-csv FILE`` adds runs whose folders are gone from a table of
``seed,first_70_timestep[,last_timestep]`` (``#`` lines are comments; an empty first
step is a miss; ``last_timestep`` defaults to the first step, or 1e6 for a miss) as the
setting ``--reference``: ``bench/learning_paper_reference.csv`` holds docs/learning.md's
34 plain ``paper`` seeds (docs/cohort.md#learning-the-9-month-paper-cohort-against-plain-paper).

``--plot`` also draws every run's training-success curve (one line per run, the
threshold dashed), one colour per setting of the second table.
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import fields
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
from scipy import stats

from infantroll.rollouts.records import embodiment_name
from infantroll.train import TrainConfig, load_config
from infantroll.train.config import ppo_preset
from infantroll.train.progress import first_reaching, training_wall_s

MARKS = range(100_000, 1_000_001, 100_000)


def _at(progress: pd.DataFrame, step: int) -> str:
    rows = progress[progress["timesteps"] <= step]
    if rows.empty or rows["timesteps"].iloc[-1] < step - 4096:
        return "-"
    row = rows.iloc[-1]
    return f"{row['recent_rho_max']:.2f}/{row['recent_success']:.2f}"


def _eval(run: Path, config: TrainConfig) -> str:
    """Deterministic evaluation at the trained embodiment (not another one of a grid)."""
    name = embodiment_name(config.env.body_age, config.env.resolved_actuation_age)
    path = run / "eval" / name / "summary.json"
    if not path.is_file():
        return "-"
    summary = json.loads(path.read_text())
    rolled = summary.get("rolled", summary.get("successes"))
    if rolled is None and "success_rate" in summary:
        rolled = round(summary["success_rate"] * summary["episodes"])
    return f"{rolled}/{summary['episodes']}"


class Run(NamedTuple):
    """One run folder's files, each read once."""

    path: Path
    progress: pd.DataFrame
    config: TrainConfig
    meta: dict[str, Any]

    @property
    def cohort(self) -> bool:
        """Whether the cohort trainer trained the run (``meta.json`` records it)."""
        return "cohort" in self.meta


#: (seed, first step at the threshold or None, last logged step) of one run.
Row = tuple[int, int | None, int]


def read_run(path: Path) -> Run:
    """A run folder's ``progress.csv``, ``config.toml`` and ``meta.json``."""
    if not (path / "progress.csv").is_file():
        raise SystemExit(f"{path}: no progress.csv (not a run folder, or nothing logged yet)")
    meta = path / "meta.json"
    return Run(path, pd.read_csv(path / "progress.csv"), load_config(path / "config.toml"),
               json.loads(meta.read_text()) if meta.is_file() else {})


def setting(config: TrainConfig, cohort: bool = False) -> str:
    """The run's preset, plus every PPO field its config sets away from that preset,
    plus `` (cohort)`` for a run the cohort trainer trained."""
    base = ppo_preset(config.preset)
    changed = [f"{f.name}={getattr(config.ppo, f.name)}" for f in fields(base)
               if getattr(config.ppo, f.name) != getattr(base, f.name)]
    return " ".join([config.preset, *changed]) + (" (cohort)" if cohort else "")


def read_reference(path: Path, budget: int = 1_000_000) -> list[Row]:
    """Runs from a ``seed,first_70_timestep[,last_timestep]`` table (see the module)."""
    table = pd.read_csv(path, comment="#", dtype=float)
    rows: list[Row] = []
    for rec in table.to_dict("records"):
        first = None if math.isnan(rec["first_70_timestep"]) else int(rec["first_70_timestep"])
        last = rec.get("last_timestep", math.nan)
        last = (first if first is not None else budget) if math.isnan(last) else int(last)
        rows.append((int(rec["seed"]), first, int(last)))
    return rows


def median_first(firsts: list[int | None]) -> float:
    """Median first-reaching step, a run that never reached counting as later than all."""
    return float(np.median([math.inf if f is None else f for f in firsts]))


def summary(runs: list[Run], threshold: float, reference: str = "paper",
            reference_rows: list[Row] | None = None) -> None:
    """One row per setting: first-reaching step of each seed, their median, and misses;
    then, per setting, the seeds on which it got there later than ``reference``
    (``reference_rows``: more runs of that setting, from :func:`read_reference`)."""
    by_setting: dict[str, list[Row]] = {}
    for run in runs:
        by_setting.setdefault(setting(run.config, run.cohort), []).append(
            (run.config.seed, first_reaching(run.progress, threshold),
             int(run.progress["timesteps"].iloc[-1])))
    if reference_rows:
        by_setting.setdefault(reference, []).extend(reference_rows)
    print(f"\n| setting | first >= {threshold:.0%} by seed | median | not reached (95 % CI "
          "of the rate) |")
    print("|---|---|---|---|")
    for name, rows in by_setting.items():
        rows.sort(key=lambda row: row[0])  # by seed (a missing first step is None)
        cells = ", ".join(f"{seed}: {f // 1000}k" if f is not None else
                          f"{seed}: not by {last // 1000}k" for seed, f, last in rows)
        middle = median_first([f for _, f, _ in rows])
        shown = f"{middle / 1000:.0f}k" if math.isfinite(middle) else "half or more not yet"
        misses = sum(f is None for _, f, _ in rows)
        print(f"| {name} | {cells} | {shown} | {misses} of {len(rows)} "
              f"({_miss_interval(misses, len(rows))}) |")
    if reference in by_setting:
        runs_of = {name: {seed: (f, last) for seed, f, last in rows}
                   for name, rows in by_setting.items()}
        for name, runs_ in runs_of.items():
            if name != reference:
                print(_paired(name, runs_, reference, runs_of[reference]))


def _miss_interval(misses: int, n: int) -> str:
    """Exact (Clopper-Pearson) 95 % interval of a miss rate seen as ``misses`` of ``n``."""
    ci = stats.binomtest(misses, n).proportion_ci(confidence_level=0.95, method="exact")
    return f"{ci.low:.0%}-{ci.high:.0%}"


def sign_test(late: int, no_later: int) -> float:
    """Two-sided sign-test p of ``late`` against ``no_later`` decided seeds (1 if none)."""
    n = late + no_later
    return float(stats.binomtest(late, n).pvalue) if n else 1.0


def fisher_p(misses: int, n: int, other_misses: int, other_n: int) -> float:
    """Two-sided Fisher exact p that ``misses`` of ``n`` and ``other_misses`` of ``other_n``
    come from one miss rate."""
    table = [[misses, n - misses], [other_misses, other_n - other_misses]]
    return float(stats.fisher_exact(table).pvalue)


def logrank_p(runs: list[tuple[int | None, int]], other: list[tuple[int | None, int]]) -> float:
    """Two-sided log-rank p of two settings' times to the threshold.

    Each run is ``(first step at the threshold or None, last logged step)``; one that has
    not got there is right-censored at its last step.
    """
    def censored(rows: list[tuple[int | None, int]]) -> stats.CensoredData:
        return stats.CensoredData(uncensored=[f for f, _ in rows if f is not None],
                                  right=[last for f, last in rows if f is None])
    return float(stats.logrank(censored(runs), censored(other)).pvalue)


def later(run: tuple[int | None, int], other: tuple[int | None, int]) -> bool | None:
    """Whether ``run`` got to the threshold later than ``other``; None while undecided.

    Each is ``(first step at the threshold or None, last logged step)``: a run that has
    not got there is later than one that got there before its last step, and undecided
    against one that got there after it (or against one that has not got there either).
    """
    (first, last), (other_first, other_last) = run, other
    if first is not None and other_first is not None:
        return first > other_first
    if first is None and other_first is not None:
        return True if last >= other_first else None
    if first is not None and other_first is None:
        return False if other_last >= first else None
    return None


def _paired(name: str, runs: dict[int, tuple[int | None, int]], reference: str,
            reference_runs: dict[int, tuple[int | None, int]]) -> str:
    """On how many shared seeds ``name`` got to the threshold no later than ``reference``."""
    seeds = sorted(runs.keys() & reference_runs.keys())
    verdict = {seed: later(runs[seed], reference_runs[seed]) for seed in seeds}
    late = [seed for seed in seeds if verdict[seed] is True]
    open_ = [seed for seed in seeds if verdict[seed] is None]
    no_later = len(seeds) - len(late) - len(open_)
    misses = sum(first is None for first, _ in runs.values())
    reference_misses = sum(first is None for first, _ in reference_runs.values())
    return (f"{name}: no later than {reference} on {no_later} of "
            f"{len(seeds)} shared seeds; later on seeds {late or 'none'}; undecided "
            f"(neither there, or one not yet as far) on {open_ or 'none'}; sign test p = "
            f"{sign_test(len(late), no_later):.2g}, log-rank p = "
            f"{logrank_p(list(runs.values()), list(reference_runs.values())):.2g}; "
            f"misses {misses} of {len(runs)} against {reference_misses} of "
            f"{len(reference_runs)}, Fisher p = "
            f"{fisher_p(misses, len(runs), reference_misses, len(reference_runs)):.2g}")


def plot(runs: list[Run], threshold: float, path: Path) -> None:
    """Training success against timesteps, one line per run, coloured by setting."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    colours: dict[str, str] = {}
    for run in runs:
        name = setting(run.config, run.cohort)
        first = name not in colours  # one legend entry per setting
        colour = colours.setdefault(name, f"C{len(colours)}")
        ax.plot(run.progress["timesteps"] / 1e3, run.progress["recent_success"], color=colour,
                lw=1.2, label=name if first else None)
    ax.axhline(threshold, color="0.5", ls="--", lw=0.8)
    ax.set(xlabel="timesteps (thousands)", ylabel="training success (last 100 episodes)",
           ylim=(-0.02, 1.02))
    fig.legend(frameon=False, loc="outside lower center")  # below the axes: no curve hidden
    fig.savefig(path, dpi=120)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path)
    parser.add_argument("--threshold", type=float, default=0.7)
    parser.add_argument("--reference", default="paper",
                        help="setting the others are compared with seed by seed")
    parser.add_argument("--reference-csv", type=Path,
                        help="more --reference runs from a seed,first_70_timestep table")
    parser.add_argument("--plot", type=Path, help="also draw the curves into this image")
    args = parser.parse_args()
    runs = [read_run(path) for path in args.runs]
    if args.plot:
        plot(runs, args.threshold, args.plot)
    print("| run | " + " | ".join(f"{m // 1000}k" for m in MARKS)
          + f" | first >= {args.threshold:.0%} | eval | timesteps | wall s | timesteps/s |")
    print("|---" * (len(MARKS) + 6) + "|")
    for run in runs:
        path, progress, config, meta = run
        first = first_reaching(progress, args.threshold)
        wall = training_wall_s(progress) or 0.0  # every session's
        steps = int(meta.get("timesteps", progress["timesteps"].iloc[-1]))
        rate = f"{steps / wall:.0f}" if wall else "-"
        label = f"{setting(config, run.cohort)} seed {config.seed} ({path.name})"
        reached = first if first is not None else "not yet"
        print(f"| {label} | " + " | ".join(_at(progress, m) for m in MARKS)
              + f" | {reached} | {_eval(path, config)} | {steps} | {wall:.0f} | {rate} |")
    reference_rows = read_reference(args.reference_csv) if args.reference_csv else None
    summary(runs, args.threshold, args.reference, reference_rows)


if __name__ == "__main__":
    main()
