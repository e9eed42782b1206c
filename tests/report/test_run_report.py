"""``infantroll report RUN_DIR``: a single run's report reaches the sensitivity figure."""

import pytest
from typer.testing import CliRunner

from infantroll.analysis.sensitivity import write_sensitivity
from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.cli import app
from infantroll.report import write_folder_report
from infantroll.rollouts.records import save_evaluation
from infantroll.train import make_config
from infantroll.train.run import prepare_run


@pytest.fixture()
def run(tmp_path):
    run = prepare_run(make_config(6, steps=2048, seed=3), tmp_path / "run")
    save_evaluation(run / "eval" / "body6_act6", synthetic_evaluation(["A", "B", "C"]),
                    {"episodes": 3, "success_fraction": 1.0, "actions": "deterministic",
                     "side_lying_s": {"median": 0.41}})
    return run


def test_a_run_report_without_sensitivity_says_how_to_get_it(run):
    out = write_folder_report(run)
    assert out == run / "report"
    text = (out / "report.md").read_text()
    assert "infantroll run report: run" in text
    assert "seed 3, body 6 months, actuation 6 months; 0 of 2048 timesteps" in text
    assert "| body6_act6 | deterministic | 3 | 100 % | 0.41 s |" in text
    assert f"run `infantroll analyze {run} --sensitivity`" in text
    assert not (out / "figures").exists()


def test_the_cli_reports_a_run_with_its_sensitivity_figure(run):
    table = write_sensitivity(run)
    result = CliRunner().invoke(app, ["report", str(run)])
    assert result.exit_code == 0, result.output
    out = run / "report"
    assert (out / "figures" / "sensitivity.png").stat().st_size > 0
    text = (out / "report.md").read_text()
    assert "![JSD against K16 older infants" in text and "(figures/sensitivity.png)" in text
    variants = table.read_text().count("\n") - 1  # one row per variant and kind
    assert text.count("| run | body6_act6 | ") == variants // 2  # the movement rows
    assert "sensitivity.png" in (out / "report.html").read_text()


def test_a_folder_that_is_neither_is_one_line(tmp_path):
    result = CliRunner().invoke(app, ["report", str(tmp_path)])
    lines = result.output.strip().splitlines()
    assert result.exit_code == 2 and len(lines) == 1
    assert "neither a results or experiment folder" in lines[0] and "nor a run folder" in lines[0]


def test_a_milestone_runs_report_names_its_task_and_skips_the_roll_analyses(tmp_path):
    run = prepare_run(make_config(9, steps=2048, task="head_lift"), tmp_path / "run")
    save_evaluation(run / "eval" / "body9_act9", synthetic_evaluation(["A"]),
                    {"episodes": 1, "success_fraction": 1.0, "actions": "deterministic",
                     "task": "head_lift"})
    text = (write_folder_report(run) / "report.md").read_text()
    assert "Task head_lift, prone start, hold 1 s" in text
    assert "| succeeded |" in text and "| rolled |" not in text
    assert "## Roll analyses" in text and "apply to the roll only" in text
    assert "Sensitivity" not in text
