"""Live view of an experiment: jobs done / running / failed and an ETA.

On a terminal it is a rich progress bar that redraws in place; elsewhere (CI logs,
``nohup``) it prints one line per finished, retried or failed job and nothing else.
"""

from __future__ import annotations

import time
from types import TracebackType
from typing import Any

from rich.console import Console

from infantroll.experiments.jobs import Job, JobResult


def format_seconds(seconds: float | None) -> str:
    """``1h02m``, ``3m05s`` or ``42s``; ``-`` for unknown."""
    if seconds is None or seconds != seconds:
        return "-"
    s = int(round(seconds))
    if s >= 3600:
        return f"{s // 3600}h{s % 3600 // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


def stage_summary(stages: tuple[str, ...]) -> str:
    """``train:trained, 16 evaluations, analysis`` from a result's stage list."""
    evaluations = sum(s.startswith("eval:") for s in stages)
    parts = [s for s in stages if not s.startswith("eval:")]
    if evaluations:
        parts.insert(1 if parts else 0, f"{evaluations} evaluation{'s' * (evaluations > 1)}")
    return ", ".join(parts) or "nothing to do"


class ProgressView:
    """Counts jobs and estimates the time left from this session's finished jobs.

    Parameters
    ----------
    total : int
        Jobs of the experiment.
    already_done : int
        Jobs finished before this session (skipped).
    console : rich.console.Console or None
        Where to draw; None uses stdout.
    live : bool or None
        Force the live bar on or off; None decides by whether the console is a terminal.
    """

    def __init__(self, total: int, already_done: int = 0, *, console: Console | None = None,
                 live: bool | None = None) -> None:
        self.console = console or Console()
        self.total = total
        self.done = already_done
        self.failed = 0
        self.retried = 0
        self.running = 0
        self._durations: list[float] = []
        self._live = self.console.is_terminal if live is None else live
        self._progress: Any = None
        self._task: Any = None
        self._t0 = time.perf_counter()

    # -- context -----------------------------------------------------------------------
    def __enter__(self) -> ProgressView:
        if self._live:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

            self._progress = Progress(
                TextColumn("[bold]jobs"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[status]}"), console=self.console, transient=False)
            self._progress.__enter__()
            self._task = self._progress.add_task("jobs", total=self.total,
                                                 completed=self.done, status=self.status())
        return self

    def __exit__(self, kind: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self._progress is not None:
            self.refresh()
            self._progress.__exit__(kind, exc, tb)

    # -- numbers -----------------------------------------------------------------------
    def eta(self, slots: int) -> float | None:
        """Seconds left: mean job time of this session x jobs left / parallel slots."""
        if not self._durations:
            return None
        left = self.total - self.done - self.failed
        mean = sum(self._durations) / len(self._durations)
        return mean * left / max(1, slots)

    def status(self, slots: int = 1) -> str:
        """One-line summary."""
        return (f"done {self.done} · running {self.running} · failed {self.failed} · "
                f"retried {self.retried} · elapsed "
                f"{format_seconds(time.perf_counter() - self._t0)} · ETA "
                f"{format_seconds(self.eta(slots))}")

    # -- events ------------------------------------------------------------------------
    def refresh(self, running: int | None = None, slots: int = 1) -> None:
        """Redraw (live mode only)."""
        if running is not None:
            self.running = running
        if self._progress is not None:
            self._progress.update(self._task, completed=self.done + self.failed,
                                  status=self.status(slots))

    def _line(self, text: str) -> None:
        # markup=False: errors such as "[Errno 17] ..." must print as they are.
        console = self._progress.console if self._progress is not None else self.console
        console.print(text, markup=False, highlight=False, soft_wrap=True)

    def finished(self, job: Job, result: JobResult) -> None:
        """A job succeeded."""
        self.done += 1
        self._durations.append(result.total_s)
        self._line(f"[{self.done + self.failed}/{self.total}] done {job.job_id} "
                   f"({stage_summary(result.stages)}; {format_seconds(result.total_s)})")

    def retrying(self, job: Job, result: JobResult, attempt: int) -> None:
        """A job failed and will run again."""
        self.retried += 1
        self._line(f"retry {job.job_id} (attempt {attempt + 1}) after: {result.error}")

    def gave_up(self, job: Job, result: JobResult) -> None:
        """A job failed for the last time."""
        self.failed += 1
        self._line(f"[{self.done + self.failed}/{self.total}] FAILED {job.job_id}: "
                   f"{result.error}")
