"""Fig. 6b: actuation commands of one model, one episode per movement pattern."""

from __future__ import annotations

import pandas as pd
from matplotlib.figure import Figure

from infantroll.analysis.conditions import require
from infantroll.figures.style import OTHER_PART, PART_COLORS, new_figure, no_data

PATTERNS: tuple[str, ...] = ("A", "B", "C", "D", "E", "F")
PARTS: tuple[str, ...] = ("TR", "IA", "CA", "IL", "CL")


def actuation_traces(actuation: pd.DataFrame, highlight: tuple[str, ...] = ("IL", "TR")) -> Figure:
    """Fig. 6b: mean absolute command per body part over time, one panel per pattern.

    Parameters
    ----------
    actuation : pandas.DataFrame
        The ``actuation`` table (``movement``, ``part``, ``t_s``, ``actuation``,
        ``t_side_lying``, ``episode``).
    highlight : tuple of str
        Parts drawn in colour (the paper: ipsilateral leg and torso); others in grey.

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(actuation, ["movement", "part", "t_s", "actuation", "episode"], "actuation")
    fig = new_figure(7.4, 2.5)
    axes = fig.subplots(1, len(PATTERNS), sharey=True)
    for ax, pattern in zip(axes, PATTERNS, strict=True):
        rows = actuation[actuation["movement"] == pattern]
        if rows.empty:
            no_data(ax, f"{pattern}: not observed")
            ax.set_title(pattern, fontsize=10)
            continue
        # Grey parts first so the highlighted ones are drawn on top.
        order = [p for p in PARTS if p not in highlight] + [p for p in highlight if p in PARTS]
        for part in order:
            trace = rows[rows["part"] == part].sort_values("t_s")
            if trace.empty:
                continue
            color = PART_COLORS.get(part, "0.3") if part in highlight else OTHER_PART
            ax.plot(trace["t_s"], trace["actuation"], color=color,
                    linewidth=1.6 if part in highlight else 1.0, label=part)
        side = rows["t_side_lying"].dropna() if "t_side_lying" in rows else pd.Series()
        if not side.empty:
            ax.axvline(float(side.iloc[0]), color="0.5", linestyle=":", linewidth=0.8)
        ax.set_title(f"{pattern} (episode {int(rows['episode'].iloc[0])})", fontsize=8)
        ax.set_xlabel("time (s)", fontsize=8)
        ax.set_ylim(0, 1)
    axes[0].set_ylabel("mean |command|")
    handles = [h for ax in axes for h in ax.get_lines() if h.get_label() in highlight]
    if handles:
        unique = {h.get_label(): h for h in handles}
        fig.legend(list(unique.values()), list(unique), loc="outside upper right", fontsize=7,
                   ncols=len(unique))
    return fig
