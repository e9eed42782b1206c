"""From evaluation recordings to per-episode patterns, summaries and JSDs.

:func:`analyze_run` reads ``<run>/eval/<embodiment>/`` (written by
``infantroll evaluate``) and writes ``<run>/analysis/``:

``episodes.parquet``
    One row per episode and embodiment: the evaluation columns, then ``run``,
    ``embodiment``, ``body_age``, ``actuation_age``, ``n_samples`` (samples analysed),
    ``classified``, ``excluded``, ``included``, ``reason`` (why a row is not included),
    ``actions`` (``deterministic`` or ``sampled``: how the evaluation chose actions)
    and every field of :class:`~infantroll.analysis.classify.RollPatterns`
    (``direction``, ``support``, ``movement``, ``movement_paper_timing``,
    ``movement_code_timing``, ``r2``, ``t_torso``, ``v_<limb>``,
    ``timing_<limb>``, ``timing_source_<limb>``, ``timing_mf_<limb>`` (model-free
    timing), ``t_peak_<limb>``, ``t_vpeak_<limb>`` (velocity peak), ``speed_IA``,
    ``speed_IL``, ``r2_<limb>``, ``fit_determined_<limb>``, ``fit_reason_<limb>``).
``summary.json``
    Settings, the real-infant assignment used, and per embodiment the model summary,
    ``actions``, the number of classified rolls behind each distribution, both pattern
    distributions (plus the movement distribution under the other leading/following
    convention; ``undetermined`` is a category of its own), ``timing_tuples`` and
    ``timing_shares`` (``{limb: {timing: share}}``) under both conventions, the
    timing-source counts and fit/model-free agreement per limb (``timing_cross_check``)
    and the JSDs.
``jsd.csv``
    JSD of every embodiment (with its ``actions``) against every real-infant
    distribution, with its 95 %
    bootstrap interval (``jsd_low``, ``jsd_high``), ``few_rolls`` (fewer than 20 model
    rolls) and the log base in the ``base`` column.

Evaluation folders ``eval/<embodiment>_sampled/`` (``infantroll evaluate --stochastic``)
are analysed as one more embodiment.

Pre-processing per episode (authors' code unless noted)
------------------------------------------------------
1. Only successful episodes are analysed (paper and code).
2. Lateral displacement of each analysis site from its reset position, in mm, along
   the infant's left at reset (:func:`lateral_displacements`; the code uses world y,
   which is the same axis for their fixed start heading).
3. Crop to the samples before side-lying is first reached (rho < 0.5), from the
   first sample: no onset detection (code; ``crop="full"`` keeps the whole episode,
   ``crop_scale`` a multiple of the crop).
4. Skip episodes with 26 or fewer samples left (code: 260 ms at 100 Hz).
5. Classify with :func:`~infantroll.analysis.classify.classify_roll` at the native
   100 Hz (the code resamples to 60 Hz first, imitating K16's camera; we do not unless
   ``resample_hz`` asks for it).
"""

from __future__ import annotations

import io
import json
import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.analysis._checks import as_float_array, one_of
from infantroll.analysis.classify import ClassifyOptions, classify_roll
from infantroll.analysis.divergence import JSD_BASE
from infantroll.analysis.evaluations import find_evaluations, non_roll_reason
from infantroll.analysis.limbs import roll_direction as _roll_direction
from infantroll.analysis.patterns import (
    LIMBS,
    MOVEMENT_PATTERNS,
    SUPPORT_LIMBS,
    TIMED_LIMBS,
    TIMING_CONVENTIONS,
)
from infantroll.analysis.reference import (
    ASSIGNMENTS,
    DEFAULT_ASSIGNMENT,
    age_group,
    assignment_note,
    real_infant_durations,
)
from infantroll.analysis.summaries import (
    SUCCESS_LINE,
    jsd_table,
    model_summary,
    pattern_distribution,
    timing_cross_check,
    timing_shares,
    timing_tuples,
)
from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.rollouts.records import (
    ACTIONS_COLUMN,
    SITE_KEYS,
    EvaluationRecord,
    actions_of,
    load_evaluation,
    parse_embodiment,
)
from infantroll.runfolder import (
    ANALYSIS_DIR,
    CONFIG_FILE,
    EPISODES_FILE,
    JSD_FILE,
    SUMMARY_FILE,
    WEIGHT_FILE,
)

CROPS: tuple[str, ...] = ("side_lying", "full")
_UNIT_TOL = 1e-3


@dataclass(frozen=True)
class AnalysisOptions(ClassifyOptions):
    """Settings of :func:`analyze_run`; the defaults are the paper's.

    Attributes
    ----------
    window_s, threshold_mm_s, r2_min, cutoff_hz, timing_convention, fit_method, f_rule
        Those of :class:`~infantroll.analysis.classify.ClassifyOptions`, passed to
        :func:`~infantroll.analysis.classify.classify_roll`.
    resample_hz : float or None
        None analyses the native 100 Hz samples; a rate (the authors: 60, K16's
        camera) first resamples every cropped series linearly onto ``k / resample_hz``.
    crop : {"side_lying", "full"}
        Analyse up to side-lying (authors' default) or the whole episode.
    crop_scale : float
        With ``crop="side_lying"``: analyse this many times the samples before
        side-lying (rounded to the nearest sample, at most the whole episode), for the
        readings of the method (:mod:`infantroll.analysis.readings`); 1 is the crop.
    side_lying_rho : float
        Roll progress that counts as side-lying (0.5 = 90 degrees).
    min_samples : int
        Fewest samples an analysed episode needs (authors: more than 26).
    success_line : float
        Share of successful episodes that makes a model successful.
    jsd_base : float
        Log base of all JSDs.
    """

    resample_hz: float | None = None
    crop: str = "side_lying"
    crop_scale: float = 1.0
    side_lying_rho: float = 0.5
    min_samples: int = 27
    success_line: float = SUCCESS_LINE
    jsd_base: float = JSD_BASE

    def __post_init__(self) -> None:
        """Reject settings that cannot work."""
        super().__post_init__()
        one_of(self.crop, "crop", CROPS)
        if not float(self.crop_scale) >= 1.0:
            raise ValueError(f"crop_scale must be a number >= 1, got {self.crop_scale!r}")
        if self.resample_hz is not None and not float(self.resample_hz) > 0:
            raise ValueError(f"resample_hz must be None or a rate > 0 Hz, got "
                             f"{self.resample_hz!r}")
        if int(self.min_samples) != self.min_samples or self.min_samples < 1:
            raise ValueError(f"min_samples must be a positive integer, got {self.min_samples!r}")


def lateral_displacements(sites: np.ndarray, lateral_axis: np.ndarray) -> dict[str, np.ndarray]:
    """Lateral displacement of each analysis site from its first sample, in mm.

    Parameters
    ----------
    sites : numpy.ndarray
        World positions in m, shape (T, 5, 3), sites in
        :data:`infantroll.rollouts.records.SITE_KEYS` order. Must be finite.
    lateral_axis : numpy.ndarray
        Unit world vector pointing to the infant's left at reset, shape (3,).

    Returns
    -------
    dict of str to numpy.ndarray
        Per site key, shape (T,): ``1000 * (p(t) - p(0)) . lateral_axis``; positive
        towards the infant's left, 0 at the first sample.

    Raises
    ------
    ValueError
        On wrong shapes, NaN/inf, or an axis whose length is not 1 (within 1e-3).
    """
    pos = as_float_array(sites, "sites", ndim=3)
    if pos.shape[1:] != (len(SITE_KEYS), 3) or pos.shape[0] < 1:
        raise ValueError(f"sites must have shape (T, {len(SITE_KEYS)}, 3) with T >= 1, "
                         f"got {pos.shape}")
    axis = as_float_array(lateral_axis, "lateral_axis", ndim=1)
    if axis.shape != (3,):
        raise ValueError(f"lateral_axis must have shape (3,), got {axis.shape}")
    norm = float(np.linalg.norm(axis))
    if abs(norm - 1.0) > _UNIT_TOL:
        raise ValueError(f"lateral_axis must be a unit vector, got length {norm:.6g}")
    lateral = 1000.0 * ((pos - pos[0]) @ axis)
    return {key: lateral[:, i] for i, key in enumerate(SITE_KEYS)}


def crop_length(rho: np.ndarray, threshold: float = 0.5) -> int:
    """Number of leading samples before ``rho`` first reaches ``threshold``.

    Returns ``len(rho)`` if it never does. The crossing sample itself is left out,
    as in the authors' code.
    """
    r = np.asarray(rho, dtype=np.float64)
    if r.ndim != 1:
        raise ValueError(f"rho must be 1-D, got shape {r.shape}")
    hits = np.flatnonzero(r >= threshold)
    return int(hits[0]) if hits.size else int(r.size)


def analysed_samples(rho: np.ndarray, options: AnalysisOptions | None = None) -> int:
    """How many leading samples of an episode (its ``rho``) the analysis classifies.

    The samples before side-lying (:func:`crop_length`), times ``crop_scale`` and at
    most the episode's; all of them with ``crop="full"``.
    """
    opts = options or AnalysisOptions()
    if opts.crop != "side_lying":
        return int(rho.size)
    n = crop_length(rho, opts.side_lying_rho)
    if opts.crop_scale == 1.0:
        return n
    return min(int(rho.size), int(round(n * float(opts.crop_scale))))


def _blank_analysis() -> dict[str, Any]:
    nan = float("nan")
    row: dict[str, Any] = {"direction": None, "support": None, "movement": None, "r2": nan,
                           "t_torso": nan}
    row.update({f"movement_{k}_timing": None for k in TIMING_CONVENTIONS})
    row.update({f"v_{k}": nan for k in LIMBS})
    row.update({f"timing_{k}": None for k in TIMED_LIMBS})
    row.update({f"timing_source_{k}": None for k in TIMED_LIMBS})
    row.update({f"timing_mf_{k}": None for k in TIMED_LIMBS})
    row.update({f"t_peak_{k}": nan for k in LIMBS})
    row.update({f"t_vpeak_{k}": nan for k in LIMBS})
    row.update({f"speed_{k}": nan for k in SUPPORT_LIMBS})
    row.update({f"r2_{k}": nan for k in LIMBS})
    row.update({f"fit_determined_{k}": None for k in LIMBS})
    row.update({f"fit_reason_{k}": None for k in LIMBS})
    return row


def _unanalysed(reason: str | None) -> dict[str, Any]:
    """The analysis columns of an episode that is not a roll's (every one blank)."""
    row = _blank_analysis()
    row.update({"n_samples": 0, "classified": False, "excluded": False, "included": False,
                "reason": reason})
    return row


def analyze_episode(
    record: EvaluationRecord, index: int, *, options: AnalysisOptions | None = None
) -> dict[str, Any]:
    """Analysis columns for episode ``index`` of ``record``; never raises on bad data.

    Returns
    -------
    dict
        ``n_samples``, ``classified``, ``excluded``, ``included``, ``reason`` and the
        :meth:`RollPatterns.to_record` fields (NaN/None where not computed).
    """
    opts = options or AnalysisOptions()
    row = _unanalysed(None)
    if not bool(record.episodes["success"].iloc[index]):
        row["reason"] = "not successful"
        return row
    valid = record.episode_slice(index)
    rho = record.rho[index, valid]
    n = analysed_samples(rho, opts)
    row["n_samples"] = n
    too_short = f"too short: {n} samples to analyse, need {opts.min_samples}"
    if n == 0:
        row["reason"] = too_short
        return row
    try:
        lateral = lateral_displacements(record.sites[index, valid][:n],
                                        record.lateral_axis[index])
        row["direction"] = _roll_direction(lateral["torso"])
        if n < opts.min_samples:
            row["reason"] = too_short
            return row
        t, lateral = analysed_series(record, index, options=opts)
        result = classify_roll(t, lateral, opts)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as err:
        row["reason"] = f"classification failed: {err}"
        return row
    fields = result.to_record()
    reason = fields.pop("exclusion_reason")
    row.update(fields)
    row.update({"classified": True, "included": not result.excluded, "reason": reason})
    return row


def analysed_series(record: EvaluationRecord, index: int, *,
                    options: AnalysisOptions | None = None,
                    ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Times (s) and lateral displacements (mm) that :func:`analyze_episode` classifies.

    The crop of episode ``index`` (module docstring, steps 2-3), resampled when
    ``options.resample_hz`` asks for it; no checks of success or length.
    """
    opts = options or AnalysisOptions()
    valid = record.episode_slice(index)
    rho = record.rho[index, valid]
    n = analysed_samples(rho, opts)
    lateral = lateral_displacements(record.sites[index, valid][:n], record.lateral_axis[index])
    t = np.arange(n) * record.dt
    if opts.resample_hz is not None:
        t, lateral = resample(t, lateral, opts.resample_hz)
    return t, lateral


def options_from_summary(summary: Mapping[str, Any]) -> AnalysisOptions:
    """The :class:`AnalysisOptions` an analysis ``summary.json`` was written with."""
    from dataclasses import fields

    settings = summary.get("settings", {})
    return AnalysisOptions(**{f.name: settings[f.name] for f in fields(AnalysisOptions)
                              if f.name in settings})


def resample(t: np.ndarray, series: Mapping[str, np.ndarray],
             rate_hz: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Series resampled linearly onto ``t[0] + k / rate_hz`` within ``t``'s span.

    The authors resample the 100 Hz recordings to 60 Hz (K16's camera rate) before
    filtering and fitting; this is that step, for the sensitivity analysis.
    """
    grid = t[0] + np.arange(int(np.floor((t[-1] - t[0]) * rate_hz + 1e-9)) + 1) / rate_hz
    return grid, {k: np.interp(grid, t, v) for k, v in series.items()}


def episode_table(
    record: EvaluationRecord,
    *,
    embodiment: str | None = None,
    run: str | None = None,
    options: AnalysisOptions | None = None,
    unanalysed: str | None = None,
) -> pd.DataFrame:
    """One row per episode: evaluation columns plus :func:`analyze_episode` columns.

    Parameters
    ----------
    record : EvaluationRecord
        A loaded evaluation.
    embodiment, run : str or None
        Labels written into the ``embodiment`` and ``run`` columns; ``body_age`` and
        ``actuation_age`` are parsed from ``embodiment`` (NaN if it does not parse).
    options : AnalysisOptions or None
        Analysis settings; None uses the defaults.
    unanalysed : str or None
        Not None: analyse no episode, leave every analysis column blank and give this as
        each episode's ``reason`` (the episodes of a milestone task, which are no rolls).

    Returns
    -------
    pandas.DataFrame
        The tidy episode table described in the module docstring.
    """
    body, act = _ages(embodiment)
    rows = [analyze_episode(record, i, options=options) if unanalysed is None
            else _unanalysed(unanalysed) for i in range(record.n_episodes)]
    analysis = pd.DataFrame(rows, index=record.episodes.index)
    table = record.episodes.reset_index(drop=True).copy()
    table.insert(0, "run", run)
    table.insert(1, "embodiment", embodiment)
    table.insert(2, "body_age", body)
    table.insert(3, "actuation_age", act)
    # The evaluation's own record of its actions; a record built in memory may lack it.
    actions = (table.pop(ACTIONS_COLUMN) if ACTIONS_COLUMN in table
               else actions_of(embodiment or ""))
    table.insert(4, "actions", actions)
    table["success"] = table["success"].astype(bool)
    return pd.concat([table, analysis.reset_index(drop=True)], axis=1)


def _ages(embodiment: str | None) -> tuple[float, float]:
    if embodiment is None:
        return float("nan"), float("nan")
    try:
        return parse_embodiment(embodiment)
    except ValueError:
        return float("nan"), float("nan")


def _weight_bearing(records: Mapping[str, Any]) -> pd.DataFrame | None:
    """Which segments carry the weight, per embodiment and episode (touch runs only)."""
    from infantroll.analysis.contact import weight_bearing_table
    from infantroll.constants import TOUCH_SEGMENT_NAMES

    frames = []
    for name, record in records.items():
        if record.touch is None:
            continue
        frame = weight_bearing_table(record.touch, record.dt, TOUCH_SEGMENT_NAMES)
        frame.insert(0, "embodiment", name)
        frames.append(frame)
    return pd.concat(frames, ignore_index=True) if frames else None


def task_episodes(run_dir: Path) -> pd.DataFrame:
    """Every evaluated episode of a milestone-task run, its roll analyses left blank.

    The table :func:`analyze_run` writes for a roll (same columns), so that a task's
    success over its evaluation episodes reaches the compact results and their tables;
    the roll's measures (patterns, durations) stay blank, with the reason why.
    """
    from infantroll.train.config import load_config

    run_dir = Path(run_dir)
    task = load_config(run_dir / CONFIG_FILE).env.task
    tables = [episode_table(load_evaluation(path), embodiment=name, run=run_dir.name,
                            unanalysed=f"not a roll: env.task={task!r}")
              for name, path in find_evaluations(run_dir).items()]
    return pd.concat(tables, ignore_index=True)


def analyze_run(
    run_dir: Path,
    embodiment: str | None = None,
    *,
    real_infant_assignment: str = DEFAULT_ASSIGNMENT,
    options: AnalysisOptions | None = None,
) -> Path:
    """Analyse the evaluation episodes of one run and write ``<run_dir>/analysis/``.

    Parameters
    ----------
    run_dir : pathlib.Path
        Run folder; evaluations are read from ``run_dir/eval/<embodiment>/``.
    embodiment : str or None, default None
        Analyse only this embodiment (see :func:`find_evaluations`); None analyses every
        evaluated embodiment, each summarised separately.
    real_infant_assignment : {"corrected", "paper"}, default "corrected"
        K16 movement-row assignment for the JSDs (:mod:`infantroll.analysis.reference`);
        recorded in ``summary.json``.
    options : AnalysisOptions or None
        Analysis settings; None uses the paper's.

    Returns
    -------
    pathlib.Path
        The analysis folder, ``run_dir/analysis``.

    Raises
    ------
    FileNotFoundError
        If evaluation files are missing; the message names ``infantroll evaluate``.
    ValueError
        On an unknown assignment or a malformed embodiment name, or for a run of a task
        other than the roll (:func:`non_roll_reason`).

    Notes
    -----
    Writes ``episodes.parquet``, ``summary.json`` and ``jsd.csv`` atomically (module
    docstring), and ``weight_bearing.parquet`` (:mod:`infantroll.analysis.contact`) for
    evaluations recorded with touch sensors. Episodes that cannot be classified are kept
    with ``included = False`` and a ``reason``; they never stop the run. Re-running
    replaces the files; an analysis of one embodiment replaces that of all, so pass
    ``embodiment=None`` to keep every embodiment in one place.
    """
    one_of(real_infant_assignment, "real_infant_assignment", ASSIGNMENTS)
    opts = options or AnalysisOptions()
    run_dir = Path(run_dir)
    reason = non_roll_reason(run_dir)
    if reason:
        raise ValueError(reason)
    folders = find_evaluations(run_dir, embodiment)
    records = {name: load_evaluation(path) for name, path in folders.items()}
    tables = [episode_table(record, embodiment=name, run=run_dir.name, options=opts)
              for name, record in records.items()]
    episodes = pd.concat(tables, ignore_index=True)
    weight = _weight_bearing(records)
    jsd = jsd_table(episodes, by=("embodiment",), assignment=real_infant_assignment,
                    base=opts.jsd_base)
    jsd.insert(1, "age_matched", [_age_matched(e, g) for e, g in
                                  zip(jsd["embodiment"], jsd["infant_group"], strict=True)])
    jsd.insert(2, "actions", [actions_of(e) for e in jsd["embodiment"]])
    out = run_dir / ANALYSIS_DIR
    buf = io.BytesIO()
    episodes.to_parquet(buf, index=False)
    atomic_write_bytes(out / EPISODES_FILE, buf.getvalue())
    atomic_write_text(out / JSD_FILE, jsd.to_csv(index=False))
    if weight is not None:
        buf = io.BytesIO()
        weight.to_parquet(buf, index=False)
        atomic_write_bytes(out / WEIGHT_FILE, buf.getvalue())
    summary = _summary(run_dir.name, episodes, jsd, real_infant_assignment, opts)
    atomic_write_text(out / SUMMARY_FILE, json.dumps(_jsonable(summary), indent=2) + "\n")
    return out


def _age_matched(embodiment: str, infant_group: str) -> bool:
    """True if both ages of the embodiment fall in the real-infant group's age range."""
    body, act = _ages(embodiment)
    return age_group(body) == infant_group and age_group(act) == infant_group


def _distribution_dict(frame: pd.DataFrame) -> dict[str, dict[str, float]]:
    return {r.pattern: {"count": int(r.count), "share": r.share} for r in frame.itertuples()}


def _summary(
    run: str, episodes: pd.DataFrame, jsd: pd.DataFrame, assignment: str, opts: AnalysisOptions
) -> dict[str, Any]:
    models = model_summary(episodes, by=("embodiment",), success_line=opts.success_line)
    per_embodiment = {}
    for row in models.to_dict(orient="records"):
        name = row.pop("embodiment")
        sub = episodes[episodes["embodiment"] == name]
        support = pattern_distribution(sub, "support")
        movement = pattern_distribution(sub, "movement")
        alternative = next(c for c in TIMING_CONVENTIONS if c != opts.timing_convention)
        other = pattern_distribution(
            sub.assign(movement=sub[f"movement_{alternative}_timing"]), "movement")
        cross = timing_cross_check(sub, window_s=opts.window_s)
        per_embodiment[name] = {
            "model": row,
            "actions": actions_of(name),
            # Every distribution below is over this many classified (included) rolls.
            "n_classified_rolls": {
                "support": int(support["count"].sum()),
                "movement": int(movement["count"].sum()),
                "movement_a_to_f": int(movement.loc[movement["pattern"].isin(
                    MOVEMENT_PATTERNS), "count"].sum()),
            },
            "support_distribution": _distribution_dict(support),
            "movement_distribution": _distribution_dict(movement),
            f"movement_distribution_{alternative}_timing": _distribution_dict(other),
            "timing_tuples": timing_tuples(sub),
            f"timing_tuples_{alternative}_timing": timing_tuples(sub, swap=True),
            "timing_shares": timing_shares(sub),
            f"timing_shares_{alternative}_timing": timing_shares(sub, swap=True),
            "timing_cross_check": [_counts_as_ints(r) for r in cross.to_dict(orient="records")],
            "not_included": sub.loc[~sub["included"], "reason"].fillna("").map(_reason_kind)
            .value_counts().to_dict(),
            "jsd": jsd[jsd["embodiment"] == name].drop(columns="embodiment")
            .to_dict(orient="records"),
        }
    return {
        "run": run,
        "embodiments": sorted(per_embodiment),
        "settings": {
            **asdict(opts),
            "window": "half-width: T_TR +- window_s",
            "stationary_test": "mean lateral speed |v| over the window < threshold_mm_s",
            "timing_conventions": {
                "paper": "peak before the window = leading, after = following",
                "code": "the reverse (the authors' code); its movement distribution is "
                        "listed per embodiment for comparison",
            },
            "r2_scored_against": "unfiltered displacement",
            "movement_jsd_categories": "A-F renormalised, 'other' and 'undetermined' "
                                       "dropped",
            "timing_sources": {
                "fit": "midpoint of a determined sigmoid fit",
                "velocity_peak": "fit not determined: time of the largest lateral "
                                 "velocity towards the rolling side inside the crop",
                "stationary": "limb stationary or not moving: no peak needed",
                "undetermined": "neither; the roll's movement label is 'undetermined'",
            },
            "jsd_interval": "95 % percentile bootstrap, model rolls and real-infant "
                            "rolls (implied by N) resampled; few_rolls: under 20 rolls",
        },
        "jsd_base": opts.jsd_base,
        "real_infant_assignment": assignment_note(assignment),
        "real_infant_durations": real_infant_durations().to_dict(orient="records"),
        "files": {"episodes": EPISODES_FILE, "jsd": JSD_FILE},
        "per_embodiment": per_embodiment,
    }


def _counts_as_ints(row: dict[str, Any]) -> dict[str, Any]:
    """Counts (``n_*``) as ints; fields that do not apply to the row (NaN counts) left out."""
    out = {}
    for key, value in row.items():
        if key.startswith("n_"):
            if pd.isna(value):
                continue
            value = int(value)
        out[key] = value
    return out


def _reason_kind(reason: str) -> str:
    """First reason without its episode-specific details (reasons read "kind: details")."""
    return reason.split(";")[0].split(":")[0] if reason else "unknown"


def _jsonable(value: Any) -> Any:
    """Plain JSON types; NaN and inf become null."""
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
