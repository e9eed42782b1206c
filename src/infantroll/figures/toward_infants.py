"""The ``toward_infants`` figures: each condition against the infants, and how it learns.

Both take plain tables that :mod:`infantroll.report.toward_infants` computes (values
with their 95 % intervals over models), so the figures draw and compute nothing.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from infantroll.figures.style import AGE_GREY, AGE_ORANGE, STUDY_COLORS, new_figure, no_data

#: Markers of the two ages (months).
_AGE_MARKERS = {9.0: "o", 6.0: "s"}


def ingredients_figure(points: pd.DataFrame, infants: tuple[float, float, float]) -> Figure:
    """Median time to side-lying (x, log) against support JSD (y), one point per group.

    Parameters
    ----------
    points : pandas.DataFrame
        One row per condition or baseline: ``label``, ``age``, ``baseline`` (bool),
        ``x``, ``x_low``, ``x_high``, ``y``, ``y_low``, ``y_high`` (NaN where missing).
    infants : tuple of float
        The infants' time to side-lying and the ends of its spread (s): drawn at JSD 0.
    """
    fig = new_figure(6.4, 4.6)
    ax = fig.subplots()
    shown = points.dropna(subset=["x", "y"])
    mean, lo, hi = infants
    ax.errorbar([mean], [0.0], xerr=[[mean - lo], [hi - mean]], fmt="*", markersize=12,
                color=STUDY_COLORS["K16"], capsize=3, label="infants (S24 time; JSD 0)")
    if shown.empty:
        ax.text(0.5, 0.6, "no condition with both values yet", ha="center",
                transform=ax.transAxes, color="0.4", fontsize=9)
    for row in shown.to_dict("records"):
        _point(ax, row)
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))  # not 10^0
    ax.xaxis.set_minor_formatter(FuncFormatter(_minor_label))
    ax.set_xlabel("median time to side-lying (s, log scale; bars: 95 % over models)")
    ax.set_ylabel("support JSD vs K16, age-matched (nats)")
    ax.set_ylim(bottom=-0.02)
    ax.legend(fontsize=7, loc="upper right")
    return fig


def _minor_label(v: float, _: object) -> str:
    """Labels at 2, 3 and 5 times a power of ten only (the others would crowd)."""
    if v <= 0:
        return ""
    lead = round(v / 10 ** np.floor(np.log10(v)))
    return f"{v:g}" if lead in (2, 3, 5) else ""


def _point(ax: Axes, row: dict[str, Any]) -> None:
    x, y = float(row["x"]), float(row["y"])
    xerr = _err(x, row["x_low"], row["x_high"])
    yerr = _err(y, row["y_low"], row["y_high"])
    base, age = bool(row["baseline"]), float(row["age"])
    ax.errorbar([x], [y], xerr=xerr, yerr=yerr, fmt=_AGE_MARKERS.get(age, "^"),
                color="black" if base else AGE_ORANGE if age == 9.0 else AGE_GREY,
                markersize=8 if base else 5, capsize=2, elinewidth=0.8,
                label=f"baseline {age:g} mo" if base else None)
    ax.annotate(str(row["label"]), (x, y), fontsize=6, xytext=(3, 3),
                textcoords="offset points")


def _err(v: float, low: float, high: float) -> list[list[float]] | None:
    if not (np.isfinite(low) and np.isfinite(high)):
        return None
    return [[max(v - low, 0.0)], [max(high - v, 0.0)]]


def learning_figure(curves: pd.DataFrame) -> Figure:
    """Mean training success against timesteps per group, with its 95 % band over models.

    Parameters
    ----------
    curves : pandas.DataFrame
        ``label``, ``age``, ``baseline``, ``timesteps``, ``mean``, ``low``, ``high``.
    """
    ages = sorted(curves["age"].unique(), reverse=True) if len(curves) else [9.0]
    fig = new_figure(max(6.0, 4.2 * len(ages)), 4.0)
    axes = np.atleast_1d(fig.subplots(1, len(ages), squeeze=False)[0])
    for ax, age in zip(axes, ages, strict=True):
        sub = curves[curves["age"] == age] if len(curves) else curves
        if sub.empty:
            no_data(ax, "no learning curves")
            continue
        for (label, base), c in sub.groupby(["label", "baseline"], sort=False):
            line = ax.plot(c["timesteps"], 100 * c["mean"], linewidth=2.0 if base else 1.0,
                           color="black" if base else None, label=str(label))[0]
            ax.fill_between(c["timesteps"], 100 * c["low"], 100 * c["high"], alpha=0.15,
                            color=line.get_color(), linewidth=0)
        ax.set_ylim(0, 100)
        ax.set_xlabel("timesteps")
        ax.set_ylabel("training success, last 100 episodes (%)")
        ax.set_title(f"{age:g} mo", fontsize=10)
        ax.legend(fontsize=6)
    return fig
