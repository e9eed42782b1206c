import io

from rich.console import Console

from infantroll.experiments.jobs import JobResult, expand_jobs
from infantroll.experiments.progress import ProgressView, format_seconds
from infantroll.experiments.spec import spec_from_dict

from .helpers import tiny_values


def test_non_terminal_progress_prints_one_line_per_event(tmp_path):
    jobs = expand_jobs(spec_from_dict(tiny_values(ages=(3, 6, 9))), tmp_path)
    out = io.StringIO()
    with ProgressView(3, console=Console(file=out, width=200)) as view:
        stages = ("train:trained", "eval:body3_act3", "eval:body9_act3", "analysis")
        view.finished(jobs[0], JobResult(jobs[0].job_id, ok=True, total_s=60, stages=stages))
        view.retrying(jobs[1], JobResult(jobs[1].job_id, ok=False, error="E: boom"), 1)
        view.gave_up(jobs[1], JobResult(jobs[1].job_id, ok=False, error="E: boom"))
        view.refresh(running=1, slots=1)
        assert view.eta(slots=1) == 60
    lines = out.getvalue().splitlines()
    assert lines == ["[1/3] done age3_seed0 (train:trained, 2 evaluations, analysis; 1m00s)",
                     "retry age6_seed0 (attempt 2) after: E: boom",
                     "[2/3] FAILED age6_seed0: E: boom"]


def test_format_seconds():
    assert [format_seconds(s) for s in (None, 5, 65, 3720)] == ["-", "5s", "1m05s", "1h02m"]
