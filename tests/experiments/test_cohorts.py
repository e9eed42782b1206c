"""experiment run --cohort: jobs sharing preset and budget train as cohorts, then finish alone."""

import io

import pytest
from rich.console import Console

from infantroll.experiments import load_tables, run_experiment
from infantroll.experiments.cohorts import plan_cohorts
from infantroll.experiments.jobs import expand_jobs
from infantroll.experiments.spec import spec_from_dict
from infantroll.train.run import read_meta

from .helpers import fake_run_folder, tiny_values


def test_an_interrupted_cohort_is_formed_again_from_its_members_record(tmp_path):
    # Two conditions' cohorts with the same seeds, killed mid-training: each resumes as it
    # was trained (whatever --cohort is now), not member by member.
    jobs = expand_jobs(spec_from_dict(tiny_values(ages=(3, 9), seeds=[0, 1])), tmp_path)
    for pair in (jobs[:2], jobs[2:]):
        names = [j.run_dir.name for j in pair]
        for k, job in enumerate(pair):
            fake_run_folder(job, seeds=[0, 1], groups=1, group=0, index_in_group=k, size=2,
                         members=names)
    plan = plan_cohorts(jobs, 1)
    assert plan.cohorts == [tuple(j.job_id for j in jobs[:2]), tuple(j.job_id for j in jobs[2:])]
    assert plan.alone == [] and [j.job_id for j in plan.later] == [jobs[1].job_id, jobs[3].job_id]
    # a member whose folder was emptied: the other resumes alone, it starts alone
    for name in ("meta.json", "config.toml"):
        (jobs[1].run_dir / name).unlink()
    plan = plan_cohorts(jobs[:2], 4)
    assert plan.cohorts == [] and plan.alone == [jobs[0].job_id, jobs[1].job_id]


def test_a_cohort_recorded_without_members_is_formed_again_in_spec_order(tmp_path):
    jobs = expand_jobs(spec_from_dict(tiny_values(ages=(3, 9), seeds=[0, 1])), tmp_path)
    for k, job in enumerate(jobs):
        fake_run_folder(job, seeds=[0, 1], groups=1, group=0, index_in_group=k % 2, size=2)
    plan = plan_cohorts(jobs, 4)
    assert plan.cohorts == [tuple(j.job_id for j in jobs[:2]), tuple(j.job_id for j in jobs[2:])]


def test_finished_runs_and_runs_started_alone_are_not_grouped(tmp_path):
    jobs = expand_jobs(spec_from_dict(tiny_values(ages=(3, 9), seeds=[0, 1, 2])), tmp_path)
    fake_run_folder(jobs[0])  # trained alone so far: resumes alone
    fake_run_folder(jobs[1], status="finished", timesteps=256)
    fake_run_folder(jobs[2], timesteps=0)  # created, nothing trained: still fresh
    plan = plan_cohorts(jobs, 4)
    assert plan.alone == [jobs[0].job_id, jobs[1].job_id]
    assert plan.cohorts == [tuple(j.job_id for j in jobs[2:])]


@pytest.mark.slow  # a whole experiment: training, evaluation, analysis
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
        assert meta["cohort"]["members"] == sorted(tables["runs"]["run"])
