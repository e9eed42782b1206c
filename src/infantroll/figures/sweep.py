"""Fig. 7 (Appendix): training performance over the penalty alpha and the learning rate."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from infantroll.analysis.conditions import require
from infantroll.figures.style import SELECTED, new_figure, no_data

#: (column value, axis label, legend title) of each swept parameter.
PARAMETERS: tuple[tuple[str, str, str], ...] = (("alpha", "penalisation factor α", "α"),
                                                ("lr", "learning rate", "lr"))


def _shade(k: int, n: int) -> str:
    return str(0.25 + 0.5 * k / max(1, n - 1))


def hyperparameter_sweep(sweep: pd.DataFrame, curves: pd.DataFrame | None = None) -> Figure:
    """Fig. 7: learning curves (top) and share of successful models (bottom).

    Parameters
    ----------
    sweep : pandas.DataFrame
        The ``sweep`` table (``parameter``, ``value``, ``selected``, ``condition``,
        ``n_models``, ``n_successful_models``, ``share_successful_models``).
    curves : pandas.DataFrame or None
        The ``learning_curves`` table (``condition``, ``timesteps``,
        ``recent_success``); mean over seeds per value.

    Returns
    -------
    matplotlib.figure.Figure
        Selected (default) values in orange, as in the paper.
    """
    require(sweep, ["parameter", "value", "selected", "condition", "share_successful_models"],
            "sweep")
    fig = new_figure(7.0, 4.6)
    axes = fig.subplots(2, 2)
    for j, (parameter, label, symbol) in enumerate(PARAMETERS):
        rows = sweep[sweep["parameter"] == parameter].sort_values("value")
        _curves_panel(axes[0, j], rows, curves, label, symbol)
        _share_panel(axes[1, j], rows, label)
    return fig


def _curves_panel(ax: Axes, rows: pd.DataFrame, curves: pd.DataFrame | None,
                  label: str, symbol: str) -> None:
    if rows.empty or curves is None or curves.empty:
        no_data(ax, f"{label}: no learning curves")
        return
    require(curves, ["condition", "timesteps", "recent_success"], "learning_curves")
    for k, (_, row) in enumerate(rows.iterrows()):
        sub = curves[curves["condition"] == row["condition"]]
        if sub.empty:
            continue
        mean = sub.groupby("timesteps")["recent_success"].mean()
        color = SELECTED if row["selected"] else _shade(k, len(rows))
        ax.plot(mean.index, 100 * mean.to_numpy(float), color=color,
                linewidth=2 if row["selected"] else 1.2, label=f"{row['value']:g}")
    ax.set_ylim(0, 100)
    ax.set_xlabel("timesteps")
    ax.set_ylabel("training success (%)")
    ax.set_title(label, fontsize=10)
    ax.legend(fontsize=7, title=symbol, title_fontsize=7)


def _share_panel(ax: Axes, rows: pd.DataFrame, label: str) -> None:
    if rows.empty:
        no_data(ax, f"{label}: not swept")
        return
    x = np.arange(len(rows))
    shares = 100 * rows["share_successful_models"].fillna(0).to_numpy(float)
    colors = [SELECTED if s else "0.6" for s in rows["selected"]]
    ax.bar(x, shares, color=colors, edgecolor="0.2", linewidth=0.5)
    if "n_models" in rows:
        for xi, share, k, n in zip(x, shares, rows["n_successful_models"], rows["n_models"],
                                   strict=True):
            if pd.notna(n):
                ax.text(float(xi), share + 2, f"{int(k)}/{int(n)}", ha="center", fontsize=7)
    ax.axhline(90, color="0.4", linestyle=":", linewidth=0.8)
    ax.set_xticks(x, [f"{v:g}" for v in rows["value"]])
    ax.set_ylim(0, 110)
    ax.set_xlabel(label)
    ax.set_ylabel("successful models (%)")
