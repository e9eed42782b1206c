import pandas as pd
import pytest
from rich.console import Console

from infantroll.experiments import load_tables, run_experiment
from infantroll.experiments.presets import exploration_quick_values
from infantroll.report.study import write_report

from .helpers import TINY_BUDGET, write_spec


@pytest.mark.slow
def test_exploration_study_runs_and_reports_every_method(tmp_path):
    values = exploration_quick_values()
    values.update(TINY_BUDGET)
    # one env, so the 256 timesteps are two rollouts and the schedule reaches its end
    values["ppo"] = {**TINY_BUDGET["ppo"], "n_envs": 1, "batch_size": 64}
    values["evaluation"] = {"episodes": 1, "embodiments": "matched"}
    # the infant schedule and RND (the others are make_agent's unit tests)
    values["conditions"] = [c for c in values["conditions"]
                            if {"noise_schedule", "intrinsic"} & set(c)]
    spec = write_spec(tmp_path / "exploration.toml", values)
    exp = run_experiment(spec, tmp_path / "exp", backend="local", workers=2,
                         console=Console(quiet=True))
    tables = load_tables(exp)
    runs = tables["runs"]
    assert set(runs["exploration"]) == {"infant", "rnd"}
    assert (runs["status"] == "done").all()
    curves = tables["learning_curves"]
    infant = curves[curves["exploration"] == "infant"]
    assert infant["noise_beta"].iloc[-1] == 0.88
    assert (curves.loc[curves["exploration"] == "rnd", "intrinsic"] > 0).all()
    assert (curves.loc[curves["exploration"] != "rnd", "intrinsic"] == 0).all()
    report = (write_report(exp) / "report.md").read_text()
    assert "### Exploration methods" in report
    assert (exp / "report" / "figures" / "exploration_methods.png").is_file()
    for method in ("infant", "rnd"):
        assert f"| {method} |" in report
    assert isinstance(tables["conditions"]["exploration"], pd.Series)
