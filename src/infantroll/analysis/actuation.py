"""Actuation profiles per body part (the paper's EMG-like analysis of control commands)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from infantroll.analysis._checks import as_float_array, one_of
from infantroll.analysis.filtering import lowpass
from infantroll.analysis.patterns import MOVEMENT_PATTERNS
from infantroll.constants import ACTUATION_CHAINS, ACTUATOR_NAMES, ACTUATOR_PREFIX, SIDES

if TYPE_CHECKING:
    from infantroll.rollouts.records import EvaluationRecord

#: Body parts of :func:`actuation_profiles`, in figure order.
BODY_PARTS: tuple[str, ...] = ("torso", "left_arm", "right_arm", "left_leg", "right_leg")
#: Columns of :func:`pattern_trace_rows` (one row per sample of one part's profile).
TRACE_COLUMNS: tuple[str, ...] = ("episode", "movement", "support", "direction", "part",
                                  "t_s", "actuation", "t_side_lying")


def chain_actuators(part: str) -> tuple[str, ...]:
    """Full actuator names (``act:...``) that form the chain of a body part.

    Parameters
    ----------
    part : str
        One of :data:`BODY_PARTS`.

    Returns
    -------
    tuple of str
        Actuator names from :data:`infantroll.constants.ACTUATION_CHAINS`.

    Notes
    -----
    The authors' grouping: torso = ``chest_twist``, ``chest_lean``; each arm =
    ``shoulder_horizontal``, ``shoulder_abduction``, ``shoulder_internal``, ``elbow``;
    each leg = ``hip_flex``, ``hip_abduction``, ``hip_rotation``, ``knee``. Head, eyes,
    wrists, fingers, feet, toes and the lumbar ``hip_*`` motors (recorded by the
    authors but not plotted) are not part of any chain.
    """
    one_of(part, "part", BODY_PARTS)
    if part == "torso":
        names = ACTUATION_CHAINS["torso"]
    else:
        side, limb = part.split("_")
        names = tuple(n.format(side=side) for n in ACTUATION_CHAINS[limb])
    return tuple(ACTUATOR_PREFIX + n for n in names)


def _chain_columns() -> dict[str, np.ndarray]:
    index = {name: i for i, name in enumerate(ACTUATOR_NAMES)}
    return {part: np.array([index[n] for n in chain_actuators(part)]) for part in BODY_PARTS}


def actuation_profiles(
    ctrl: np.ndarray, *, fs: float = 100.0, cutoff_hz: float = 6.0
) -> dict[str, np.ndarray]:
    """Mean absolute control per body part, low-pass filtered.

    Parameters
    ----------
    ctrl : numpy.ndarray
        Control commands, shape (n, 46), columns in
        :data:`infantroll.constants.ACTUATOR_NAMES` order (normalised commands in
        [-1, 1] as applied by the actuation model). Must be finite.
    fs : float, default 100.0
        Sampling rate in Hz.
    cutoff_hz : float, default 6.0
        Cut-off of the zero-phase 2nd-order Butterworth low-pass.

    Returns
    -------
    dict of str to numpy.ndarray
        Keys :data:`BODY_PARTS`, each shape (n,).

    Raises
    ------
    ValueError
        If ``ctrl`` is not 2-D with 46 columns, holds NaN/inf, is too short for the
        filter, or ``fs``/``cutoff_hz`` are invalid.

    Notes
    -----
    For each part (actuators listed in :func:`chain_actuators`) the profile at each
    sample is ``mean_i |c_i(t)|`` over the part's actuators, then filtered with
    :func:`~infantroll.analysis.filtering.lowpass` (``butter(..., output="sos")`` and
    ``sosfiltfilt``). Absolute values first, as in the authors' later code (an earlier
    version averaged signed commands, so opposing actuators cancelled out); the paper
    says "filtered ... and averaged", and since the filter is linear the order of
    averaging and filtering does not matter once the absolute values are taken. Unlike
    the authors, we filter at the native rate instead of resampling to 60 Hz first. The
    reset sample holds the zero command of the recording, which the filter smooths into
    the first few samples.
    """
    arr = as_float_array(ctrl, "ctrl", ndim=2)
    if arr.shape[1] != len(ACTUATOR_NAMES):
        raise ValueError(
            f"ctrl must have {len(ACTUATOR_NAMES)} columns (one per actuator), "
            f"got shape {arr.shape}"
        )
    magnitude = np.abs(arr)
    return {
        part: lowpass(magnitude[:, cols].mean(axis=1), fs=fs, cutoff_hz=cutoff_hz)
        for part, cols in _chain_columns().items()
    }


def ipsi_contra_profiles(
    profiles: Mapping[str, np.ndarray], direction: str
) -> dict[str, np.ndarray]:
    """Relabel body-part profiles as TR/IA/CA/IL/CL for a roll onto ``direction``.

    Parameters
    ----------
    profiles : mapping of str to numpy.ndarray
        Output of :func:`actuation_profiles`.
    direction : {"left", "right"}
        Side rolled onto (the ipsilateral side).

    Returns
    -------
    dict of str to numpy.ndarray
        Keys ``TR``, ``IA``, ``CA``, ``IL``, ``CL``.
    """
    one_of(direction, "direction", SIDES)
    other = "right" if direction == "left" else "left"
    return {
        "TR": profiles["torso"],
        "IA": profiles[f"{direction}_arm"],
        "CA": profiles[f"{other}_arm"],
        "IL": profiles[f"{direction}_leg"],
        "CL": profiles[f"{other}_leg"],
    }


def pattern_trace_rows(record: EvaluationRecord, episodes: pd.DataFrame) -> list[dict[str, Any]]:
    """Fig. 6b traces: per movement pattern, the profiles of its first episode.

    Parameters
    ----------
    record : EvaluationRecord
        The evaluation the episodes come from (its ``ctrl`` holds the commands).
    episodes : pandas.DataFrame
        Analysed episodes of that evaluation (``episode``, ``movement``, ``support``,
        ``direction``, ``t_side_lying``), already filtered to those to show.

    Returns
    -------
    list of dict
        Rows with :data:`TRACE_COLUMNS`, patterns in :data:`MOVEMENT_PATTERNS` order,
        parts TR/IA/CA/IL/CL; a pattern without an episode, or whose episode is too
        short to filter, has none.
    """
    rows: list[dict[str, Any]] = []
    for pattern in MOVEMENT_PATTERNS:
        hits = episodes[episodes["movement"] == pattern].sort_values("episode")
        if not hits.empty:
            rows += episode_trace_rows(record, hits.iloc[0])
    return rows


def episode_trace_rows(record: EvaluationRecord, row: pd.Series) -> list[dict[str, Any]]:
    """Ipsi/contra actuation profiles of the episode ``row`` describes, one row a sample."""
    i = int(row["episode"])
    ctrl = record.ctrl[i, record.episode_slice(i)]
    try:
        parts = ipsi_contra_profiles(actuation_profiles(ctrl, fs=1.0 / record.dt),
                                     row["direction"])
    except ValueError:  # too short for the zero-phase filter
        return []
    out = []
    for part, values in parts.items():
        for k, value in enumerate(values):
            out.append({"episode": i, "movement": row["movement"],
                        "support": row["support"], "direction": row["direction"],
                        "part": part, "t_s": k * record.dt, "actuation": float(value),
                        "t_side_lying": float(row["t_side_lying"])})
    return out
