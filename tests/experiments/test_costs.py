import pandas as pd
import pytest

from infantroll.experiments.costs import (
    ANCHOR_COSTS,
    RunCosts,
    estimate_wall_time,
    measured_costs,
    study_cost,
)
from infantroll.experiments.presets import preset
from infantroll.experiments.spec import spec_from_dict

from .helpers import tiny_values


def test_wall_time_packs_equal_jobs_onto_nodes():
    spec = spec_from_dict(tiny_values(ages=(1, 3, 6, 9), seeds=5))  # 20 equal jobs
    costs = RunCosts(0.01, 0.0, 0.0, overhead_s=0.0, source="test")
    one = estimate_wall_time(spec, costs, nodes=1)
    assert one.jobs == 20 and one.wall_s == pytest.approx(20 * 2.56)
    four = estimate_wall_time(spec, costs, nodes=2, cores_per_node=2)
    assert four.wall_s == pytest.approx(5 * 2.56) and four.core_s == one.core_s
    with pytest.raises(ValueError):
        estimate_wall_time(spec, costs, nodes=0)


def test_paper_grid_with_anchor_costs_is_about_a_hundred_core_hours():
    paper = estimate_wall_time(preset("paper"), ANCHOR_COSTS, nodes=19)
    assert paper.jobs == 234
    assert 90 < paper.core_hours < 130
    assert paper.wall_s >= paper.longest_job_s and paper.wall_s < 8 * 3600


def test_measured_costs_separate_fixed_and_per_step_costs():
    jobs = pd.DataFrame({"trained_steps": [1000.0, 3000.0], "evaluated_episodes": [10.0, 10.0],
                         "train_s": [12.0, 32.0], "eval_s": [5.0, 5.0],
                         "analysis_s": [1.0, 1.0], "total_s": [20.0, 40.0]})
    costs = measured_costs(jobs)
    assert costs.train_s_per_timestep == pytest.approx(0.01)
    assert costs.overhead_s == pytest.approx(2 + 2)  # intercept + time outside stages
    assert costs.eval_s_per_episode == pytest.approx(0.5)
    assert measured_costs(jobs.assign(trained_steps=0.0)) is None


def test_study_cost_projects_measured_jobs_onto_cores():
    # Plain runs: each its own unit, training (train_s) inside its job.
    jobs = pd.DataFrame({"run": ["a", "b", "c", "d"], "condition": ["x", "x", "y", "y"],
                         "status": ["done", "done", "done", "missing"],
                         "total_s": [100.0, 300.0, 50.0, 0.0], "train_s": [90.0, 280.0, 40.0, 0.0],
                         "wall_s": [90.0, 280.0, 40.0, None],
                         "cpu_s": [85.0, 270.0, 38.0, None]})
    cost = study_cost(jobs)
    assert cost.runs == 3 and cost.planned == 4 and cost.job_s == 450.0
    assert cost.train_wall_s == 410.0 and cost.train_cpu_s == 393.0 and cost.resumed == 0
    assert cost.job_seconds == (100.0, 300.0, 50.0, 50.0)  # d at its condition's mean
    assert cost.projected_wall_s(1) == 500.0 and cost.projected_wall_s(2) == 300.0
    assert "3 of 4 planned runs" in cost.describe()
    with pytest.raises(ValueError, match="cores=0"):
        cost.projected_wall_s(0)


def test_a_cohort_is_one_unit_whose_training_is_counted_once():
    # Both members of a cohort of 2 record the cohort's 1000 s session; the leader's job
    # trained it. A plain run is its own unit.
    jobs = pd.DataFrame({"run": ["a", "b", "c"], "condition": ["x", "x", "y"],
                         "status": ["done"] * 3, "total_s": [1100.0, 60.0, 500.0],
                         "train_s": [1000.0, 0.0, 400.0],
                         "wall_s": [1000.0, 1000.0, 400.0], "cpu_s": [900.0, 900.0, 380.0],
                         "trainer": ["cohort of 2", "cohort of 2", "plain"]})
    cost = study_cost(jobs)
    assert cost.train_wall_s == 1400.0 and cost.train_cpu_s == 1280.0
    # the cohort's training and its leader's evaluation on one core; b's anywhere
    assert cost.job_s == 1660.0 and sorted(cost.job_seconds) == [60.0, 500.0, 1100.0]
    assert cost.projected_wall_s(2) == 1100.0 and cost.projected_wall_s(1) == 1660.0
    assert "All 3 planned runs need about" in cost.describe()


def test_a_resumed_cohort_counts_every_training_session():
    # Trained in two sessions (600 s up to the checkpoint it resumed from, then 400 s),
    # outside the jobs, which only evaluated (60 s each).
    jobs = pd.DataFrame({"run": ["a", "b"], "condition": ["x", "x"], "status": ["done"] * 2,
                         "total_s": [60.0, 60.0], "train_s": [0.0, 0.0],
                         "wall_s": [400.0, 400.0], "cpu_s": [380.0, 380.0],
                         "train_wall_s": [1000.0, 1000.0], "trainer": ["cohort of 2"] * 2})
    cost = study_cost(jobs)
    assert cost.train_wall_s == 1000.0 and cost.train_cpu_s == 950.0
    assert cost.job_s == 1120.0 and cost.resumed == 2
    assert "2 of the runs were trained in more than one session" in cost.describe()


def test_cohorts_recorded_before_members_were_named_are_told_apart_by_their_session():
    # Two cohorts of 2 whose members saved a fraction of a second apart, a minute apart
    # from the other cohort; and one named cohort.
    jobs = pd.DataFrame({"run": list("abcdef"), "condition": ["x"] * 6, "status": ["done"] * 6,
                         "total_s": [10.0] * 6, "train_s": [0.0] * 6,
                         "wall_s": [100.0, 100.2, 160.0, 160.1, 50.0, 50.0],
                         "cpu_s": [90.0] * 6, "trainer": ["cohort of 2"] * 6,
                         "cohort": [None, None, None, None, "e+f", "e+f"]})
    cost = study_cost(jobs)
    assert cost.train_wall_s == pytest.approx(100.2 + 160.1 + 50.0)
    assert sorted(cost.job_seconds) == [10.0, 10.0, 10.0, 60.0, 110.2, 170.1]


def test_a_cohort_trained_as_two_processes_counts_each_processs_cpu_once():
    # A cohort of 4 in two processes of 2 members: each member records its process's
    # CPU time (300 s and 280 s) and cpu_shared_by 2.
    jobs = pd.DataFrame({"run": list("abcd"), "condition": ["x"] * 4, "status": ["done"] * 4,
                         "total_s": [10.0] * 4, "train_s": [0.0] * 4,
                         "wall_s": [310.0, 310.0, 300.0, 300.0],
                         "cpu_s": [300.0, 300.0, 280.0, 280.0], "cpu_shared_by": [2.0] * 4,
                         "trainer": ["cohort of 4"] * 4, "cohort": ["a+b+c+d"] * 4})
    cost = study_cost(jobs)
    assert cost.train_wall_s == 310.0 and cost.train_cpu_s == pytest.approx(580.0)
    # Without the record, one process is counted (as before it was recorded); with only
    # some members done, never less than one whole process.
    assert study_cost(jobs.drop(columns="cpu_shared_by")).train_cpu_s == pytest.approx(300.0)
    assert study_cost(jobs.iloc[:1]).train_cpu_s == pytest.approx(300.0)
