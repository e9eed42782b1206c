"""``infantroll demo``: evaluate the shipped 9-month policy and write a small report.

The package ships one policy trained with the paper's set-up (body 9 mo, actuation 9 mo,
seed 0, 1e6 timesteps, PPO preset ``paper``) together with its run configuration and
learning curve, in ``infantroll/data/pretrained/body9_act9_seed0/``.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from infantroll.atomic import atomic_write_text
from infantroll.rollouts.evaluate import evaluate
from infantroll.rollouts.records import load_evaluation, load_summary
from infantroll.runfolder import (
    CONFIG_FILE,
    EPISODES_FILE,
    JSD_FILE,
    META_FILE,
    MODEL_FILE,
    PROGRESS_FILE,
    REPORT_MD_FILE,
    SUMMARY_FILE,
)

PRETRAINED = "body9_act9_seed0"
_SHIPPED_FILES = (CONFIG_FILE, MODEL_FILE, META_FILE, PROGRESS_FILE)


@dataclass(frozen=True)
class DemoResult:
    """Where the report went, the evaluation summary, and notes on optional parts."""

    report: Path
    summary: dict[str, Any]
    notes: list[str] = field(default_factory=list)


def shipped_run_files() -> dict[str, Any]:
    """The shipped policy's files (as importlib resources) by name."""
    folder = resources.files("infantroll").joinpath("data", "pretrained", PRETRAINED)
    return {name: folder.joinpath(name) for name in _SHIPPED_FILES}


def install_shipped_run(target: Path) -> Path:
    """Copy the shipped run into ``target`` (a normal, writable run folder)."""
    target.mkdir(parents=True, exist_ok=True)
    for name, source in shipped_run_files().items():
        with resources.as_file(source) as path:
            shutil.copyfile(path, target / name)
    return target


def _rho_figure(eval_dir: Path, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    record = load_evaluation(eval_dir)
    fig, ax = plt.subplots(figsize=(6, 3.2), constrained_layout=True)
    for i in range(record.n_episodes):
        rho = record.rho[i, record.episode_slice(i)]
        ax.plot(np.arange(rho.size) * record.dt, rho, lw=1.2, alpha=0.8)
    ax.axhline(0.5, color="grey", ls="--", lw=0.8)
    ax.axhline(0.95, color="grey", ls=":", lw=0.8)
    ax.set(xlabel="time (s)", ylabel="roll progress rho", ylim=(0, 1.02),
           title="Shipped 9-month policy: roll progress per episode")
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return out


def _pattern_lines(folder: Path) -> list[str]:
    import pandas as pd

    from infantroll.analysis import laterality_index

    episodes = pd.read_parquet(folder / EPISODES_FILE)
    rolls = episodes[episodes["included"]]
    lines = ["## Coordination patterns (Kobayashi et al. 2016 method)", "",
             f"{len(rolls)} of {len(episodes)} episodes classified; laterality index "
             f"{laterality_index(rolls['direction'].tolist()):+.2f}.", "",
             "| support pattern | rolls | | movement pattern | rolls |", "|---|---|---|---|---|"]
    support = rolls["support"].value_counts()
    movement = rolls["movement"].value_counts()
    for i in range(max(len(support), len(movement))):
        left = (support.index[i], support.iloc[i]) if i < len(support) else ("", "")
        right = (movement.index[i], movement.iloc[i]) if i < len(movement) else ("", "")
        lines.append(f"| {left[0]} | {left[1]} | | {right[0]} | {right[1]} |")
    jsd = pd.read_csv(folder / JSD_FILE).dropna(subset=["jsd"])
    if not jsd.empty:
        lines += ["", "Jensen-Shannon divergence against real infants (base 2, 0 = same, "
                  "1 = disjoint), with 95 % bootstrap intervals; movement JSDs compare "
                  "the A-F rolls only:", "",
                  "| patterns | study | infants | MIMo rolls | JSD | 95 % interval |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {r.kind} | {r.study} | {r.infant_group} | {r.n_model}"
                  f"{' (fewer than 20)' if r.few_rolls else ''} | {r.jsd:.2f} | "
                  f"{r.jsd_low:.2f}-{r.jsd_high:.2f} |" for r in jsd.itertuples()]
    return lines + [""]


def _try_analysis(run_dir: Path, notes: list[str]) -> list[str]:
    try:
        from infantroll.analysis.pipeline import analyze_run

        return _pattern_lines(analyze_run(run_dir))
    except Exception as exc:  # the demo still reports what it has
        notes.append(f"pattern analysis skipped: {exc}")
        return []


def _try_video(run_dir: Path, out: Path, notes: list[str]) -> Path | None:
    try:
        from infantroll.render import render_run

        return render_run(run_dir, episode=0, out=out)
    except Exception as exc:  # e.g. no OpenGL on this machine
        notes.append(f"video skipped: {exc}")
        return None


def _markdown(summary: dict[str, Any], analysis: list[str], video: Path | None,
              out: Path) -> str:
    side, roll = summary["side_lying_s"], summary["success_s"]
    lines = [
        "# infantroll demo: the shipped 9-month policy",
        "",
        "Body age 9 months, actuation age 9 months, PPO (paper preset, seed 0, 1e6 steps),",
        f"evaluated deterministically on seeds {summary['first_seed']}.."
        f"{summary['first_seed'] + summary['episodes'] - 1}.",
        "",
        "| metric | value |",
        "|---|---|",
        f"| episodes rolled (rho >= 0.95) | {summary['successes']} / {summary['episodes']} |",
        f"| model successful (>= 75 %) | {'yes' if summary['model_successful'] else 'no'} |",
    ]
    if side["n"]:
        lines.append(f"| time to side-lying, median (mean +- sd) | {side['median']:.2f} s "
                     f"({side['mean']:.2f} +- {side['sd']:.2f}) |")
    if roll["n"]:
        lines.append(f"| time to roll over, median | {roll['median']:.2f} s |")
    lines += ["", "Real infants take 3.6 +- 2.8 s to reach side-lying (Siegel et al. 2024); "
              "the model is much faster, as the paper reports.", "", "![rho](rho.png)", ""]
    lines += analysis
    if video is not None:
        rel = video.relative_to(out)
        lines += ["## Video", "", f"[roll.mp4]({rel}/roll.mp4)", "",
                  f"![key frames]({rel}/strip.png)", ""]
    return "\n".join(lines)


def run_demo(out: Path | str = "demo", *, episodes: int = 10, video: bool = True) -> DemoResult:
    """Evaluate the shipped policy for ``episodes`` episodes and write ``out/report.md``."""
    out = Path(out)
    run_dir = install_shipped_run(out / "policy")
    eval_dir = evaluate(run_dir, episodes)
    summary = load_summary(eval_dir)
    notes: list[str] = []
    _rho_figure(eval_dir, out / "rho.png")
    analysis = _try_analysis(run_dir, notes)
    clip = _try_video(run_dir, out / "video", notes) if video else None
    report = out / REPORT_MD_FILE
    atomic_write_text(report, _markdown(summary, analysis, clip, out))
    atomic_write_text(out / SUMMARY_FILE, json.dumps(summary, indent=2, sort_keys=True))
    return DemoResult(report, summary, notes)
