"""Every reading of the movement method, side by side, from the committed episodes.

The movement label of a roll depends on the reading of the method: the paper's wording
of leading / following (``movement_paper_timing``) or the authors' code's reversed
wording (``movement_code_timing``), in either action mode. These functions count, per
age, how many included rolls each reading puts into A-F, ``other`` and
``undetermined``, and measure why the rest fall outside A-F: which limb's timing is
undetermined, and which limb's timing no A-F row allows.

Inputs are included rolls (rows of ``episodes.parquet``) with the columns ``run``,
``train_body_age``, ``actions``, the two movement columns, ``timing_<limb>`` (in the
paper's wording, the analysis default), ``timing_source_<limb>`` and
``fit_reason_<limb>``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np
import pandas as pd

from infantroll.analysis.patterns import (
    ALLOWED_TIMINGS,
    MOVEMENT_PATTERNS,
    OTHER_MOVEMENT,
    STATIONARY,
    TIMED_LIMBS,
    TIMING_LABELS,
    UNDETERMINED,
    swap_leading_following,
)
from infantroll.analysis.sigmoid import FIT_REASON_KINDS as REASON_KINDS
from infantroll.analysis.sigmoid import fit_reason_kinds as reason_kinds
from infantroll.report.intervals import bootstrap_models

#: The movement column of each timing convention.
CONVENTION_COLUMNS: Mapping[str, str] = MappingProxyType({
    "paper": "movement_paper_timing", "code": "movement_code_timing"})


@dataclass(frozen=True)
class LabelShares:
    """Included rolls of one age, action mode and convention by movement label."""

    age: float
    actions: str
    convention: str
    n: int
    n_af: int
    n_other: int
    n_undetermined: int
    low: float  #: 95 % bootstrap interval (models resampled) of the A-F share
    high: float
    n_models: int
    undetermined_min: float  #: lowest share undetermined of one model
    undetermined_max: float

    @property
    def af_share(self) -> float:
        """Share of the rolls in A-F."""
        return self.n_af / self.n if self.n else np.nan


def af_counts(rolls: pd.DataFrame, convention: str) -> tuple[list[str], np.ndarray]:
    """Models (sorted) and per model its rolls in A-F and all its rolls, as ``(M, 2)``."""
    af = rolls[CONVENTION_COLUMNS[convention]].isin(MOVEMENT_PATTERNS).to_numpy()
    runs = rolls["run"].to_numpy()
    models = sorted(set(runs))
    return models, np.array([[af[runs == m].sum(), (runs == m).sum()] for m in models],
                            dtype=float).reshape(-1, 2)


def label_shares(rolls: pd.DataFrame, convention: str, *, age: float = np.nan,
                 actions: str = "") -> LabelShares:
    """A-F, ``other`` and ``undetermined`` counts of ``rolls`` under one convention.

    The A-F share's interval is a percentile bootstrap over models (whole models
    resampled), since rolls of one model are not independent.
    """
    labels = rolls[CONVENTION_COLUMNS[convention]]
    runs = rolls["run"].to_numpy()
    models, per_model = af_counts(rolls, convention)
    af = labels.isin(MOVEMENT_PATTERNS).to_numpy()
    und = (labels == UNDETERMINED).to_numpy()
    und_share = np.array([und[runs == m].mean() for m in models]) if models else np.array(
        [np.nan])

    def share(idx: np.ndarray) -> float:
        k, n = per_model[idx].sum(axis=0)
        return float(k / n) if n else np.nan

    low, high = bootstrap_models(len(models), share) if len(models) > 1 else (np.nan, np.nan)
    return LabelShares(age, actions, convention, len(labels), int(af.sum()),
                       int((labels == OTHER_MOVEMENT).sum()), int(und.sum()), low, high,
                       len(models), float(np.min(und_share)), float(np.max(und_share)))


def reading_table(rolls: pd.DataFrame) -> list[LabelShares]:
    """:func:`label_shares` per age, action mode and convention (ages and modes sorted)."""
    return [label_shares(sub, convention, age=float(age), actions=str(actions))
            for (age, actions), sub in rolls.groupby(["train_body_age", "actions"])
            for convention in CONVENTION_COLUMNS]


def closest_reading(table: list[LabelShares], targets: Mapping[float, float]
                    ) -> dict[float, LabelShares]:
    """Per age in ``targets``, the reading whose A-F share is nearest the target share."""
    out = {}
    for age, target in targets.items():
        rows = [r for r in table if r.age == age and r.n]
        if rows:
            out[age] = min(rows, key=lambda r: abs(r.af_share - target))
    return out


def _timings(rolls: pd.DataFrame, convention: str) -> pd.DataFrame:
    """``timing_<limb>`` columns renamed to the limbs, in the convention's wording."""
    timing = rolls[[f"timing_{limb}" for limb in TIMED_LIMBS]]
    timing.columns = pd.Index(TIMED_LIMBS)
    if convention == "code":
        timing = timing.apply(lambda col: col.map(
            lambda label: swap_leading_following({"x": label})["x"]))
    return timing


def limb_timing_shares(rolls: pd.DataFrame) -> pd.DataFrame:
    """Per timed limb, the share of ``rolls`` with each timing (paper's wording).

    Returns
    -------
    pandas.DataFrame
        Index the limbs, columns :data:`TIMING_LABELS`, rows summing to 1.
    """
    timing = _timings(rolls, "paper")
    return pd.DataFrame({label: (timing == label).mean() for label in TIMING_LABELS})


def breaking_timings(rolls: pd.DataFrame, convention: str) -> pd.Series:
    """Among the ``other`` rolls of a convention, which timing no A-F row allows.

    A limb breaks the rows when its timing (in the convention's wording) is one that
    limb has in no A-F row, e.g. CL ``leading`` (the rows allow CL synchronous or
    following); a roll may have several. ``"combination only"`` counts the rolls in
    which every limb's timing appears in some row but not together.

    Returns
    -------
    pandas.Series
        Share of the ``other`` rolls per ``"<limb> <timing>"`` (and ``"combination
        only"``), largest first; empty if there are none.
    """
    other = rolls[rolls[CONVENTION_COLUMNS[convention]] == OTHER_MOVEMENT]
    if other.empty:
        return pd.Series(dtype=float)
    timing = _timings(other, convention)
    breaks = pd.DataFrame({limb: ~timing[limb].isin(ALLOWED_TIMINGS[limb])
                           for limb in TIMED_LIMBS})
    shares = {}
    for limb in TIMED_LIMBS:
        for label in sorted(set(timing.loc[breaks[limb], limb])):
            shares[f"{limb} {label}"] = float(((timing[limb] == label) & breaks[limb]).mean())
    shares["combination only"] = float((~breaks.any(axis=1)).mean())
    return pd.Series(shares).sort_values(ascending=False, kind="stable")


def undetermined_reasons(rolls: pd.DataFrame, limb: str) -> pd.Series:
    """Among the rolls whose ``limb`` timing is undetermined, the share naming each reason.

    Reasons are not exclusive (a fit may sit on two bounds), so shares need not sum to 1.
    """
    reasons = rolls.loc[rolls[f"timing_{limb}"] == UNDETERMINED, f"fit_reason_{limb}"]
    kinds = reasons.fillna("").map(reason_kinds)
    n = max(len(kinds), 1)
    return pd.Series({k: sum(k in ks for ks in kinds) / n for k in REASON_KINDS})


def unrecorded_midpoints(rolls: pd.DataFrame) -> tuple[int, int]:
    """What the authors' labelling would need and the episodes lack.

    The authors' code labels a limb from its fit's midpoint whether or not the fit is
    determined. ``t_peak_<limb>`` holds the time the label used: a determined fit's
    midpoint, else the velocity peak, else nothing, so the midpoint of a fit that is not
    determined is not recorded.

    Returns
    -------
    tuple of int
        Limb timings of moving limbs whose fit is not determined (timing source
        ``velocity_peak`` or ``undetermined``), and rolls with at least one.
    """
    sources = rolls[[f"timing_source_{limb}" for limb in TIMED_LIMBS]]
    lacking = ~sources.isin(["fit", STATIONARY])
    return int(lacking.to_numpy().sum()), int(lacking.any(axis=1).sum())
