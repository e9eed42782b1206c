import json

import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.pipeline import (
    AnalysisOptions,
    analyze_run,
    crop_length,
    episode_table,
    find_evaluations,
    lateral_displacements,
)
from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.rollouts.records import SITE_KEYS, save_evaluation

SPECS = ["A", "B", "C", "D", "E", "F", "IAb", "ILb", None, "short", "noise"]


@pytest.fixture()
def run_dir(tmp_path):
    run = tmp_path / "runs" / "age9_seed0"
    record = synthetic_evaluation(SPECS, directions=["left"] * len(SPECS))
    save_evaluation(run / "eval" / "body9_act9", record, {"n_episodes": len(SPECS)})
    return run


def test_lateral_displacements_project_on_the_axis():
    axis = np.array([-np.sin(0.4), np.cos(0.4), 0.0])
    base = np.arange(15, dtype=float).reshape(5, 3)
    offsets = np.array([0.0, 0.01, -0.02])  # metres along the axis
    sites = base[None] + offsets[:, None, None] * axis
    sites[:, :, 2] += np.array([0.0, 0.05, 0.1])[:, None]  # vertical motion is ignored
    out = lateral_displacements(sites, axis)
    assert list(out) == list(SITE_KEYS)
    for key in SITE_KEYS:
        np.testing.assert_allclose(out[key], [0.0, 10.0, -20.0], atol=1e-9)


@pytest.mark.parametrize(
    ("sites", "axis", "match"),
    [
        (np.zeros((4, 4, 3)), np.array([0.0, 1.0, 0.0]), "shape"),
        (np.zeros((4, 5, 3)), np.array([0.0, 2.0, 0.0]), "unit"),
        (np.zeros((4, 5, 3)), np.array([0.0, 1.0]), "shape"),
        (np.full((4, 5, 3), np.nan), np.array([0.0, 1.0, 0.0]), "NaN"),
    ],
)
def test_lateral_displacements_bad_input(sites, axis, match):
    with pytest.raises(ValueError, match=match):
        lateral_displacements(sites, axis)


def test_crop_length():
    assert crop_length(np.array([0.0, 0.2, 0.49, 0.5, 0.7])) == 3
    assert crop_length(np.array([0.0, 0.2])) == 2


def test_episode_table_classifies_known_patterns():
    record = synthetic_evaluation(SPECS, directions=["left", "right"] * 5 + ["left"])
    table = episode_table(record, embodiment="body9_act9", run="r")
    assert len(table) == len(SPECS)
    rolled = table.iloc[:8]
    assert rolled["included"].all()
    assert list(rolled["movement"]) == ["A", "B", "C", "D", "E", "F", "C", "E"]
    assert list(rolled["support"]) == ["TS", "TS", "IA", "IA", "IL", "NS", "IAb", "ILb"]
    assert list(rolled["direction"]) == ["left", "right"] * 4
    assert (rolled["n_samples"] == 45).all()  # cropped before side-lying at 0.45 s
    failed, short, noise = table.iloc[8], table.iloc[9], table.iloc[10]
    assert failed.reason == "not successful" and not failed.included
    assert short.reason.startswith("too short") and short.direction == "right"
    assert noise.classified and noise.excluded and not noise.included
    assert table["body_age"].eq(9).all() and table["actuation_age"].eq(9).all()


def test_analyze_run_writes_the_files(run_dir):
    out = analyze_run(run_dir)
    assert out == run_dir / "analysis"
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert len(episodes) == len(SPECS)
    assert {"embodiment", "direction", "support", "movement", "excluded", "r2", "t_torso",
            "v_TR", "v_CL", "timing_IA", "timing_CL", "included", "reason"} <= set(episodes)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["embodiments"] == ["body9_act9"]
    assert summary["real_infant_assignment"]["used"] == "corrected"
    assert summary["jsd_base"] == 2.0
    emb = summary["per_embodiment"]["body9_act9"]
    assert emb["model"]["n_included"] == 8
    assert emb["model"]["laterality_index"] == 1.0
    assert emb["movement_distribution"]["A"]["count"] == 1
    assert emb["movement_distribution_code_timing"]["B"]["count"] == 0  # B needs CL leading
    assert (episodes["movement_paper_timing"].dropna() == episodes["movement"].dropna()).all()
    assert emb["not_included"] == {"not successful": 1, "too short": 1,
                                   "torso fit R2 below r2_min": 1}
    assert {(r["study"], r["kind"]) for r in emb["jsd"]} >= {("S24", "movement"),
                                                             ("K21", "support")}
    jsd = pd.read_csv(out / "jsd.csv")
    assert (jsd["base"] == 2.0).all() and jsd["jsd"].between(0, 1).all()
    assert jsd.loc[jsd.infant_group == "older", "age_matched"].all()


def test_analyze_run_several_embodiments_and_assignment(run_dir):
    other = synthetic_evaluation(["F", "F", None], seed=1)
    save_evaluation(run_dir / "eval" / "body6_act6", other, {})
    out = analyze_run(run_dir, real_infant_assignment="paper")
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert set(episodes["embodiment"]) == {"body9_act9", "body6_act6"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["embodiments"] == ["body6_act6", "body9_act9"]
    assert summary["real_infant_assignment"]["used"] == "paper"
    assert summary["per_embodiment"]["body6_act6"]["model"]["n_success"] == 2
    only = analyze_run(run_dir, "body6.0_act6")
    assert set(pd.read_parquet(only / "episodes.parquet")["embodiment"]) == {"body6_act6"}


def test_bad_episode_data_does_not_stop_the_run(tmp_path):
    record = synthetic_evaluation(["A", "B", "C"])
    record.sites[1, 5, 0, 1] = np.nan  # a corrupt sample inside episode 1
    save_evaluation(tmp_path / "run" / "eval" / "body9_act9", record, {})
    episodes = pd.read_parquet(analyze_run(tmp_path / "run") / "episodes.parquet")
    assert list(episodes["included"]) == [True, False, True]
    assert episodes.loc[1, "reason"].startswith("classification failed")
    assert "NaN" in episodes.loc[1, "reason"]


def test_options_change_the_analysis(run_dir):
    out = analyze_run(run_dir, options=AnalysisOptions(crop="full", min_samples=5))
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert episodes.loc[0, "n_samples"] == episodes.loc[0, "length"] + 1
    with pytest.raises(ValueError, match="crop"):
        AnalysisOptions(crop="45")
    code = analyze_run(run_dir, options=AnalysisOptions(timing_convention="code"))
    summary = json.loads((code / "summary.json").read_text())
    assert "movement_distribution_paper_timing" in summary["per_embodiment"]["body9_act9"]
    episodes = pd.read_parquet(code / "episodes.parquet")
    assert episodes.loc[1, "movement"] == "other"  # B under the paper's labels


def test_missing_evaluation_names_the_command(tmp_path):
    with pytest.raises(FileNotFoundError, match="infantroll evaluate"):
        analyze_run(tmp_path / "nothing")
    (tmp_path / "half" / "eval" / "body9_act9").mkdir(parents=True)
    with pytest.raises(FileNotFoundError, match="infantroll evaluate"):
        analyze_run(tmp_path / "half")


def test_unknown_embodiment(run_dir):
    with pytest.raises(FileNotFoundError, match="body3_act3.*infantroll evaluate"):
        find_evaluations(run_dir, "body3_act3")
    with pytest.raises(ValueError, match="body<B>_act<A>"):
        find_evaluations(run_dir, "nine")


def test_bad_assignment(run_dir):
    with pytest.raises(ValueError, match="real_infant_assignment"):
        analyze_run(run_dir, real_infant_assignment="swapped")


def test_summary_reports_counts_timings_and_cross_check(run_dir):
    out = analyze_run(run_dir)
    emb = json.loads((out / "summary.json").read_text())["per_embodiment"]["body9_act9"]
    assert emb["actions"] == "deterministic"
    assert emb["n_classified_rolls"] == {"support": 8, "movement": 8, "movement_a_to_f": 8}
    assert set(emb["timing_shares"]) == {"IL", "IA", "CA", "CL"}
    assert emb["timing_shares"]["CA"]["synchronous"] == 1.0
    assert emb["timing_shares_code_timing"]["CL"]["leading"] == pytest.approx(
        emb["timing_shares"]["CL"]["following"])
    assert sum(v["count"] for v in emb["timing_tuples"].values()) == 8
    assert "timing_tuples_code_timing" in emb
    limbs = {r["limb"]: r for r in emb["timing_cross_check"]}
    assert limbs["CA"]["n_fit"] == 8 and limbs["CA"]["n_agree"] == limbs["CA"]["n_compared"]
    assert "n_fit" not in limbs["TR"]
    jsd = pd.read_csv(out / "jsd.csv")
    assert {"jsd_low", "jsd_high", "few_rolls", "actions"} <= set(jsd.columns)
    assert set(jsd["actions"]) == {"deterministic"}
    assert jsd["few_rolls"].all()  # 8 rolls


def test_sampled_evaluations_are_one_more_embodiment(run_dir):
    record = synthetic_evaluation(["A", "B"])
    save_evaluation(run_dir / "eval" / "body9_act9_sampled", record, {"actions": "sampled"})
    out = analyze_run(run_dir)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["embodiments"] == ["body9_act9", "body9_act9_sampled"]
    sampled = summary["per_embodiment"]["body9_act9_sampled"]
    assert sampled["actions"] == "sampled"
    episodes = pd.read_parquet(out / "episodes.parquet")
    assert set(episodes.loc[episodes.embodiment == "body9_act9_sampled", "actions"]) == {"sampled"}
    assert episodes.loc[episodes.embodiment == "body9_act9_sampled", "body_age"].eq(9).all()


def test_resampled_to_60_hz_still_classifies_clean_rolls():
    record = synthetic_evaluation(["A", "B", "C", "D", "E", "F"])
    table = episode_table(record, embodiment="body9_act9",
                          options=AnalysisOptions(resample_hz=60.0))
    assert list(table["movement"]) == ["A", "B", "C", "D", "E", "F"]


@pytest.mark.parametrize(("field", "value"), [("fit_method", "spline"), ("f_rule", "lax"),
                                              ("resample_hz", -60.0)])
def test_bad_analysis_options_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        AnalysisOptions(**{field: value})


def test_episode_table_takes_the_action_mode_the_evaluation_recorded():
    record = synthetic_evaluation(["A", "B"])
    assert set(episode_table(record, embodiment="body9_act9")["actions"]) == {"deterministic"}
    record.episodes["actions"] = "sampled"
    table = episode_table(record, embodiment="body9_act9")
    assert list(table.columns[:5]) == ["run", "embodiment", "body_age", "actuation_age",
                                       "actions"]
    assert set(table["actions"]) == {"sampled"}


def test_the_roll_analyses_refuse_a_milestone_task_in_one_line(tmp_path):
    from infantroll.analysis.evaluations import non_roll_reason
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train import make_config
    from infantroll.train.config import save_config

    run = tmp_path / "run"
    run.mkdir()
    save_config(run / CONFIG_FILE, make_config(9, task="sit"))
    with pytest.raises(ValueError, match="env.task='sit': the roll analyses") as err:
        analyze_run(run)
    assert "\n" not in str(err.value)
    save_config(run / CONFIG_FILE, make_config(9))
    assert non_roll_reason(run) is None and non_roll_reason(tmp_path / "bare") is None


def test_a_milestone_tasks_episodes_keep_the_columns_with_the_roll_analyses_blank(run_dir):
    # The synthetic evaluation holds rolls; as a sit run's episodes they are not analysed.
    from infantroll.analysis.pipeline import task_episodes
    from infantroll.runfolder import CONFIG_FILE
    from infantroll.train import make_config
    from infantroll.train.config import save_config

    rolls = pd.read_parquet(analyze_run(run_dir) / "episodes.parquet")
    save_config(run_dir / CONFIG_FILE, make_config(9, task="sit"))
    table = task_episodes(run_dir)
    assert list(table.columns) == list(rolls.columns)
    assert table["success"].tolist() == rolls["success"].tolist()
    assert not table["included"].any() and table["movement"].isna().all()
    assert set(table["reason"]) == {"not a roll: env.task='sit'"}
