"""Onset ages of the milestone ladder: shares of successful models per age, onsets, curves.

Pure functions on small tables. ``models`` has one row per trained model: ``milestone``,
``age`` (months), ``seed`` and ``successful`` (the model is successful, >= 30 of its 40
deterministic evaluation episodes, ``successful_model`` of the runs table).

* The share of successful models per milestone and age gets a Wilson interval
  (:func:`infantroll.report.intervals.wilson`).
* A milestone's **onset** is the youngest age at which more than half
  (:data:`ONSET_SHARE`) of the models are successful; "not reached" (None) where no
  age qualifies. Ages are the study's grid, so the onset is a grid age: the model
  reaches the milestone after the previous age and by this one.
* Its interval resamples each age's models with replacement (the ages stay as they
  are), recomputes the onset, and takes the 2.5th and 97.5th percentiles of the
  resampled onsets (no interpolation: each end is a grid age); a resample without an
  onset counts as later than every age, so an end there is "not reached" (inf).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from infantroll.report.intervals import CONFIDENCE, N_RESAMPLES, wilson

#: More than this share of an age's models must be successful for the onset.
ONSET_SHARE = 0.5
MODEL_COLUMNS: tuple[str, ...] = ("milestone", "age", "seed", "successful")


def _check(models: pd.DataFrame) -> None:
    missing = [c for c in MODEL_COLUMNS if c not in models]
    if missing:
        raise ValueError(f"models needs columns {list(MODEL_COLUMNS)}; missing {missing}")


def success_shares(models: pd.DataFrame) -> pd.DataFrame:
    """Per milestone and age: ``n_models``, ``n_successful``, ``share``, Wilson ``low``/``high``."""
    _check(models)
    rows = []
    for (milestone, age), sub in models.groupby(["milestone", "age"], sort=True):
        k, n = int(sub["successful"].astype(bool).sum()), len(sub)
        low, high = wilson(k, n)
        rows.append({"milestone": milestone, "age": float(age), "n_models": n,
                     "n_successful": k, "share": k / n, "low": low, "high": high})
    return pd.DataFrame(rows, columns=["milestone", "age", "n_models", "n_successful",
                                       "share", "low", "high"])


def onset_age(ages: Sequence[float], shares: Sequence[float],
              threshold: float = ONSET_SHARE) -> float | None:
    """The youngest age whose share of successful models exceeds ``threshold`` (None: none)."""
    hits = [float(a) for a, s in zip(ages, shares, strict=True) if s > threshold]
    return min(hits) if hits else None


@dataclass(frozen=True)
class Onset:
    """A milestone's onset age with its bootstrap interval (months; inf = not reached)."""

    milestone: str
    age: float | None  #: None: no age has most models successful
    low: float
    high: float
    n_models: int


def onset_interval(outcomes: Mapping[float, Sequence[bool]], *,
                   n_resamples: int = N_RESAMPLES, confidence: float = CONFIDENCE,
                   seed: int = 0) -> tuple[float, float]:
    """Percentile interval of the onset, resampling each age's models (inf: not reached)."""
    ages = sorted(outcomes)
    rng = np.random.default_rng(seed)
    draws = np.empty(n_resamples)
    for i in range(n_resamples):
        shares = [float(np.mean(rng.choice(np.asarray(outcomes[a], dtype=bool),
                                           size=len(outcomes[a]))))
                  if len(outcomes[a]) else 0.0 for a in ages]
        onset = onset_age(ages, shares)
        draws[i] = np.inf if onset is None else onset
    tail = 50.0 * (1.0 - confidence)
    low, high = np.percentile(draws, [tail, 100.0 - tail], method="inverted_cdf")
    return (float(low), float(high))


def onsets(models: pd.DataFrame, milestones: Sequence[str], *,
           n_resamples: int = N_RESAMPLES, seed: int = 0) -> list[Onset]:
    """The onset of each of ``milestones`` (in that order), with its interval."""
    _check(models)
    out = []
    for key in milestones:
        sub = models[models["milestone"] == key]
        per_age = {float(a): g["successful"].astype(bool).tolist()
                   for a, g in sub.groupby("age", sort=True)}
        if not per_age:
            out.append(Onset(key, None, np.nan, np.nan, 0))
            continue
        ages = list(per_age)
        age = onset_age(ages, [float(np.mean(v)) for v in per_age.values()])
        low, high = onset_interval(per_age, n_resamples=n_resamples, seed=seed)
        out.append(Onset(key, age, low, high, len(sub)))
    return out


def window_verdict(age: float | None, window: tuple[float, float] | None) -> str:
    """Where the model's onset lies against the infants' window, in words."""
    if window is None:
        return "window not stated"
    if age is None:
        return "not reached"
    low, high = window
    return "inside" if low <= age <= high else "earlier" if age < low else "later"


def _before(a: float | None, b: float | None) -> str:
    """``"earlier"``, ``"same age"``, ``"later"`` or ``"neither reached"`` (None: not reached)."""
    if a is None and b is None:
        return "neither reached"
    if b is None or (a is not None and a < b):
        return "earlier"
    if a is None or a > b:
        return "later"
    return "same age"


@dataclass(frozen=True)
class OrderPair:
    """Two milestones that the infants reach in a known order, and the model's order."""

    first: str  #: the infants' earlier milestone
    second: str
    #: when the model reaches ``first``: "earlier", "same age", "later" than ``second``,
    #: or "neither reached"
    model: str

    @property
    def verdict(self) -> str:
        """``"as infants"``, ``"reversed"``, ``"tie"`` or ``"undecided"``."""
        return {"earlier": "as infants", "later": "reversed", "same age": "tie"}.get(
            self.model, "undecided")


def order_pairs(onset_ages: Mapping[str, float | None],
                ranks: Mapping[str, int]) -> list[OrderPair]:
    """Every pair of milestones of different infant rank, infants' earlier one first.

    A milestone the model does not reach counts as later than every one it reaches.
    """
    keys = [k for k in ranks if k in onset_ages]
    pairs = []
    for i, a in enumerate(keys):
        for b in keys[i + 1:]:
            if ranks[a] == ranks[b]:
                continue  # the infants' order of these two is not known
            first, second = (a, b) if ranks[a] < ranks[b] else (b, a)
            pairs.append(OrderPair(first, second,
                                   _before(onset_ages[first], onset_ages[second])))
    return pairs


def mean_curves(curves: pd.DataFrame, runs: Mapping[str, tuple[str, float]]) -> pd.DataFrame:
    """Mean training success per milestone, age and timestep over the runs' curves.

    ``curves`` has ``run``, ``timesteps`` and ``recent_success`` (each run's curve.csv);
    ``runs`` maps a run to its (milestone, age); curves of other runs are left out.
    Returns ``milestone``, ``age``, ``timesteps``, ``success`` (mean) and ``n_runs``.
    """
    columns = ["milestone", "age", "timesteps", "success", "n_runs"]
    chosen = curves[curves["run"].isin(list(runs))]
    if chosen.empty:
        return pd.DataFrame(columns=columns)
    label = chosen["run"].map(runs)
    chosen = chosen.assign(milestone=label.map(lambda x: x[0]),
                           age=label.map(lambda x: float(x[1])))
    out = (chosen.groupby(["milestone", "age", "timesteps"])["recent_success"]
           .agg(success="mean", n_runs="count").reset_index())
    return out[columns]
