"""experiment run --cohort: jobs sharing preset and budget train as cohorts, then finish alone."""

import io

import pytest
from rich.console import Console

from infantroll.experiments import load_tables, run_experiment
from infantroll.experiments.cohorts import plan_cohorts
from infantroll.experiments.jobs import expand_jobs
from infantroll.experiments.spec import spec_from_dict
from infantroll.train.run import read_meta

from .helpers import tiny_values

pytestmark = pytest.mark.slow  # a whole experiment: training, evaluation, analysis


def test_jobs_are_grouped_into_cohorts_and_finish(tmp_path):
    spec = spec_from_dict(tiny_values(ages=(3, 9), seeds=[0]))
    exp = tmp_path / "exp"
    jobs = expand_jobs(spec, exp)
    assert not plan_cohorts(jobs, 1).cohorts and len(plan_cohorts(jobs, 1).alone) == 2
    out = io.StringIO()
    run_experiment(spec, exp, backend="inline", console=Console(file=out, width=200), cohort=4)
    assert "2 jobs in 1 cohorts (sizes [2]), 0 trained alone" in out.getvalue()
    # the progress count covers the members too (the leader is job 1 of 2)
    assert "[1/2] done" in out.getvalue() and "[2/2] done" in out.getvalue()
    tables = load_tables(exp)
    assert set(tables["runs"]["status"]) == {"done"} and len(tables["runs"]) == 2
    for run in tables["runs"]["run"]:
        meta = read_meta(exp / "runs" / run)
        assert meta["cohort"]["size"] == 2 and meta["status"] == "finished"
