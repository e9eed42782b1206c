"""Training progress: the ``progress.csv`` table and a live progress bar."""

from __future__ import annotations

import io
import math
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import pandas as pd

from infantroll.atomic import atomic_write_bytes

#: The progress bar redraws when the timestep count is a multiple of this.
REFRESH_EVERY = 512
#: Training success (``recent_success``) at which a run counts as having learned to roll.
LEARNED_THRESHOLD = 0.7


def first_reaching(progress: pd.DataFrame, threshold: float = LEARNED_THRESHOLD) -> int | None:
    """First logged timestep whose recent training success is >= ``threshold``.

    Parameters
    ----------
    progress : pandas.DataFrame
        ``progress.csv`` rows (columns ``timesteps`` and ``recent_success``), in order.
    threshold : float
        Share of the last 100 training episodes that rolled.

    Returns
    -------
    int or None
        None if the run never got there, or if it finished no training episode (a
        budget shorter than one episode): its ``progress.csv`` has no success column.
    """
    if "recent_success" not in progress:
        return None
    hit = progress.loc[progress["recent_success"] >= threshold, "timesteps"]
    return int(hit.iloc[0]) if len(hit) else None


def training_wall_s(progress: pd.DataFrame) -> float | None:
    """Wall seconds of training over every session that ``progress`` logs.

    ``wall_s`` counts from the start of each session (a resume starts it again), so
    the training's wall time is the sum of each session's last value. A session that
    was killed counts up to the rollout its resume restarted from: the work after the
    last checkpoint was lost, and its rows were dropped.

    Parameters
    ----------
    progress : pandas.DataFrame
        ``progress.csv`` rows in order (column ``wall_s``).

    Returns
    -------
    float or None
        None if ``progress`` has no ``wall_s`` values.
    """
    if "wall_s" not in progress or progress["wall_s"].isna().all():
        return None
    wall = progress["wall_s"].dropna().to_numpy(dtype=float)
    ends = wall[:-1][wall[1:] < wall[:-1]]  # the last row before each restart
    return float(ends.sum() + wall[-1])


class ProgressLog:
    """Rows of ``progress.csv``, rewritten atomically on each save."""

    def __init__(self, path: Path, rows: list[dict[str, Any]] | None = None) -> None:
        self.path = path
        self.rows = rows or []

    @classmethod
    def load(cls, path: Path, up_to: int) -> ProgressLog:
        """Existing rows up to ``up_to`` timesteps (later rows belong to lost work)."""
        if not path.is_file() or up_to <= 0:
            return cls(path)
        table = pd.read_csv(path)
        return cls(path, table[table["timesteps"] <= up_to].to_dict("records"))

    def append(self, row: dict[str, Any]) -> None:
        """Add one rollout's row."""
        self.rows.append(row)

    def save(self) -> None:
        """Write all rows (atomic replace)."""
        buffer = io.StringIO()
        pd.DataFrame(self.rows).to_csv(buffer, index=False)
        atomic_write_bytes(self.path, buffer.getvalue().encode())


class TrainingProgressBar:
    """A rich progress bar showing timesteps/s and the recent success rate."""

    def __init__(self, total: int, start: int, *, enabled: bool = True) -> None:
        self._total = total
        self._start = start
        self._t0 = time.perf_counter()
        self._steps = start
        self._enabled = enabled
        self._progress: Any = None
        self._task: Any = None

    def __enter__(self) -> TrainingProgressBar:
        if self._enabled:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self._progress = Progress(
                TextColumn("[bold]training"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[fps]:>6.0f} steps/s"),
                TextColumn("success {task.fields[success]}"), TimeRemainingColumn(),
                transient=False)
            self._progress.__enter__()
            self._task = self._progress.add_task("train", total=self._total,
                                                 completed=self._start, fps=0.0, success="-")
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._progress is not None:
            self._progress.__exit__(kind, exc, tb)

    def elapsed(self) -> float:
        """Wall seconds since this (re)start."""
        return time.perf_counter() - self._t0

    def fps(self) -> float:
        """Timesteps per wall second since this (re)start."""
        elapsed = self.elapsed()
        return (self._steps - self._start) / elapsed if elapsed > 0 else 0.0

    def update(self, steps: int, success_rate: float) -> None:
        """Advance to ``steps``; refreshes the display every :data:`REFRESH_EVERY` steps."""
        self._steps = steps
        if self._progress is None or steps % REFRESH_EVERY:
            return
        success = "-" if math.isnan(success_rate) else f"{success_rate:.0%}"
        self._progress.update(self._task, completed=steps, fps=self.fps(), success=success)
