import numpy as np
import pandas as pd
import pytest

from infantroll.rollouts.evaluate import summarize
from infantroll.rollouts.records import (
    EvaluationRecord,
    embodiment_name,
    load_evaluation,
    parse_embodiment,
    save_evaluation,
)


def _record(n=3, t=5):
    table = pd.DataFrame({"episode": range(n), "seed": range(1000, 1000 + n),
                          "success": [True, False, True][:n], "length": [4, 4, 2][:n],
                          "t_side_lying": [0.02, np.nan, 0.01][:n],
                          "t_success": [0.04, np.nan, 0.02][:n], "rho_max": [1.0, 0.3, 0.97][:n],
                          "return": [500.0, 1.0, 499.0][:n]})
    rng = np.random.default_rng(0)
    return EvaluationRecord(table, rng.random((n, t)), rng.random((n, t, 46)).astype(np.float32),
                            rng.random((n, t, 5, 3)).astype(np.float32),
                            np.tile([0.0, 1.0, 0.0], (n, 1)), np.array([4, 4, 2]), 0.01)


def test_round_trip(tmp_path):
    record = _record()
    record.episodes["actions"] = "sampled"  # the file's own record wins over the folder name
    save_evaluation(tmp_path / "e", record, {"episodes": 3})
    loaded = load_evaluation(tmp_path / "e")
    pd.testing.assert_frame_equal(loaded.episodes, record.episodes)
    np.testing.assert_array_equal(loaded.sites, record.sites)
    assert loaded.dt == 0.01 and loaded.episode_slice(2) == slice(0, 3)
    assert not list((tmp_path / "e").glob("*.tmp"))


@pytest.mark.parametrize(("folder", "actions"), [("body9_act9", "deterministic"),
                                                 ("body9_act9_sampled", "sampled")])
def test_files_without_the_actions_column_read_as_written(tmp_path, folder, actions):
    # Before the column, `evaluate` named sampled-action folders <embodiment>_sampled.
    record = _record()
    save_evaluation(tmp_path / folder, record, {"episodes": 3})
    assert "actions" not in pd.read_parquet(tmp_path / folder / "episodes.parquet")
    loaded = load_evaluation(tmp_path / folder)
    assert (loaded.episodes["actions"] == actions).all()
    pd.testing.assert_frame_equal(loaded.episodes.drop(columns="actions"), record.episodes)


def test_missing_files_name_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="infantroll evaluate"):
        load_evaluation(tmp_path)


def test_embodiment_names():
    assert embodiment_name(9, 9) == "body9_act9"
    assert embodiment_name(6.0, 1.5) == "body6_act1.5"
    assert parse_embodiment("body6_act1.5") == (6.0, 1.5)
    with pytest.raises(ValueError, match="body<B>_act<A>"):
        parse_embodiment("nine")


def test_summary_counts_model_success_at_75_percent():
    table = _record().episodes
    summary = summarize(table)
    assert summary["successes"] == 2 and not summary["model_successful"]
    big = pd.concat([table.iloc[[0]]] * 30 + [table.iloc[[1]]] * 10, ignore_index=True)
    assert summarize(big)["model_successful"]  # exactly 30 of 40
    big.loc[0, "success"] = False
    assert not summarize(big)["model_successful"]  # 29 of 40
    assert summary["side_lying_s"]["median"] == pytest.approx(0.015)
