"""Support and movement patterns of one roll, after Kobayashi, Watanabe & Taga (2016).

Vocabulary
----------
TR, IA, CA, IL, CL
    Torso, ipsilateral arm, contralateral arm, ipsilateral leg, contralateral leg.
    *Ipsilateral* is the side the infant rolls onto. Arms are tracked at the wrist
    marker, legs at the ankle marker, the torso at a ventral chest marker.
Support patterns (which of IA and IL stay still while the torso turns)
    ``TS`` both; ``IA`` only IA, IL moves forward; ``IAb`` only IA, IL moves backward;
    ``IL`` only IL, IA moves forward; ``ILb`` only IL, IA moves backward; ``NS`` neither.
Movement patterns (timing of each limb's peak velocity relative to the torso's),
    as (IL, IA, CA, CL): ``A`` (stat, stat, sync, sync), ``B`` (stat, stat, sync, foll),
    ``C`` (sync, stat, sync, sync), ``D`` (sync, stat, sync, foll),
    ``E`` (stat, sync, sync, foll), ``F`` (sync, sync, sync, sync); every other
    combination is ``"other"``; a roll in which some limb's timing cannot be determined
    is ``"undetermined"``, a separate category.
Timing sources (where each limb's timing comes from)
    ``fit``: the midpoint of a *determined* sigmoid fit; ``velocity_peak``: the fit is
    not determined, so the time of the largest lateral velocity towards the rolling
    side inside the crop is used (model-free); ``stationary``: the limb is judged
    stationary or does not move, so it needs no peak; ``undetermined``: neither.
    The velocity peak is taken in the direction of the limb's main excursion, which is
    "towards the rolling side" for every limb that moves that way; an ipsilateral
    limb that moves backward (IAb, ILb) is timed by its backward peak, as its fit
    midpoint would time its backward transition.

This module holds the vocabulary and the rules from timings to patterns;
:mod:`infantroll.analysis.limbs` the limb signals (orientation, speed, velocity peaks)
and :mod:`infantroll.analysis.classify` the classification of one roll
(:func:`~infantroll.analysis.classify.classify_roll`).
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

LIMBS: tuple[str, ...] = ("TR", "IA", "CA", "IL", "CL")
TIMED_LIMBS: tuple[str, ...] = ("IA", "IL", "CA", "CL")
#: Only the ipsilateral limbs are tested for being stationary (K16; the authors' code).
SUPPORT_LIMBS: tuple[str, ...] = ("IA", "IL")
SUPPORT_PATTERNS: tuple[str, ...] = ("TS", "IA", "IAb", "IL", "ILb", "NS")
MOVEMENT_PATTERNS: tuple[str, ...] = ("A", "B", "C", "D", "E", "F")
OTHER_MOVEMENT = "other"
#: Movement label of a roll in which some limb's timing could not be determined (never
#: folded into ``"other"``).
UNDETERMINED = "undetermined"
TIMINGS: tuple[str, ...] = ("stationary", "leading", "synchronous", "following")
#: Every timing a limb can get, ``"undetermined"`` included.
TIMING_LABELS: tuple[str, ...] = (*TIMINGS, UNDETERMINED)
TIMING_SOURCES: tuple[str, ...] = ("fit", "velocity_peak", "stationary", UNDETERMINED)
#: The timing source of a limb timed by the midpoint of a fit that is *not* determined:
#: only with ``undetermined_timing="fit_midpoint"`` (the authors' labelling), never by
#: default, so it is not one of :data:`TIMING_SOURCES`.
UNDETERMINED_FIT = "undetermined_fit"
#: How a limb whose fit is not determined is timed: ``"velocity_peak"`` (the default:
#: the model-free velocity peak, else undetermined) or ``"fit_midpoint"`` (the
#: authors' code: the fit's midpoint whatever the fit, so no roll is undetermined).
UNDETERMINED_TIMINGS: tuple[str, ...] = ("velocity_peak", "fit_midpoint")
#: ``"strict"``: F needs four synchronous limbs (paper, older code). ``"loose"``: every
#: roll without a stationary ipsilateral limb is F (the authors' newest code).
F_RULES: tuple[str, ...] = ("strict", "loose")
DIRECTIONS: tuple[str, ...] = ("left", "right")
#: ``"paper"``: a limb peaking before the torso window is leading, after it following
#: (the paper's wording). ``"code"``: the reverse, as the authors' analysis code labels it.
TIMING_CONVENTIONS: tuple[str, ...] = ("paper", "code")
_SWAPPED = MappingProxyType({"leading": "following", "following": "leading"})

#: The timing of a limb that does not move in the window (it needs no peak).
STATIONARY = "stationary"
_STAT, _SYNC, _FOLL = STATIONARY, "synchronous", "following"
#: Movement pattern by the timing tuple (IL, IA, CA, CL), paper appendix.
MOVEMENT_BY_TIMING: Mapping[tuple[str, str, str, str], str] = MappingProxyType({
    (_STAT, _STAT, _SYNC, _SYNC): "A",
    (_STAT, _STAT, _SYNC, _FOLL): "B",
    (_SYNC, _STAT, _SYNC, _SYNC): "C",
    (_SYNC, _STAT, _SYNC, _FOLL): "D",
    (_STAT, _SYNC, _SYNC, _FOLL): "E",
    (_SYNC, _SYNC, _SYNC, _SYNC): "F",
})
#: The order of the timed limbs in :data:`MOVEMENT_BY_TIMING`'s keys.
TIMING_KEY_LIMBS: tuple[str, ...] = ("IL", "IA", "CA", "CL")
#: Per limb, the timings (paper's wording) some A-F row allows.
ALLOWED_TIMINGS: Mapping[str, frozenset[str]] = MappingProxyType({
    limb: frozenset(key[i] for key in MOVEMENT_BY_TIMING)
    for i, limb in enumerate(TIMING_KEY_LIMBS)})

#: Which analysis site plays which limb, by roll direction.
LIMB_SITES: Mapping[str, Mapping[str, str]] = MappingProxyType({
    "left": MappingProxyType({"TR": "torso", "IA": "left_wrist", "CA": "right_wrist",
                              "IL": "left_ankle", "CL": "right_ankle"}),
    "right": MappingProxyType({"TR": "torso", "IA": "right_wrist", "CA": "left_wrist",
                               "IL": "right_ankle", "CL": "left_ankle"}),
})



def timing_label(t_limb: float, t_torso: float, half_width: float) -> str:
    """Timing of a moving limb's peak velocity relative to the torso's.

    Returns ``"synchronous"`` if ``|t_limb - t_torso| <= half_width``, ``"leading"``
    if the limb peaks earlier, ``"following"`` if later (the paper's wording; the
    authors' code swaps leading and following).
    """
    if t_limb < t_torso - half_width:
        return "leading"
    if t_limb > t_torso + half_width:
        return "following"
    return "synchronous"


def support_pattern(
    ia_stationary: bool, il_stationary: bool, *, ia_forward: bool, il_forward: bool
) -> str:
    """Support pattern from the ipsilateral limbs (see module docstring)."""
    if ia_stationary and il_stationary:
        return "TS"
    if ia_stationary:
        return "IA" if il_forward else "IAb"
    if il_stationary:
        return "IL" if ia_forward else "ILb"
    return "NS"


def swap_leading_following(timing: Mapping[str, str]) -> dict[str, str]:
    """The same timings with "leading" and "following" exchanged (the other convention)."""
    return {limb: _SWAPPED.get(label, label) for limb, label in timing.items()}


def movement_pattern(timing: Mapping[str, str], *, f_rule: str = "strict") -> str:
    """Movement pattern A-F from the timing of IL, IA, CA, CL, else ``"other"``.

    A tuple with an ``"undetermined"`` limb is ``"undetermined"``. With
    ``f_rule="loose"`` every roll in which neither IA nor IL is stationary is F,
    whatever the timings (the authors' newest code).
    """
    if f_rule == "loose" and _STAT not in (timing["IA"], timing["IL"]):
        return "F"
    key = (timing["IL"], timing["IA"], timing["CA"], timing["CL"])
    if UNDETERMINED in key:
        return UNDETERMINED
    return MOVEMENT_BY_TIMING.get(key, OTHER_MOVEMENT)

