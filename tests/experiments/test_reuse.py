"""Reused runs: a saved config against the config the reusing spec gives it."""

from pathlib import Path

import tomli_w

from infantroll.experiments.presets import milestones_reused_values
from infantroll.experiments.reuse import config_differences, reuse_differences
from infantroll.experiments.spec import spec_from_dict
from infantroll.experiments.stored import read_summary
from infantroll.experiments.synthetic import write_synthetic_reproduction

COMMITTED = Path(__file__).resolve().parents[2] / "results" / "reproduction"


def test_the_committed_reproduction_runs_are_the_ladders_supine_roll():
    spec = spec_from_dict(milestones_reused_values())
    for run, condition in (("age1_seed0", "roll_supine_age1"),
                           ("age9_seed3", "roll_supine_age9")):
        text = (COMMITTED / "runs" / run / "config.toml").read_text()
        assert reuse_differences(spec, condition, int(run[-1]), text) == []
    # Another seed is another run.
    text = (COMMITTED / "runs" / "age1_seed0" / "config.toml").read_text()
    assert reuse_differences(spec, "roll_supine_age1", 1, text) == ["seed: saved 0, expected 1"]


def test_a_changed_or_unreadable_config_is_named():
    spec = spec_from_dict(milestones_reused_values())
    expected = spec.train_config(spec.condition("roll_supine_age6"), 2)
    values = expected.to_dict()
    values["env"]["alpha"] = 0.04
    assert config_differences(tomli_w.dumps(values), expected) == [
        "env.alpha: saved 0.04, expected 0.02"]
    values["env"]["no_such_setting"] = 1
    (why,) = config_differences(tomli_w.dumps(values), expected)
    assert why.startswith("the saved config does not read with this code")


def test_read_summary_reads_runs_curves_and_configs_without_typing_the_spec(tmp_path):
    folder = write_synthetic_reproduction(tmp_path / "reproduction", {9.0: 4}, seeds=(0, 1))
    summary = read_summary(folder)
    assert summary.spec["name"] == "reproduction" and len(summary.runs) == 8
    assert set(summary.configs) == set(summary.runs["run"])
    assert set(summary.curves["run"]) == set(summary.runs["run"])
    assert summary.runs.set_index("run").loc["age9_seed1", "successful_model"]
