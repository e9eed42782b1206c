"""The rule that turns an interval or a test into a verdict, in one place.

Every verdict of the reproduction document's two tables (the findings table of
:mod:`infantroll.report.reproduction` and the claims table of
:mod:`infantroll.report.claims`) comes from these functions, so that the two tables
print one verdict for one claim:

* the paper states a **value**: ``consistent`` if it lies inside our 95 % interval,
  ``not reproduced`` if it lies outside;
* the paper states an **inequality** (ours < bound, ours > bound): ``consistent`` if it
  holds for the whole interval, ``not reproduced`` if it fails for the whole interval,
  ``undecided`` if the interval straddles the bound;
* a **named test** of a direction (a trend, a difference): ``consistent`` if it is
  significant in the paper's direction, ``not reproduced`` if significant in the other
  one, otherwise ``undecided`` (a test that finds nothing is no evidence against);
* an interval that cannot be computed (NaN, e.g. one model holds every value) decides
  nothing: ``undecided``;
* the paper states a **count of one model** ("several patterns"), which has no interval
  over models: ``consistent`` if every count reaches the paper's, ``not reproduced``
  otherwise.

A verdict never comes from a point estimate alone: with 8 to 16 models per age a share
of 94 % and one of 72 % are the same evidence for a "> 90 %" claim.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

CONSISTENT = "consistent"
#: Verdicts of a condition's change against its baseline (:func:`verdict_of_change`).
TOWARD = "toward the infants"
AWAY = "away from the infants"
NOT_REPRODUCED = "not reproduced"
UNDECIDED = "undecided"
#: Significance level of the named tests (two-sided).
ALPHA = 0.05


def _missing(x: float | None) -> bool:
    return x is None or (isinstance(x, float) and math.isnan(x))


def verdict_from_interval(low: float, high: float, *, value: float | None = None,
                          below: float | None = None, above: float | None = None) -> str:
    """The verdict on one paper statement from our 95 % interval ``[low, high]``.

    Give exactly one of ``value`` (the paper's number: inside the interval is
    consistent, outside is not reproduced), ``below`` (the paper says ours is below it:
    consistent if ``high < below``, not reproduced if ``low >= below``) or ``above``
    (consistent if ``low > above``, not reproduced if ``high <= above``); otherwise the
    interval straddles the bound and the verdict is undecided. A NaN bound is undecided.

    Raises
    ------
    ValueError
        If not exactly one of ``value``, ``below``, ``above`` is given.
    """
    given = [x is not None for x in (value, below, above)]
    if sum(given) != 1:
        raise ValueError("give exactly one of value, below, above")
    if _missing(low) or _missing(high):
        return UNDECIDED
    if value is not None:
        return CONSISTENT if low <= value <= high else NOT_REPRODUCED
    if below is not None:
        return CONSISTENT if high < below else NOT_REPRODUCED if low >= below else UNDECIDED
    assert above is not None
    return CONSISTENT if low > above else NOT_REPRODUCED if high <= above else UNDECIDED


def verdict_from_test(p_value: float, paper_direction: bool, alpha: float = ALPHA) -> str:
    """The verdict of a named two-sided test of a direction the paper states.

    ``paper_direction`` says whether our estimate points the paper's way (e.g. the
    share of successful models rises with age). Significant that way: consistent;
    significant the other way: not reproduced; not significant (or NaN): undecided.
    """
    if _missing(p_value) or p_value >= alpha:
        return UNDECIDED
    return CONSISTENT if paper_direction else NOT_REPRODUCED


def verdict_within_tolerance(ours: float, paper: float, tolerance: float) -> str:
    """Consistent if ``ours`` is within ``tolerance`` (relative) of ``paper``.

    For a statistic with no sensible interval over models (a minimum over all rolls of
    an age: a bootstrap cannot go below the smallest value it has seen), the project's
    tolerance stands in for one; outside it is not reproduced, NaN undecided.
    """
    if _missing(ours) or _missing(paper):
        return UNDECIDED
    return CONSISTENT if abs(ours - paper) <= tolerance * abs(paper) else NOT_REPRODUCED


def verdict_from_counts(counts: Iterable[int], at_least: int) -> str:
    """The verdict on a paper statement about counts of one model (Fig. 6a's patterns).

    Consistent if every count is at least ``at_least`` (e.g. 2 for "several support and
    movement patterns"), otherwise not reproduced; undecided for no counts.
    """
    found = list(counts)
    if not found:
        return UNDECIDED
    return CONSISTENT if all(c >= at_least for c in found) else NOT_REPRODUCED


def agree(verdicts: Iterable[str]) -> str:
    """One verdict for several readings of the same claim (e.g. both action modes).

    The readings' verdict if they all give the same one, otherwise undecided: a claim
    that holds under one reading of the method and not under another is not decided.
    """
    found = set(verdicts)
    return found.pop() if len(found) == 1 else UNDECIDED


def all_of(verdicts: Iterable[str]) -> str:
    """The verdict on a claim that every part holds (e.g. "all JSDs are below 0.3").

    Not reproduced if any part is not reproduced, consistent if every part is
    consistent, otherwise (some part undecided) undecided; undecided for no parts.
    """
    found = list(verdicts)
    if NOT_REPRODUCED in found:
        return NOT_REPRODUCED
    return CONSISTENT if found and all(v == CONSISTENT for v in found) else UNDECIDED


def at_thresholds(decide: Callable[[float], str], thresholds: Sequence[float],
                  fmt: Callable[[float], str] = lambda t: f"{t:g}") -> str:
    """How a verdict depends on a threshold the project chose: ``"10: consistent, ..."``."""
    return ", ".join(f"{fmt(t)}: {decide(t)}" for t in thresholds)


def no_change(n_models: int) -> str:
    """The verdict on a change that no interval decides, with the models it rests on."""
    return f"no detectable change at {n_models} seed{'s' if n_models != 1 else ''}"


def verdict_of_change(low: float, high: float, n_models: int, *,
                      labels: tuple[str, str] = (TOWARD, AWAY)) -> str:
    """The verdict on a condition's change against its baseline, from its 95 % interval.

    ``[low, high]`` is the interval of the change in the distance to the infants' value
    (condition minus baseline): ``labels[0]`` (toward the infants) only when the whole
    interval lies below zero, ``labels[1]`` (away) only when it lies wholly above, else
    (or with no interval) :func:`no_change` at ``n_models`` seeds. The one-sided rules
    are :func:`verdict_from_interval`'s; a measure without an infant value passes the
    change itself and ``labels=("lower", "higher")``.
    """
    if verdict_from_interval(low, high, below=0.0) == CONSISTENT:
        return labels[0]
    if verdict_from_interval(low, high, above=0.0) == CONSISTENT:
        return labels[1]
    return no_change(n_models)
