"""Real-infant reference data (K16, K21, S24) shipped as package data.

The numbers live in ``infantroll/data/real_infants/``: ``patterns.csv`` (one
percentage per row, each with its source and certainty) and ``studies.toml``
(citations, roll durations, and the two K16 movement-row assignments);
``milestones.toml`` the infants' onset windows of the motor milestones of the ladder
study (:func:`infant_milestones`; docs/reference.md#motor-milestones).

K16 movement rows
-----------------
The authors' code labels the two K16 movement rows in a way that contradicts the K16
roll counts and the nesting of movement within support patterns (details in
``studies.toml``). Both readings ship:

``"paper"``
    The code's labelling, which the ICDL figure and its JSDs were built from.
``"corrected"`` (default)
    Rows swapped between the age groups (A/B exchanged in the 86-roll group), which
    fits the counts, the nesting and a second data file of the authors.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from importlib.resources import files
from types import MappingProxyType
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis._checks import one_of
from infantroll.analysis.patterns import MOVEMENT_PATTERNS, SUPPORT_PATTERNS

ASSIGNMENTS: tuple[str, ...] = ("corrected", "paper")
#: Default K16 movement-row assignment; see the module docstring.
DEFAULT_ASSIGNMENT = "corrected"
KINDS: tuple[str, ...] = ("support", "movement")
#: Age range (months) of each real-infant group, as the paper defines them.
AGE_GROUPS: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"younger": (5.0, 7.0), "older": (8.0, 10.0)}
)

_PACKAGE = "infantroll"
_FOLDER = ("data", "real_infants")


def _resource(name: str) -> Any:
    node = files(_PACKAGE)
    for part in (*_FOLDER, name):
        node = node / part
    return node


@cache
def _pattern_rows() -> pd.DataFrame:
    with _resource("patterns.csv").open("r", encoding="utf-8") as fh:
        return pd.read_csv(fh, comment="#", keep_default_na=False,
                           dtype={"percent": float, "n_rolls": int})


@cache
def _studies() -> dict[str, Any]:
    return tomllib.loads(_resource("studies.toml").read_text(encoding="utf-8"))


def real_infant_patterns(assignment: str = DEFAULT_ASSIGNMENT) -> pd.DataFrame:
    """Real-infant pattern percentages, one row per number.

    Parameters
    ----------
    assignment : {"corrected", "paper"}, default "corrected"
        Which K16 movement-row assignment to use (module docstring).

    Returns
    -------
    pandas.DataFrame
        Columns ``study``, ``infant_group``, ``kind``, ``pattern``, ``percent``,
        ``assignment`` (the one requested), ``n_rolls``, ``certainty``, ``source``,
        ``note``. Percentages are of all analysed rolls, as published (movement rows
        need not sum to 100).
    """
    one_of(assignment, "assignment", ASSIGNMENTS)
    rows = _pattern_rows()
    chosen = rows[rows["assignment"].isin(("both", assignment))].copy()
    chosen["assignment"] = assignment
    return chosen.reset_index(drop=True)


def real_infant_distribution(
    study: str, infant_group: str, kind: str, *, assignment: str = DEFAULT_ASSIGNMENT
) -> pd.Series:
    """One published distribution as percentages indexed by pattern.

    Parameters
    ----------
    study : {"K16", "K21", "S24"}
        Source study.
    infant_group : {"younger", "older"}
        Age group.
    kind : {"support", "movement"}
        Pattern family.
    assignment : {"corrected", "paper"}, default "corrected"
        K16 movement-row assignment.

    Returns
    -------
    pandas.Series
        Percent per pattern, in :data:`~infantroll.analysis.patterns.SUPPORT_PATTERNS`
        or ``MOVEMENT_PATTERNS`` order.

    Raises
    ------
    ValueError
        If that study does not report that distribution (e.g. S24 support).
    """
    one_of(kind, "kind", KINDS)
    rows = real_infant_patterns(assignment)
    sel = rows[(rows.study == study) & (rows.infant_group == infant_group) & (rows.kind == kind)]
    if sel.empty:
        available = sorted(set(zip(rows.study, rows.infant_group, rows.kind, strict=True)))
        raise ValueError(f"no {kind} distribution for {study} {infant_group}; available: "
                         f"{available}")
    order = SUPPORT_PATTERNS if kind == "support" else MOVEMENT_PATTERNS
    return sel.set_index("pattern")["percent"].reindex(list(order)).rename(
        f"{study} {infant_group} {kind}")


def reference_sets(assignment: str = DEFAULT_ASSIGNMENT) -> list[tuple[str, str, str]]:
    """All (study, infant_group, kind) triples that have a distribution."""
    rows = real_infant_patterns(assignment)
    triples = rows[["study", "infant_group", "kind"]].drop_duplicates()
    return [tuple(r) for r in triples.itertuples(index=False, name=None)]


def real_infant_durations() -> pd.DataFrame:
    """Published real-infant roll durations (S24 supine-to-lateral 3.6 +- 2.8 s).

    Returns
    -------
    pandas.DataFrame
        Columns ``study``, ``infant_group``, ``quantity``, ``mean_s``, ``sd_s``,
        ``n_infants``, ``certainty``, ``source``, ``note``.
    """
    return pd.DataFrame(_studies()["durations"])


def study_info() -> dict[str, dict[str, str]]:
    """Citation, groups and certainty notes per study (a fresh copy)."""
    return {k: dict(v) for k, v in _studies()["studies"].items()}


def assignment_note(assignment: str = DEFAULT_ASSIGNMENT) -> dict[str, Any]:
    """What an assignment means, for writing next to results.

    Returns
    -------
    dict
        ``used`` (the assignment), ``default`` (the package default), ``is_default``,
        ``description`` (why and what), and ``alternative`` (the other choice).
    """
    one_of(assignment, "assignment", ASSIGNMENTS)
    meta = _studies()
    if meta["default_assignment"] != DEFAULT_ASSIGNMENT:
        raise RuntimeError("studies.toml and reference.DEFAULT_ASSIGNMENT disagree")
    return {
        "used": assignment,
        "default": DEFAULT_ASSIGNMENT,
        "is_default": assignment == DEFAULT_ASSIGNMENT,
        "description": meta["assignments"][assignment]["description"],
        "alternative": next(a for a in ASSIGNMENTS if a != assignment),
    }


def age_group(months: float) -> str | None:
    """Real-infant group whose age range holds ``months`` ("younger", "older" or None)."""
    if not np.isfinite(months):
        return None
    for name, (lo, hi) in AGE_GROUPS.items():
        if lo <= months <= hi:
            return name
    return None


# -- the paper's own numbers ------------------------------------------------------------
@dataclass(frozen=True)
class PaperNumbers:
    """The paper's numbers infantroll compares itself with (``data/paper/paper.toml``)."""

    nine_month_share: float
    nine_month_models: int
    selected_alpha: float
    alpha_rule_share: float
    selected_lr: float
    min_duration_ms: Mapping[float, float]
    median_6mo_ms: float
    faster_than_infants: float
    velocity: Mapping[float, Mapping[str, tuple[float, float]]]
    jsd_limit_nats: float
    pooled_jsd_nats: Mapping[tuple[float, str, str], float]
    one_pattern_below: float
    #: Share of the authors' pooled episodes in A-F per age (their code, every roll
    #: labelled from whatever its fit returns).
    authors_af_share: Mapping[float, float]
    authors_tries_per_model: int


def _by_age(table: Mapping[str, Any]) -> dict[float, Any]:
    return {float(age): value for age, value in table.items()}


@cache
def paper_numbers() -> PaperNumbers:
    """The paper's numbers, read once from the package data."""
    raw = tomllib.loads((files(_PACKAGE) / "data" / "paper" / "paper.toml")
                        .read_text(encoding="utf-8"))
    s, d, v, j = raw["success"], raw["durations"], raw["velocities"], raw["jsd"]
    means, sds = _by_age(v["mean"]), _by_age(v["sd"])
    velocity = {age: MappingProxyType({limb: (float(m), float(sds[age][limb]))
                                       for limb, m in limbs.items()})
                for age, limbs in means.items()}
    return PaperNumbers(
        nine_month_share=float(s["nine_month_share"]),
        nine_month_models=int(s["nine_month_models"]),
        selected_alpha=float(s["selected_alpha"]),
        alpha_rule_share=float(s["alpha_rule_share"]),
        selected_lr=float(s["selected_lr"]),
        min_duration_ms=MappingProxyType({a: float(ms) for a, ms in _by_age(d["min_ms"]).items()}),
        median_6mo_ms=float(d["median_6mo_ms"]),
        faster_than_infants=float(d["faster_than_infants"]),
        velocity=MappingProxyType(velocity),
        jsd_limit_nats=float(j["limit_nats"]),
        pooled_jsd_nats=MappingProxyType({(float(r["age"]), r["kind"], r["study"]):
                                          float(r["nats"]) for r in j["pooled_nats"]}),
        one_pattern_below=float(raw["patterns"]["one_pattern_below"]),
        authors_af_share=MappingProxyType({a: float(x) for a, x in _by_age(
            raw["authors_movement"]["af_share"]).items()}),
        authors_tries_per_model=int(raw["authors_movement"]["tries_per_model"]),
    )


# -- infants' motor milestones -----------------------------------------------------------
@dataclass(frozen=True)
class InfantMilestone:
    """One motor milestone's onset window in infants (``data/real_infants/milestones.toml``).

    ``window`` is ``(low, high)`` in months, or None where the sources we hold give none
    (``note`` says why); ``rank`` is the infants' order (equal ranks: order not known).
    """

    key: str
    label: str
    rank: int
    source: str
    citation: str
    window: tuple[float, float] | None
    statistic: str
    note: str


@dataclass(frozen=True)
class MilestoneReference:
    """The infants' milestones in their order, and the paper's statements about them."""

    milestones: tuple[InfantMilestone, ...]
    rolling_ages: tuple[float, float]  #: the paper's "between 2 and 7 months"
    rolling_text: str
    order_text: str
    paper_citation: str

    def milestone(self, key: str) -> InfantMilestone:
        """The milestone called ``key``."""
        for m in self.milestones:
            if m.key == key:
                return m
        raise ValueError(f"no infant milestone {key!r}; known: "
                         f"{[m.key for m in self.milestones]}")


def _infant_milestone(row: Mapping[str, Any], sources: Mapping[str, Any]) -> InfantMilestone:
    has_window = "window_low" in row and "window_high" in row
    return InfantMilestone(
        key=str(row["key"]), label=str(row["label"]), rank=int(row["rank"]),
        source=str(row["source"]), citation=str(sources[row["source"]]["citation"]),
        window=(float(row["window_low"]), float(row["window_high"])) if has_window else None,
        statistic=str(row.get("statistic", "")), note=str(row.get("note", "")))


@cache
def infant_milestones() -> MilestoneReference:
    """The infants' milestone windows, read once from the package data, in rank order."""
    raw = tomllib.loads(_resource("milestones.toml").read_text(encoding="utf-8"))
    rows = sorted(raw["milestones"], key=lambda r: int(r["rank"]))
    paper = raw["paper"]
    low, high = paper["rolling_ages"]
    return MilestoneReference(
        milestones=tuple(_infant_milestone(r, raw["sources"]) for r in rows),
        rolling_ages=(float(low), float(high)), rolling_text=str(paper["rolling_text"]),
        order_text=str(paper["order_text"]), paper_citation=str(paper["citation"]))
