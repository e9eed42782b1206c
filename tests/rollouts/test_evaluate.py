"""Evaluation on the shipped policy: sampled actions are seeded per episode."""

import json

import numpy as np
import pandas as pd
import pytest

from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.evaluate import evaluate
from infantroll.rollouts.records import load_evaluation


@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    return install_shipped_run(tmp_path_factory.mktemp("shipped") / "run")


def test_sampled_evaluation_is_reproducible_and_has_its_own_folder(shipped):
    out = evaluate(shipped, 2, actions="sampled")
    assert out.name == "body9_act9_sampled"
    first = load_evaluation(out).sites
    again = load_evaluation(evaluate(shipped, 2, actions="sampled")).sites
    np.testing.assert_array_equal(first, again)
    assert json.loads((out / "summary.json").read_text())["actions"] == "sampled"
    # ... and in the episode file itself, not only in summary.json
    assert set(pd.read_parquet(out / "episodes.parquet")["actions"]) == {"sampled"}
    det = evaluate(shipped, 2)
    assert det.name == "body9_act9"
    summary = json.loads((det / "summary.json").read_text())
    assert summary["actions"] == "deterministic" and summary["deterministic"] is True
    assert set(pd.read_parquet(det / "episodes.parquet")["actions"]) == {"deterministic"}
    n = min(first.shape[1], load_evaluation(det).sites.shape[1])
    assert not np.allclose(first[:, :n], load_evaluation(det).sites[:, :n], equal_nan=True)


def test_unknown_action_mode_is_rejected(shipped):
    with pytest.raises(ValueError, match="actions='greedy'"):
        evaluate(shipped, 1, actions="greedy")


@pytest.fixture(scope="module")
def head_lift_run(tmp_path_factory):
    """The shipped policy's folder retasked to the head lift (the same spaces)."""
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train.config import load_config, save_config

    run = install_shipped_run(tmp_path_factory.mktemp("head_lift") / "run")
    config = load_config(run / CONFIG_FILE).with_overrides({"env.task": "head_lift",
                                                            "env.max_steps": 150})
    save_config(run / CONFIG_FILE, config)
    return run


@pytest.mark.parametrize("actions", ["deterministic", "sampled"])
def test_a_milestone_task_evaluates_with_its_own_success(head_lift_run, actions):
    out = evaluate(head_lift_run, 2, actions=actions)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["task"] == "head_lift" and summary["episodes"] == 2
    assert "succeeded (head_lift" in summary["model_success_rule"]
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert episodes["t_side_lying"].isna().all()  # no side-lying in a head lift
    record = load_evaluation(out)
    for row, length in zip(episodes.itertuples(), record.length, strict=True):
        assert row.length == length <= 150
        if row.success:
            assert row.t_success == pytest.approx(length * 0.01)
        else:
            assert np.isnan(row.t_success)

