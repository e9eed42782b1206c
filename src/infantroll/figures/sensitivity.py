"""How the pattern JSDs move under each analysis variant (``sensitivity.csv``)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from infantroll.analysis.conditions import require
from infantroll.figures.style import AGE_ORANGE, new_figure, no_data

KINDS: tuple[str, ...] = ("support", "movement")


def sensitivity_figure(table: pd.DataFrame, comparisons: dict[str, str] | None = None) -> Figure:
    """JSD (with 95 % bootstrap bars) per analysis variant, one panel per pattern kind.

    Parameters
    ----------
    table : pandas.DataFrame
        Rows of ``sensitivity.csv`` (:mod:`infantroll.analysis.sensitivity`), possibly
        of several runs (a ``run`` column) and embodiments.
    comparisons : mapping of str to str or None
        Real-infant distribution per kind, as the ``jsd_<study>_<group>`` column stem;
        default K16 older for both (every run is compared with the same reference).

    Returns
    -------
    matplotlib.figure.Figure
        One row per variant, the default first; a series per (run,) embodiment. A
        finding survives the analysis choices where its marker stays put across rows.
    """
    require(table, ["variant", "embodiment", "kind"], "sensitivity")
    comparisons = dict(comparisons or {"support": "jsd_K16_older",
                                       "movement": "jsd_K16_older"})
    variants = list(dict.fromkeys(table["variant"]))
    series_key = table["embodiment"].astype(str)
    if "run" in table:
        series_key = table["run"].astype(str) + " " + series_key
    names = list(dict.fromkeys(series_key))
    fig = new_figure(7.0, 0.35 * len(variants) + 1.2)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, kind in zip(axes, KINDS, strict=True):
        col = comparisons[kind]
        rows = table[table["kind"] == kind]
        if col not in rows or rows[col].isna().all():
            no_data(ax, f"{kind}: no {col}")
            continue
        for k, name in enumerate(names):
            sub = rows[series_key[rows.index] == name].set_index("variant").reindex(variants)
            y = np.arange(len(variants)) + 0.8 * (k / max(1, len(names)) - 0.4)
            err = np.vstack([sub[col] - sub[f"{col}_low"], sub[f"{col}_high"] - sub[col]])
            shade = 0.25 + 0.6 * k / max(1, len(names) - 1) if len(names) > 1 else 0.5
            ax.errorbar(sub[col], y, xerr=np.clip(np.nan_to_num(err), 0, None), fmt="o",
                        markersize=3, capsize=1.5, linewidth=0.7, label=name,
                        color=AGE_ORANGE if len(names) == 1 else str(1 - shade))
        ax.set_yticks(np.arange(len(variants)), variants, fontsize=6.5)
        ax.invert_yaxis()
        ax.set_xlim(0, 1)
        ax.set_xlabel(f"JSD vs {col.removeprefix('jsd_').replace('_', ' ')}", fontsize=8)
        ax.set_title(f"{kind} patterns", fontsize=8)
    axes[-1].legend(fontsize=6, loc="lower right")
    return fig
