"""Per-model and per-condition summaries of classified episodes.

All functions take the tidy *episode table* that
:func:`infantroll.analysis.pipeline.episode_table` builds (one row per episode) and
return tidy pandas DataFrames. Columns they read:

``success`` (bool)
    The episode rolled over (rho reached 0.95).
``t_side_lying`` (s)
    Time from episode start to side-lying (rho >= 0.5): the roll duration.
``direction`` ("left", "right" or missing)
    Side rolled onto, known for successful episodes.
``included`` (bool)
    Classified and not excluded by the torso-fit R² test; only these enter pattern and
    velocity statistics.
``support``, ``movement``
    Pattern labels; ``v_TR`` ... ``v_CL`` normalised velocities (1/s).

Standard deviations are sample SDs (``ddof=1``), NaN for fewer than two values.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis._checks import one_of
from infantroll.analysis.divergence import JSD_BASE, bootstrap_jsd, jensen_shannon
from infantroll.analysis.patterns import (
    DIRECTIONS,
    LIMBS,
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    SUPPORT_PATTERNS,
    TIMED_LIMBS,
    TIMING_LABELS,
    TIMING_SOURCES,
    UNDETERMINED,
)
from infantroll.analysis.reference import (
    DEFAULT_ASSIGNMENT,
    real_infant_distribution,
    real_infant_patterns,
    reference_sets,
)

#: A model counts as successful if at least this share of its episodes roll (paper: 30/40).
SUCCESS_LINE = 0.75
PATTERN_KINDS: tuple[str, ...] = ("support", "movement")
#: A JSD from fewer model rolls than this is flagged ``few_rolls``: with so few rolls a
#: six-category distribution is mostly sampling noise.
MIN_JSD_ROLLS = 20


def laterality_index(directions: Iterable[str]) -> float:
    """Laterality index of a set of rolls.

    Parameters
    ----------
    directions : iterable of {"left", "right"}
        Side rolled onto, one entry per roll.

    Returns
    -------
    float
        ``(n_left - n_right) / (n_left + n_right)`` in [-1, 1]; NaN for no rolls.

    Raises
    ------
    ValueError
        If an entry is neither "left" nor "right".

    Notes
    -----
    +1 means every roll went onto the left side, -1 onto the right (K16's index; the
    paper reports ``|LI| = 1`` for every MIMo model). The authors' histogram labels the
    axis ends the other way round, which is cosmetic.
    """
    values = list(directions)
    bad = sorted({d for d in values if d not in DIRECTIONS}, key=repr)
    if bad:
        raise ValueError(f"directions must be 'left' or 'right', got {bad}")
    if not values:
        return float("nan")
    n_left = sum(d == "left" for d in values)
    n_right = len(values) - n_left
    return (n_left - n_right) / (n_left + n_right)


def pattern_categories(kind: str, *, drop_other: bool = False) -> tuple[str, ...]:
    """Category order for ``kind``: support codes, or A-F, ``"other"``, ``"undetermined"``.

    ``drop_other`` leaves only A-F (what is compared with real infants).
    """
    one_of(kind, "kind", PATTERN_KINDS)
    if kind == "support":
        return SUPPORT_PATTERNS
    return (MOVEMENT_PATTERNS if drop_other
            else (*MOVEMENT_PATTERNS, OTHER_MOVEMENT, UNDETERMINED))


def pattern_counts(labels: Iterable[str], kind: str, *, drop_other: bool = False) -> pd.Series:
    """Count labels into the fixed categories of ``kind`` (zeros included).

    Raises
    ------
    ValueError
        If a label is not a category of ``kind``.
    """
    cats = pattern_categories(kind)
    values = list(labels)
    bad = sorted({v for v in values if v not in cats}, key=repr)
    if bad:
        raise ValueError(f"{kind} labels must be in {cats}, got {bad}")
    counts = pd.Series(values, dtype=object).value_counts().reindex(list(cats), fill_value=0)
    counts = counts.astype(int).rename("count")
    counts.index.name = "pattern"
    if drop_other and kind == "movement":
        counts = counts.drop([OTHER_MOVEMENT, UNDETERMINED])
    return counts


def _groups(
    frame: pd.DataFrame, by: Sequence[str]
) -> Iterator[tuple[dict[str, Any], pd.DataFrame]]:
    keys = list(by)
    missing = [k for k in keys if k not in frame.columns]
    if missing:
        raise ValueError(
            f"grouping columns {missing} not in the table; it has {list(frame.columns)}"
        )
    if not keys:
        yield {}, frame
        return
    for values, sub in frame.groupby(keys, sort=True, dropna=False):
        yield dict(zip(keys, values, strict=True)), sub


def _stats(values: pd.Series, prefix: str) -> dict[str, float]:
    v = pd.to_numeric(values, errors="coerce").dropna().to_numpy(dtype=float)
    has = v.size > 0
    return {
        f"{prefix}_n": int(v.size),
        f"{prefix}_mean": float(v.mean()) if has else float("nan"),
        f"{prefix}_sd": float(v.std(ddof=1)) if v.size > 1 else float("nan"),
        f"{prefix}_median": float(np.median(v)) if has else float("nan"),
        f"{prefix}_min": float(v.min()) if has else float("nan"),
        f"{prefix}_max": float(v.max()) if has else float("nan"),
    }


def _mean(values: Any) -> float:
    """Mean as float, NaN for no values (instead of a numpy warning)."""
    arr = np.asarray(values, dtype=float)
    return float(arr.mean()) if arr.size else float("nan")


def _velocity_stats(included: pd.DataFrame) -> dict[str, float]:
    row: dict[str, float] = {}
    for limb in LIMBS:
        col = included[f"v_{limb}"] if f"v_{limb}" in included else pd.Series(dtype=float)
        stats = _stats(col, f"v_{limb}")
        row.update({key: stats[key] for key in (f"v_{limb}_mean", f"v_{limb}_sd")})
    return row


def _unique_patterns(included: pd.DataFrame) -> dict[str, int]:
    # An undetermined roll shows no pattern we could name, so it adds no unique pattern.
    known = included[included["movement"] != UNDETERMINED]
    return {
        "n_unique_support": int(included["support"].nunique()),
        "n_unique_movement": int(known["movement"].nunique()),
        "n_unique_patterns": int(known[["support", "movement"]].drop_duplicates().shape[0]),
    }


def _model_row(sub: pd.DataFrame, success_line: float) -> dict[str, Any]:
    success = sub["success"].astype(bool)
    included = sub[sub["included"].astype(bool)]
    rolled = sub[success]
    n = int(len(sub))
    rate = float(success.mean()) if n else float("nan")
    directions = rolled["direction"].dropna()
    row: dict[str, Any] = {
        "n_episodes": n,
        "n_success": int(success.sum()),
        "success_rate": rate,
        "successful_model": bool(rate >= success_line),
        "n_classified": int(sub["classified"].sum()) if "classified" in sub else len(included),
        "n_included": int(len(included)),
        "laterality_index": laterality_index(directions),
        "n_left": int((directions == "left").sum()),
        "n_right": int((directions == "right").sum()),
    }
    row.update(_stats(rolled["t_side_lying"], "duration_s"))
    row.update(_velocity_stats(included))
    row.update(_unique_patterns(included))
    return row


def model_summary(
    episodes: pd.DataFrame,
    *,
    by: Sequence[str] = ("run", "embodiment"),
    success_line: float = SUCCESS_LINE,
) -> pd.DataFrame:
    """One row per model: success, durations, velocities, laterality, unique patterns.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table (module docstring).
    by : sequence of str, default ("run", "embodiment")
        Columns that identify a model (one trained policy on one embodiment).
    success_line : float, default 0.75
        A model is ``successful_model`` if ``success_rate >= success_line`` (paper:
        at least 30 of 40 episodes; the authors' later tools use ``>``).

    Returns
    -------
    pandas.DataFrame
        The ``by`` columns, then ``n_episodes``, ``n_success``, ``success_rate``,
        ``successful_model``, ``n_classified``, ``n_included``, ``laterality_index``,
        ``n_left``, ``n_right``, ``duration_s_{n,mean,sd,median,min,max}`` (side-lying
        time of successful episodes), ``v_{limb}_{mean,sd}`` (included episodes),
        ``n_unique_support``, ``n_unique_movement`` and ``n_unique_patterns``.

    Notes
    -----
    Durations and laterality use every successful episode; velocities and patterns
    only included ones (classified and not excluded). The paper counts "unique
    coordination patterns" without saying which labels; we report support,
    movement (``"other"`` counts as one pattern, ``"undetermined"`` rolls count for
    none) and their combination.
    """
    rows = [{**key, **_model_row(sub, success_line)} for key, sub in _groups(episodes, by)]
    return pd.DataFrame(rows)


def condition_summary(
    episodes: pd.DataFrame,
    *,
    condition: Sequence[str] = ("embodiment",),
    model: Sequence[str] = ("run",),
    success_line: float = SUCCESS_LINE,
) -> pd.DataFrame:
    """One row per condition (e.g. training age): the paper's Fig. 2 and 6 quantities.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table of many models.
    condition : sequence of str, default ("embodiment",)
        Columns that define a condition.
    model : sequence of str, default ("run",)
        Columns that, within a condition, identify one model.
    success_line : float, default 0.75
        See :func:`model_summary`.

    Returns
    -------
    pandas.DataFrame
        The ``condition`` columns, then ``n_models``, ``n_successful_models``,
        ``share_successful_models`` (the paper's success rate), ``mean_success_rate``
        (episode level), ``duration_s_*`` pooled over successful episodes,
        ``v_{limb}_{mean,sd}`` pooled over included episodes, ``mean_abs_laterality``,
        ``share_abs_laterality_one``, ``mean_unique_movement`` and
        ``share_one_{support,movement,combined}_pattern`` (over models with at least one
        included episode).
    """
    models = model_summary(episodes, by=(*condition, *model), success_line=success_line)
    rows = []
    for key, sub in _groups(episodes, condition):
        mod = models
        for col, value in key.items():
            mod = mod[mod[col].isna()] if pd.isna(value) else mod[mod[col] == value]
        with_patterns = mod[mod["n_included"] > 0]
        li = mod["laterality_index"].dropna().abs()
        row: dict[str, Any] = {
            **key,
            "n_models": int(len(mod)),
            "n_successful_models": int(mod["successful_model"].sum()),
            "share_successful_models": _mean(mod["successful_model"]),
            "mean_success_rate": _mean(mod["success_rate"]),
            "mean_abs_laterality": _mean(li),
            "share_abs_laterality_one": _mean(np.isclose(li, 1.0)),
            "mean_unique_movement": _mean(with_patterns["n_unique_movement"]),
        }
        for label, col in (("support", "n_unique_support"), ("movement", "n_unique_movement"),
                           ("combined", "n_unique_patterns")):
            row[f"share_one_{label}_pattern"] = _mean(with_patterns[col] == 1)
        row.update(_stats(sub[sub["success"].astype(bool)]["t_side_lying"], "duration_s"))
        row.update(_velocity_stats(sub[sub["included"].astype(bool)]))
        rows.append(row)
    return pd.DataFrame(rows)


def pattern_distribution(
    episodes: pd.DataFrame,
    kind: str,
    *,
    by: Sequence[str] = (),
    drop_other: bool = False,
) -> pd.DataFrame:
    """Tidy pattern distribution of included episodes.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table.
    kind : {"support", "movement"}
        Which label.
    by : sequence of str, default ()
        Grouping columns (empty: one distribution over all rows).
    drop_other : bool, default False
        For movement, leave ``"other"`` out so that A-F shares sum to 1 (the authors'
        normalisation before comparing with real infants).

    Returns
    -------
    pandas.DataFrame
        ``by`` columns, ``kind``, ``pattern``, ``count``, ``share`` (count over the
        group's total in the listed categories; NaN if that total is 0).
    """
    frames = []
    for key, sub in _groups(episodes, by):
        labels = sub.loc[sub["included"].astype(bool), kind]
        counts = pattern_counts(labels, kind, drop_other=drop_other)
        total = int(counts.sum())
        frame = counts.reset_index()
        frame["share"] = counts.to_numpy() / total if total else np.nan
        for col, value in reversed(list(key.items())):
            frame.insert(0, col, value)
        frame.insert(len(key), "kind", kind)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def jsd_table(
    episodes: pd.DataFrame,
    *,
    by: Sequence[str] = (),
    assignment: str = DEFAULT_ASSIGNMENT,
    base: float = JSD_BASE,
) -> pd.DataFrame:
    """Jensen-Shannon divergence of each group against every real-infant distribution.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table.
    by : sequence of str, default ()
        Grouping columns (e.g. ``("embodiment",)``).
    assignment : {"corrected", "paper"}, default "corrected"
        K16 movement-row assignment (:mod:`infantroll.analysis.reference`).
    base : float, default 2
        Log base, recorded in the ``base`` column (base 2: values in [0, 1]).

    Returns
    -------
    pandas.DataFrame
        ``by`` columns, ``kind``, ``study``, ``infant_group``, ``assignment``, ``n_model``
        (rolls of the group in the compared categories), ``n_reference`` (real rolls),
        ``jsd`` (NaN if the group has no rolls in those categories), ``jsd_low`` and
        ``jsd_high`` (95 % percentile bootstrap interval,
        :func:`~infantroll.analysis.divergence.bootstrap_jsd`: the model's included
        rolls and the real-infant rolls implied by their N resampled), ``few_rolls``
        (``n_model`` below :data:`MIN_JSD_ROLLS`) and ``base``.

    Notes
    -----
    Support distributions compare all six codes. Movement distributions compare A-F
    only: real-infant shares are of all rolls and leave the remainder unreported, so
    both sides are renormalised over A-F and ``"other"`` rolls are dropped (as the
    authors do).
    """
    rows = []
    for key, sub in _groups(episodes, by):
        labels = {k: sub.loc[sub["included"].astype(bool), k] for k in PATTERN_KINDS}
        for study, group, kind in reference_sets(assignment):
            everything = pattern_counts(labels[kind], kind)
            ours = pattern_counts(labels[kind], kind, drop_other=True)
            ref = real_infant_distribution(study, group, kind, assignment=assignment)
            n_model = int(ours.sum())
            jsd = jensen_shannon(ours.to_numpy(), ref.to_numpy(), base) if n_model else np.nan
            n_ref = _reference_rolls(study, group, kind, assignment)
            low, high = bootstrap_jsd(everything.to_numpy(),
                                      reference_counts(ref.to_numpy(), n_ref), len(ours),
                                      base=base)
            rows.append({**key, "kind": kind, "study": study, "infant_group": group,
                         "assignment": assignment, "n_model": n_model,
                         "n_reference": n_ref, "jsd": jsd, "jsd_low": low, "jsd_high": high,
                         "few_rolls": bool(n_model < MIN_JSD_ROLLS), "base": float(base)})
    return pd.DataFrame(rows)


def reference_counts(percent: np.ndarray, n_rolls: int) -> np.ndarray:
    """Real-infant roll counts implied by published percentages and N, plus the rest.

    ``round(percent / 100 * n_rolls)`` per category (the derivation in the reference
    notes), followed by one entry for the rolls the categories leave out (movement
    studies report A-F of all rolls; the remainder is their "other"), at least 0.
    """
    counts = np.rint(np.nan_to_num(np.asarray(percent, dtype=float)) / 100.0 * n_rolls)
    counts = counts.astype(np.int64)
    return np.append(counts, max(int(n_rolls) - int(counts.sum()), 0))


def _reference_rolls(study: str, group: str, kind: str, assignment: str) -> int:
    rows = real_infant_patterns(assignment)
    sel = rows[(rows.study == study) & (rows.infant_group == group) & (rows.kind == kind)]
    return int(sel["n_rolls"].iloc[0])


# -- timings: why a roll is "other", and the model-free cross-check ---------------------
#: Order of the limbs in a timing tuple (as in the pattern table): IL, IA, CA, CL.
TUPLE_LIMBS: tuple[str, ...] = ("IL", "IA", "CA", "CL")
_SWAP = {"leading": "following", "following": "leading"}


def _included(episodes: pd.DataFrame) -> pd.DataFrame:
    return episodes[episodes["included"].astype(bool)]


def _timing_frame(episodes: pd.DataFrame, swap: bool) -> pd.DataFrame:
    frame = _included(episodes)[[f"timing_{k}" for k in TUPLE_LIMBS]]
    frame.columns = list(TUPLE_LIMBS)
    # Simultaneous swap (pandas matches every key against the original values).
    return frame.replace(_SWAP) if swap else frame


def timing_tuples(episodes: pd.DataFrame, *, swap: bool = False) -> dict[str, dict[str, Any]]:
    """Distribution of (IL, IA, CA, CL) timing tuples over included rolls.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table with ``timing_<limb>`` columns.
    swap : bool, default False
        Exchange leading and following (the other timing convention).

    Returns
    -------
    dict
        ``"IL/IA/CA/CL"`` string (e.g. ``"stationary/stationary/synchronous/leading"``)
        to ``{"count", "share"}``, most frequent first.
    """
    frame = _timing_frame(episodes, swap)
    keys = frame.astype(str).agg("/".join, axis=1) if len(frame) else pd.Series(dtype=str)
    counts = keys.value_counts()
    total = int(counts.sum())
    return {str(k): {"count": int(v), "share": v / total} for k, v in counts.items()}


def timing_shares(episodes: pd.DataFrame, *, swap: bool = False) -> dict[str, dict[str, float]]:
    """Per timed limb, the share of included rolls with each timing.

    Returns ``{limb: {timing: share}}`` over :data:`TIMING_LABELS` (stationary,
    leading, synchronous, following, undetermined); shares are NaN without rolls.
    """
    frame = _timing_frame(episodes, swap)
    out = {}
    for limb in TUPLE_LIMBS:
        counts = frame[limb].value_counts().reindex(list(TIMING_LABELS), fill_value=0)
        total = int(counts.sum())
        out[limb] = {k: (int(v) / total if total else float("nan")) for k, v in counts.items()}
    return out


def timing_cross_check(episodes: pd.DataFrame, *, window_s: float) -> pd.DataFrame:
    """How often fit-based and model-free timings agree, and where labels came from.

    Parameters
    ----------
    episodes : pandas.DataFrame
        Episode table of one group (included rolls are used).
    window_s : float
        Half-width of the timing window the analysis used (s).

    Returns
    -------
    pandas.DataFrame
        One row per limb (TR, IA, CA, IL, CL): ``n_rolls``; ``n_<source>`` per
        :data:`~infantroll.analysis.patterns.TIMING_SOURCES` (timed limbs only);
        ``n_compared`` (rolls where both timings exist: a determined fit and a velocity
        peak, limb not stationary), ``n_agree`` and ``agreement`` (share of those with
        the same timing label). For TR, compared rolls have a velocity peak, and
        agreement means it lies within ``window_s`` of T_TR; ``median_offset_s`` is the
        median of (fit midpoint - velocity peak) over the compared rolls.
    """
    inc = _included(episodes)
    rows = []
    torso = inc["t_torso"] - inc["t_vpeak_TR"] if len(inc) else pd.Series(dtype=float)
    torso = torso.dropna()
    rows.append({"limb": "TR", "n_rolls": len(inc), "n_compared": int(torso.size),
                 "n_agree": int((torso.abs() <= window_s).sum()),
                 "median_offset_s": float(torso.median()) if torso.size else float("nan")})
    for limb in TIMED_LIMBS:
        source = inc[f"timing_source_{limb}"]
        model_free = inc[f"timing_mf_{limb}"]
        both = (source == "fit") & model_free.isin(("leading", "synchronous", "following"))
        offset = (inc[f"t_peak_{limb}"] - inc[f"t_vpeak_{limb}"])[both]
        row: dict[str, Any] = {"limb": limb, "n_rolls": len(inc)}
        row.update({f"n_{s}": int((source == s).sum()) for s in TIMING_SOURCES})
        row.update({"n_compared": int(both.sum()),
                    "n_agree": int((inc[f"timing_{limb}"] == model_free)[both].sum()),
                    "median_offset_s": float(offset.median()) if both.any() else float("nan")})
        rows.append(row)
    out = pd.DataFrame(rows)
    out["agreement"] = out["n_agree"] / out["n_compared"].where(out["n_compared"] > 0)
    return out
