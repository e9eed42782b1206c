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
