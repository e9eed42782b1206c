"""Every figure of the paper from an experiment's tables, by id."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from infantroll.analysis.conditions import infant_groups
from infantroll.figures.actuation import actuation_traces
from infantroll.figures.embodiment import cross_embodiment
from infantroll.figures.patterns import pattern_comparison, single_model_patterns, unique_patterns
from infantroll.figures.statistics import (
    normalised_velocities,
    roll_durations,
    success_rates,
)
from infantroll.figures.style import save_figure
from infantroll.figures.sweep import hyperparameter_sweep

Tables = Mapping[str, pd.DataFrame]


@dataclass(frozen=True)
class PaperFigure:
    """One figure: file stem, title, what the paper's caption says, how to build it."""

    key: str
    title: str
    caption: str
    build: Callable[[Tables], Figure]


def _fig4(tables: Tables, assignment: str) -> Figure:
    return pattern_comparison(tables["patterns"], tables["reference_patterns"], tables["jsd"],
                              groups=infant_groups(tables["conditions"]),
                              assignment=assignment)


def _fig5(tables: Tables) -> Figure:
    groups = infant_groups(tables["conditions"])
    return unique_patterns(tables["runs"], list(groups.values()) or None)


def paper_figures(assignment: str = "corrected") -> tuple[PaperFigure, ...]:
    """The paper's figures in order (2a-c, 3, 4, 5, 6a-b, 7).

    Parameters
    ----------
    assignment : {"corrected", "paper"}
        K16 movement-row assignment used in Fig. 4.
    """
    return (
        PaperFigure("fig2a_success", "Fig. 2a: success rates",
                    "Share of models that roll in at least 75 % of their evaluation episodes.",
                    lambda t: success_rates(t["conditions"])),
        PaperFigure("fig2b_durations", "Fig. 2b: roll durations",
                    "Time from episode start to side-lying, successful episodes; the band is "
                    "the real-infant mean ± SD (Siegel et al. 2024, 24 infants).",
                    lambda t: roll_durations(t["episodes"], t["reference_durations"])),
        PaperFigure("fig2c_velocities", "Fig. 2c: normalised velocities",
                    "Slope at the midpoint of the amplitude-normalised sigmoid fitted to each "
                    "marker's displacement; mean ± SD over classified rolls.",
                    lambda t: normalised_velocities(t["conditions"])),
        PaperFigure("fig3_cross_embodiment", "Fig. 3: disentangled cross-embodiment",
                    "Share of each training age's models that are successful on every "
                    "(body age, actuation age) pair.",
                    lambda t: cross_embodiment(t["grid"])),
        PaperFigure("fig4_patterns", "Fig. 4: support and movement patterns",
                    "MIMo against K16 (dark grey) and K21/S24 (light grey); movement shares "
                    "renormalised over A-F; JSD in the legend.",
                    lambda t: _fig4(t, assignment)),
        PaperFigure("fig5_unique_patterns", "Fig. 5: unique patterns per model",
                    "Number of distinct movement patterns each model shows over its pattern "
                    "episodes.", _fig5),
        PaperFigure("fig6a_single_model", "Fig. 6a: one model's patterns",
                    "Support and movement patterns of one 9-month model over many episodes.",
                    lambda t: single_model_patterns(t["patterns"])),
        PaperFigure("fig6b_actuation", "Fig. 6b: actuation per movement pattern",
                    "Mean absolute command per body part (6 Hz low-pass) in one episode of "
                    "each movement pattern; IL and TR highlighted; dotted: side-lying.",
                    lambda t: actuation_traces(t["actuation"])),
        PaperFigure("fig7_sweep", "Fig. 7: hyperparameter sweep",
                    "Training success over timesteps (top) and share of successful models "
                    "(bottom) per penalty alpha and learning rate; selected values in orange.",
                    lambda t: hyperparameter_sweep(t["sweep"], t["learning_curves"])),
    )


def save_paper_figures(tables: Tables, folder: Path | str, *,
                       assignment: str = "corrected") -> dict[str, list[Path]]:
    """Build and save every paper figure as PNG and PDF into ``folder``.

    Returns
    -------
    dict of str to list of pathlib.Path
        Files written per figure key.
    """
    folder = Path(folder)
    return {f.key: save_figure(f.build(tables), folder / f.key)
            for f in paper_figures(assignment)}
