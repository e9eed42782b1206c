"""Figs. 4, 5 and 6a: coordination patterns against real infants, per model, one model."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from infantroll.analysis.conditions import paper_task, require
from infantroll.figures.style import (
    AGE_ORANGE,
    STUDY_COLORS,
    age_color,
    age_label,
    new_figure,
    no_data,
)

SUPPORT_ORDER: tuple[str, ...] = ("TS", "IA", "IAb", "IL", "ILb", "NS")
MOVEMENT_ORDER: tuple[str, ...] = ("A", "B", "C", "D", "E", "F")
KINDS: tuple[str, ...] = ("support", "movement")
GROUPS: tuple[str, ...] = ("younger", "older")


def _order(kind: str) -> tuple[str, ...]:
    return SUPPORT_ORDER if kind == "support" else MOVEMENT_ORDER


def _mimo_shares(patterns: pd.DataFrame, scope: str, group: str, kind: str) -> pd.Series:
    """Percent per pattern; movement renormalised over A-F (``other`` dropped)."""
    rows = patterns[(patterns["scope"] == scope) & (patterns["group"] == group)
                    & (patterns["kind"] == kind)]
    shares = rows.set_index("pattern")["share_af"].astype(float)
    return 100 * shares.reindex(list(_order(kind)))


def _reference_shares(reference: pd.DataFrame, study: str, group: str, kind: str,
                      assignment: str) -> pd.Series:
    rows = reference[(reference["study"] == study) & (reference["infant_group"] == group)
                     & (reference["kind"] == kind) & (reference["assignment"] == assignment)]
    return 100 * rows.set_index("pattern")["share_af"].astype(float).reindex(list(_order(kind)))


def _jsd_label(jsd: pd.DataFrame | None, group: str, infant_group: str, kind: str,
               study: str, assignment: str) -> str:
    if jsd is None or jsd.empty:
        return ""
    rows = jsd[(jsd["group"] == group) & (jsd["infant_group"] == infant_group)
               & (jsd["kind"] == kind) & (jsd["study"] == study)
               & (jsd["assignment"] == assignment)]
    if "scope" in rows:
        rows = rows[rows["scope"] == "condition"]
    if rows.empty or pd.isna(rows["jsd"].iloc[0]):
        return ""
    row = rows.iloc[0]
    interval = (f" [{row['jsd_low']:.2f}-{row['jsd_high']:.2f}]"
                if "jsd_low" in row and pd.notna(row["jsd_low"]) else "")
    few = ", <20 rolls" if bool(row.get("few_rolls", False)) else ""
    return f" (JSD {row['jsd']:.2f}{interval}{few})"


def _bars(ax: Axes, series: Sequence[tuple[str, pd.Series, str]], order: Sequence[str]) -> None:
    width = 0.8 / max(1, len(series))
    x = np.arange(len(order))
    for k, (label, values, color) in enumerate(series):
        ax.bar(x - 0.4 + width * (k + 0.5), values.fillna(0).to_numpy(float), width,
               color=color, edgecolor="0.2", linewidth=0.4, label=label)
    ax.set_xticks(x, list(order))
    ax.set_ylim(0, 100)


def pattern_comparison(patterns: pd.DataFrame, reference: pd.DataFrame,
                       jsd: pd.DataFrame | None = None, *,
                       groups: Mapping[str, str] | None = None,
                       assignment: str = "corrected") -> Figure:
    """Fig. 4: support (top) and movement (bottom) patterns, younger (left) vs older.

    Parameters
    ----------
    patterns : pandas.DataFrame
        The ``patterns`` table.
    reference : pandas.DataFrame
        The ``reference_patterns`` table (K16, K21, S24).
    jsd : pandas.DataFrame or None
        The ``jsd`` table; each study's legend entry shows its JSD against MIMo.
    groups : mapping of str to str or None
        Condition shown for each real-infant group, e.g. ``{"younger": "age6",
        "older": "age9"}`` (the default).
    assignment : {"corrected", "paper"}
        K16 movement-row assignment of the reference bars and JSDs.

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(patterns, ["scope", "group", "kind", "pattern", "share_af"], "patterns")
    require(reference, ["study", "infant_group", "kind", "pattern", "share_af", "assignment"],
            "reference_patterns")
    groups = dict(groups or {"younger": "age6", "older": "age9"})
    fig = new_figure(7.2, 4.6)
    axes = fig.subplots(2, 2)
    for i, kind in enumerate(KINDS):
        for j, infant_group in enumerate(GROUPS):
            _comparison_panel(axes[i, j], patterns, reference, jsd, kind, infant_group,
                              groups.get(infant_group), assignment)
    return fig


def _comparison_panel(ax: Axes, patterns: pd.DataFrame, reference: pd.DataFrame,
                      jsd: pd.DataFrame | None, kind: str, infant_group: str,
                      condition: str | None, assignment: str) -> None:
    series: list[tuple[str, pd.Series, str]] = []
    if condition is not None:
        mimo = _mimo_shares(patterns, "condition", condition, kind)
        if mimo.notna().any():
            series.append((f"MIMo {condition}", mimo, AGE_ORANGE))
    studies = sorted(reference.loc[(reference["infant_group"] == infant_group)
                                   & (reference["kind"] == kind), "study"].unique())
    for study in studies:
        label = study + _jsd_label(jsd, condition or "", infant_group, kind, study, assignment)
        series.append((label, _reference_shares(reference, study, infant_group, kind,
                                                assignment), STUDY_COLORS.get(study, "0.6")))
    if not series:
        no_data(ax)
        return
    _bars(ax, series, _order(kind))
    ax.set_title(f"{kind} patterns, {infant_group} infants", fontsize=9)
    ax.set_ylabel("% of rolls" + (" (A-F)" if kind == "movement" else ""), fontsize=8)
    ax.legend(fontsize=6.5, loc="upper right")


def unique_patterns(runs: pd.DataFrame, conditions: Sequence[str] | None = None, *,
                    kind: str = "movement") -> Figure:
    """Fig. 5: distribution of the number of unique patterns per model.

    Parameters
    ----------
    runs : pandas.DataFrame
        The ``runs`` table (``n_unique_support``, ``n_unique_movement``,
        ``n_unique_patterns`` over each model's pattern episodes).
    conditions : sequence of str or None
        Conditions to show, one panel each; None shows every main condition with
        classified rolls.
    kind : {"movement", "support", "combined"}
        Which count: movement or support labels, or (support, movement) pairs.

    Returns
    -------
    matplotlib.figure.Figure
    """
    column = {"movement": "n_unique_movement", "support": "n_unique_support",
              "combined": "n_unique_patterns"}[kind]
    require(runs, ["condition", "train_body_age", column, "n_included"], "runs")
    rows = runs[runs["n_included"].fillna(0) > 0]
    if conditions is None:
        rows = paper_task(rows)
        conditions = list(dict.fromkeys(rows.sort_values("train_body_age")["condition"]))
    n = max(1, len(conditions))
    fig = new_figure(2.4 * n + 0.6, 2.6)
    axes = fig.subplots(1, n, squeeze=False)[0]
    if not conditions:
        no_data(axes[0], "no classified rolls")
        return fig
    top = int(max(1, rows[column].max() if not rows.empty else 1))
    for ax, condition in zip(axes, conditions, strict=True):
        counts = rows.loc[rows["condition"] == condition, column].astype(int)
        if counts.empty:
            no_data(ax, f"{condition}: no classified rolls")
            continue
        values = np.arange(1, top + 1)
        share = 100 * np.array([(counts == v).mean() for v in values])
        age = float(rows.loc[rows["condition"] == condition, "train_body_age"].iloc[0])
        ax.bar(values, share, color=age_color(age), edgecolor="0.2", linewidth=0.5)
        ax.set_xticks(values)
        ax.set_ylim(0, 100)
        ax.set_xlabel(f"unique {kind} patterns")
        ax.set_title(f"{condition} ({age_label(age)}, {len(counts)} models): "
                     f"{share[0]:.0f}% one", fontsize=8)
    axes[0].set_ylabel("models (%)")
    return fig


def single_model_patterns(patterns: pd.DataFrame, run: str | None = None) -> Figure:
    """Fig. 6a: support and movement patterns of one model over many episodes.

    Parameters
    ----------
    patterns : pandas.DataFrame
        The ``patterns`` table (rows with ``scope == "single_model"``).
    run : str or None
        The model; None takes the single model in the table.

    Returns
    -------
    matplotlib.figure.Figure
    """
    require(patterns, ["scope", "group", "kind", "pattern", "count", "share"], "patterns")
    rows = patterns[patterns["scope"] == "single_model"]
    run = run or (rows["group"].iloc[0] if not rows.empty else None)
    fig = new_figure(3.4, 3.6)
    axes = fig.subplots(2, 1)
    for ax, kind in zip(axes, KINDS, strict=True):
        sub = rows[(rows["group"] == run) & (rows["kind"] == kind)]
        if sub.empty or sub["count"].sum() == 0:
            no_data(ax, f"{kind}: no classified rolls")
            continue
        order = [*_order(kind), *(["other", "undetermined"] if kind == "movement" else [])]
        counts = sub.set_index("pattern")["count"].reindex(order).fillna(0)
        ax.bar(range(len(order)), 100 * counts / counts.sum(), color=AGE_ORANGE,
               edgecolor="0.2", linewidth=0.5)
        ax.set_xticks(range(len(order)), order)
        ax.set_ylabel("% of rolls", fontsize=8)
        ax.set_title(f"{kind} patterns of {run} ({int(counts.sum())} rolls)", fontsize=8)
    return fig


def jsd_intervals(jsd: pd.DataFrame, *, groups: Mapping[str, str] | None = None,
                  assignment: str = "corrected") -> Figure:
    """JSD of each age-matched comparison with its 95 % bootstrap interval (error bars).

    Parameters
    ----------
    jsd : pandas.DataFrame
        The ``jsd`` table (``jsd``, ``jsd_low``, ``jsd_high``, ``few_rolls``).
    groups : mapping of str to str or None
        Condition compared with each real-infant group (default age6 / age9).
    assignment : {"corrected", "paper"}
        K16 movement-row assignment.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per pattern kind; hollow markers flag JSDs from fewer than 20 rolls.
    """
    require(jsd, ["group", "kind", "study", "infant_group", "assignment", "jsd", "jsd_low",
                  "jsd_high", "few_rolls"], "jsd")
    groups = dict(groups or {"younger": "age6", "older": "age9"})
    fig = new_figure(6.0, 2.6)
    axes = fig.subplots(1, 2)
    for ax, kind in zip(axes, KINDS, strict=True):
        keep = [groups.get(i) == g for g, i in zip(jsd["group"], jsd["infant_group"],
                                                   strict=True)]
        rows = jsd[pd.Series(keep, index=jsd.index) & (jsd["kind"] == kind)
                   & (jsd["assignment"] == assignment) & jsd["jsd"].notna()]
        if "scope" in rows:
            rows = rows[rows["scope"] == "condition"]
        if rows.empty:
            no_data(ax, f"{kind}: no JSDs")
            continue
        y = np.arange(len(rows))
        err = np.vstack([rows["jsd"] - rows["jsd_low"], rows["jsd_high"] - rows["jsd"]])
        ax.errorbar(rows["jsd"], y, xerr=np.clip(err, 0, None), fmt="none", ecolor="0.3",
                    capsize=2, linewidth=0.8)
        few = rows["few_rolls"].astype(bool).to_numpy()
        ax.scatter(rows["jsd"][~few], y[~few], color=AGE_ORANGE, zorder=3, s=16)
        ax.scatter(rows["jsd"][few], y[few], facecolor="white", edgecolor=AGE_ORANGE,
                   zorder=3, s=16, label="fewer than 20 rolls")
        ax.set_yticks(y, [f"{g} vs {s} {i} (n={n})" for g, s, i, n in
                          zip(rows["group"], rows["study"], rows["infant_group"],
                              rows["n_model"], strict=True)], fontsize=6.5)
        ax.set_xlim(0, 1)
        base = float(rows["base"].iloc[0])
        ax.set_xlabel("JSD (bits)" if base == 2 else f"JSD (log base {base:g})", fontsize=8)
        ax.set_title(f"{kind} patterns, 95 % bootstrap", fontsize=8)
        if few.any():
            ax.legend(fontsize=6, loc="lower right")
    return fig
