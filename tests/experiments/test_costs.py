import pandas as pd
import pytest

from infantroll.experiments.costs import ANCHOR_COSTS, RunCosts, estimate_wall_time, measured_costs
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
