"""On-disk format of evaluation recordings: one folder per (run, embodiment).

An evaluation folder ``<run>/eval/<embodiment>/`` holds

``episodes.parquet``
    One row per episode: ``episode`` (index), ``seed`` (reset seed), ``success``
    (bool, rho reached 0.95), ``length`` (control steps taken), ``t_side_lying`` and
    ``t_success`` (s from the first observation to the first sample with rho >= 0.5 /
    >= 0.95, NaN if never), ``rho_max`` and ``return`` (undiscounted reward sum), and
    ``actions`` (``"deterministic"`` or ``"sampled"``: how the policy chose actions).
    Files written before the ``actions`` column existed load with it filled in from the
    folder name, as they were written: ``<embodiment>_sampled/`` for sampled actions,
    deterministic otherwise.
``trajectories.npz``
    Time series sampled at 100 Hz, one sample at reset plus one after every control
    step, NaN-padded after each episode's end (sample count ``length + 1``):
    ``rho`` (E, T), ``ctrl`` (E, T, 46: the clipped commands applied *before* each
    sample, zeros at reset), ``sites`` (E, T, 5, 3: world positions in m of the analysis
    sites in :data:`SITE_KEYS` order), ``lateral_axis`` (E, 3: world direction of the
    infant's left at reset), ``length`` (E,), and the scalar ``dt`` (s); with
    ``touch = "segments"`` also ``touch`` (E, T, 21: floor-contact normal force in N
    per segment of :data:`infantroll.constants.TOUCH_SEGMENT_NAMES`, as sensed).
``summary.json``
    Aggregates over the episodes (written by :mod:`infantroll.rollouts.evaluate`).
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.atomic import atomic_write_bytes, atomic_write_text
from infantroll.constants import ANALYSIS_SITE_KEYS
from infantroll.runfolder import EPISODES_FILE, SUMMARY_FILE, TRAJECTORIES_FILE

SITE_KEYS = ANALYSIS_SITE_KEYS
EPISODE_COLUMNS = (
    "episode",
    "seed",
    "success",
    "length",
    "t_side_lying",
    "t_success",
    "rho_max",
    "return",
)
#: Column of ``episodes.parquet`` naming the action mode (see the module docstring).
ACTIONS_COLUMN = "actions"


@dataclass(frozen=True)
class EvaluationRecord:
    """Everything one evaluation wrote: per-episode table plus padded time series."""

    episodes: pd.DataFrame
    rho: np.ndarray
    ctrl: np.ndarray
    sites: np.ndarray
    lateral_axis: np.ndarray
    length: np.ndarray
    dt: float
    touch: np.ndarray | None = None

    @property
    def n_episodes(self) -> int:
        """Number of recorded episodes."""
        return int(self.length.shape[0])

    def episode_slice(self, index: int) -> slice:
        """Valid samples of episode ``index`` (reset sample included)."""
        return slice(0, int(self.length[index]) + 1)


def save_evaluation(directory: Path, record: EvaluationRecord, summary: dict[str, Any]) -> None:
    """Write ``record`` and ``summary`` into ``directory`` atomically, file by file."""
    directory.mkdir(parents=True, exist_ok=True)
    missing = set(EPISODE_COLUMNS) - set(record.episodes.columns)
    if missing:
        raise ValueError(f"episodes table lacks columns {sorted(missing)}")
    import io

    buf = io.BytesIO()
    extra = {} if record.touch is None else {"touch": record.touch}
    np.savez_compressed(
        buf,
        rho=record.rho,
        ctrl=record.ctrl,
        sites=record.sites,
        lateral_axis=record.lateral_axis,
        length=record.length,
        dt=np.float64(record.dt),
        # numpy's stub types **kwds as if a key could be its own allow_pickle flag
        **extra,  # type: ignore[arg-type]
    )
    atomic_write_bytes(directory / TRAJECTORIES_FILE, buf.getvalue())
    table = io.BytesIO()
    record.episodes.to_parquet(table, index=False)
    atomic_write_bytes(directory / EPISODES_FILE, table.getvalue())
    atomic_write_text(directory / SUMMARY_FILE, json.dumps(summary, indent=2, sort_keys=True))


def load_evaluation(directory: Path) -> EvaluationRecord:
    """Read an evaluation folder written by :func:`save_evaluation`.

    Raises
    ------
    FileNotFoundError
        If the folder or one of its files is missing; the message names the
        command that creates it.
    """
    for name in (EPISODES_FILE, TRAJECTORIES_FILE):
        if not (directory / name).is_file():
            raise FileNotFoundError(
                f"{directory / name} not found: run `infantroll evaluate RUN_DIR` first"
            )
    path = directory / TRAJECTORIES_FILE
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
        # np.load reads a damaged archive as "pickled data"; say what is actually wrong.
        raise ValueError(f"{path} is damaged or not an evaluation file ({type(err).__name__}); "
                         "re-run `infantroll evaluate RUN_DIR` to rewrite it") from None
    missing = sorted({"rho", "ctrl", "sites", "lateral_axis", "length", "dt"} - set(arrays))
    if missing:
        raise ValueError(f"{path} lacks {missing}; re-run `infantroll evaluate RUN_DIR`")
    try:
        episodes = pd.read_parquet(directory / EPISODES_FILE)
    except (OSError, ValueError) as err:
        raise ValueError(f"{directory / EPISODES_FILE} is damaged ({type(err).__name__}); "
                         "re-run `infantroll evaluate RUN_DIR` to rewrite it") from None
    if ACTIONS_COLUMN not in episodes:  # written before the column existed
        episodes[ACTIONS_COLUMN] = actions_of(directory.name)
    return EvaluationRecord(
        episodes=episodes,
        rho=arrays["rho"],
        ctrl=arrays["ctrl"],
        sites=arrays["sites"],
        lateral_axis=arrays["lateral_axis"],
        length=arrays["length"].astype(np.int64),
        dt=float(arrays["dt"]),
        touch=arrays.get("touch"),
    )


def load_summary(directory: Path) -> dict[str, Any]:
    """Read ``summary.json`` of an evaluation folder."""
    path = directory / SUMMARY_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path} not found: run `infantroll evaluate RUN_DIR` first")
    return json.loads(path.read_text())


#: Suffix of the evaluation folder of sampled-action episodes (``body9_act9_sampled``).
SAMPLED_SUFFIX = "_sampled"


def embodiment_name(body_age: float, actuation_age: float,
                    actions: str = "deterministic") -> str:
    """Folder name of an embodiment, e.g. ``body9_act9`` or ``body6_act1.5``.

    Sampled-action evaluations get their own folder, ``body9_act9_sampled``.
    """
    base = f"body{body_age:g}_act{actuation_age:g}"
    return base + SAMPLED_SUFFIX if actions == "sampled" else base


def actions_of(name: str) -> str:
    """``"sampled"`` for a sampled-action evaluation folder name, else ``"deterministic"``."""
    return "sampled" if name.endswith(SAMPLED_SUFFIX) else "deterministic"


def parse_embodiment(name: str) -> tuple[float, float]:
    """Inverse of :func:`embodiment_name` (the ``_sampled`` suffix is ignored)."""
    try:
        body, act = name.removesuffix(SAMPLED_SUFFIX).split("_")
        return float(body.removeprefix("body")), float(act.removeprefix("act"))
    except ValueError:
        raise ValueError(
            f"embodiment {name!r} is not of the form 'body<B>_act<A>' (e.g. 'body9_act9')"
        ) from None
