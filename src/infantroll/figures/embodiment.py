"""Fig. 3: disentangled cross-embodiment success (body age x actuation age)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from infantroll.analysis.conditions import grid_shares
from infantroll.figures.style import AGE_CMAP, age_label, new_figure, no_data


def cross_embodiment(grid: pd.DataFrame, value: str = "share_successful_models") -> Figure:
    """Fig. 3: one heatmap per training age; x body age, y actuation age.

    Parameters
    ----------
    grid : pandas.DataFrame
        The ``grid`` table.
    value : {"share_successful_models", "mean_success_rate"}
        Cell value: share of the condition's models that are successful (>= 75 %) on
        that embodiment (the paper's), or their mean episode success rate.

    Returns
    -------
    matplotlib.figure.Figure
    """
    shares = grid_shares(grid)
    conditions = shares.drop_duplicates("condition").sort_values("train_body_age")
    n = max(1, len(conditions))
    fig = new_figure(2.6 * n + 0.8, 2.9)
    axes = fig.subplots(1, n, squeeze=False)[0]
    if conditions.empty:
        no_data(axes[0], "no cross-embodiment evaluations")
        return fig
    ages = np.sort(np.unique(np.concatenate([shares["body_age"], shares["actuation_age"]])))
    image = None
    for ax, (_, cond) in zip(axes, conditions.iterrows(), strict=True):
        cells = shares[shares["condition"] == cond["condition"]]
        matrix = np.full((len(ages), len(ages)), np.nan)
        for _, cell in cells.iterrows():
            i = int(np.searchsorted(ages, cell["actuation_age"]))
            j = int(np.searchsorted(ages, cell["body_age"]))
            matrix[i, j] = 100 * cell[value]
        image = ax.imshow(matrix, origin="lower", cmap=AGE_CMAP, vmin=0, vmax=100)
        for (i, j), v in np.ndenumerate(matrix):
            if np.isfinite(v):
                ax.text(j, i, f"{v:.0f}", ha="center", va="center", fontsize=8)
        ax.set_xticks(range(len(ages)), [f"{a:g}" for a in ages])
        ax.set_yticks(range(len(ages)), [f"{a:g}" for a in ages])
        ax.set_xlabel("body age (mo)")
        ax.set_title(f"trained at {age_label(cond['train_body_age'])}", fontsize=10)
    axes[0].set_ylabel("actuation age (mo)")
    assert image is not None  # conditions is not empty, so the loop drew at least once
    label = "successful models (%)" if value == "share_successful_models" else "success (%)"
    fig.colorbar(image, ax=list(axes), shrink=0.8, label=label)
    return fig
