"""A job taken down with another job's crashed worker keeps its retries."""

import os

from rich.console import Console

from infantroll.experiments.jobs import JobResult, expand_jobs
from infantroll.experiments.progress import ProgressView
from infantroll.experiments.runner import schedule
from infantroll.experiments.spec import spec_from_dict

from .conftest import VALUES


class _Breaking:
    """Two slots; the first round both jobs are lost, age9 crashed and age3 taken down."""

    def __init__(self) -> None:
        self.flight: list[tuple[int, object, int]] = []
        self.rounds = 0

    def slots(self) -> int:
        return 2

    def submit(self, job, attempt):
        self.flight.append((len(self.flight) + 100 * self.rounds, job, attempt))
        return self.flight[-1][0]

    def wait(self, timeout):
        self.rounds += 1
        out = []
        for handle, job, attempt in self.flight:
            if self.rounds <= 3:  # three pool breaks in a row
                crashed = job.job_id == "age9_seed0"
                out.append((handle, JobResult(job.job_id, ok=False, attempt=attempt,
                                              error="worker lost", collateral=not crashed)))
            else:
                out.append((handle, JobResult(job.job_id, ok=True, attempt=attempt)))
        self.flight = []
        return out

    def running(self) -> int:
        return len(self.flight)

    def close(self) -> None:
        pass


def test_a_job_taken_down_with_a_crashed_worker_keeps_its_retries(tmp_path):
    jobs = expand_jobs(spec_from_dict(VALUES), tmp_path)
    console = Console(file=open(os.devnull, "w"), force_terminal=False)
    with ProgressView(len(jobs), 0, console=console, live=False) as view:
        outcome = schedule(jobs, _Breaking(), retries=2, view=view)
    # age9 crashed its worker three times: it spent every attempt and gave up.
    assert not outcome.results["age9_seed0"].ok and outcome.attempts["age9_seed0"] == 3
    # age3 was only taken down with it: it ran again and finished on its 1st counted one.
    assert outcome.results["age3_seed0"].ok and outcome.attempts["age3_seed0"] == 1
