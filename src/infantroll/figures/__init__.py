"""The paper's figures as pure functions: tidy tables in, matplotlib Figure out.

Each function takes tables of :mod:`infantroll.experiments.tables` and returns a
:class:`matplotlib.figure.Figure`; :func:`save_figure` writes PNG and PDF, and
:func:`save_paper_figures` writes all of them (2a-c, 3, 4, 5, 6a-b, 7). Which conditions a
figure compares (the paper's task, its main conditions, the infant groups) is decided in
:mod:`infantroll.analysis.conditions`, which the report's claims use too.
"""

from infantroll.figures.actuation import actuation_traces
from infantroll.figures.embodiment import cross_embodiment
from infantroll.figures.paper import PaperFigure, paper_figures, save_paper_figures
from infantroll.figures.patterns import pattern_comparison, single_model_patterns, unique_patterns
from infantroll.figures.statistics import (
                                      normalised_velocities,
                                      roll_durations,
                                      success_rates,
)
from infantroll.figures.style import age_color, save_figure
from infantroll.figures.sweep import hyperparameter_sweep

__all__ = [
    "PaperFigure",
    "actuation_traces",
    "age_color",
    "cross_embodiment",
    "hyperparameter_sweep",
    "normalised_velocities",
    "paper_figures",
    "pattern_comparison",
    "roll_durations",
    "save_figure",
    "save_paper_figures",
    "single_model_patterns",
    "success_rates",
    "unique_patterns",
]
