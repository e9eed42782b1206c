"""Readings of the movement method: known answers on synthetic rolls, and a real run."""

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.classify import classify_roll
from infantroll.analysis.patterns import LIMB_SITES
from infantroll.analysis.pipeline import AnalysisOptions, analyze_episode, episode_table
from infantroll.analysis.readings import (
    ALL_LIMBS,
    COMBINATION_RULE,
    LABELLING_READINGS,
    READINGS,
    SENSITIVITY_READINGS,
    Reason,
    outside_reasons,
    reading_options,
    reading_shares,
    reason_counts,
    relabel_record,
    relabel_rolls,
)
from infantroll.analysis.sigmoid import logistic
from infantroll.analysis.synthetic import RollShape, synthetic_evaluation, synthetic_roll
from infantroll.rollouts.records import save_evaluation

DIRECTIONS = ("left", "right")
#: CL peaks ``lag_s`` before the torso; IA, IL stationary, CA synchronous.
CL_LEADS = ("stationary", "stationary", "synchronous", "leading")


def _row(t, lateral, options):
    """An analyze_episode-like row of one synthetic roll under ``options``."""
    result = classify_roll(t, lateral, options)
    return result, result.to_record()


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_cl_just_before_the_narrow_window_is_other_there_and_a_in_the_wide(direction):
    # CL peaks 60 ms before T_TR: inside +-83 ms (A), outside +-41.5 ms (other).
    t, lateral = synthetic_roll(CL_LEADS, direction=direction, shape=RollShape(lag_s=0.06))
    wide, _ = _row(t, lateral, reading_options("paper"))
    narrow, row = _row(t, lateral, reading_options("window_41.5ms"))
    assert wide.movement == "A"
    assert narrow.movement == "other"
    assert narrow.timing["CL"] == "leading"
    assert outside_reasons(row, {}) == [Reason("CL", "leading in no A-F row", "")]
    assert outside_reasons(wide.to_record(), {}) == []


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_cl_before_the_window_is_other_in_the_paper_and_b_in_the_code(direction):
    # CL peaks 100 ms before T_TR: leading in the paper's wording, following in the code's.
    t, lateral = synthetic_roll(CL_LEADS, direction=direction, shape=RollShape(lag_s=0.10))
    paper, row = _row(t, lateral, reading_options("paper"))
    code, _ = _row(t, lateral, reading_options("code"))
    assert (paper.movement, code.movement) == ("other", "B")
    assert outside_reasons(row, {}) == [Reason("CL", "leading in no A-F row", "")]


def _late_cl(direction, t_mid=0.70):
    """Pattern A with CL a clean sigmoid whose midpoint lies 110 ms after the crop."""
    t, lateral = synthetic_roll("A", direction=direction)
    sign = 1.0 if direction == "left" else -1.0
    lateral = dict(lateral)
    lateral[LIMB_SITES[direction]["CL"]] = sign * logistic(t, t_mid=t_mid, tau=0.04,
                                                           amplitude=120.0)
    return t, lateral


@pytest.mark.parametrize("direction", DIRECTIONS)
def test_undetermined_fit_with_a_known_midpoint_is_labelled_by_the_authors_reading(direction):
    # Unfiltered, so that the fit sees the sigmoid itself and finds its midpoint exactly;
    # only 6 % of the rise is inside the crop, so the fit is not determined.
    t, lateral = _late_cl(direction)
    base = AnalysisOptions(cutoff_hz=None)
    paper, row = _row(t, lateral, reading_options("paper", base))
    authors, _ = _row(t, lateral, reading_options("authors_undetermined", base))
    assert not paper.fits["CL"].determined
    assert paper.movement == "undetermined"
    assert authors.timing_source["CL"] == "undetermined_fit"
    assert authors.peak_time["CL"] == pytest.approx(0.70, abs=1e-6)
    assert authors.timing["CL"] == "following"
    assert authors.movement == "B"
    # In the code's reversed wording the same midpoint is "leading": no A-F row.
    code, _ = _row(t, lateral, reading_options("authors_undetermined_code", base))
    assert code.movement == "other"
    reasons = outside_reasons(row, {"CL": "velocity peak on the crop's edge"})
    assert reasons == [Reason("CL", "fit not determined: velocity peak on the crop's edge",
                              "amplitude too large")]


def test_other_roll_with_allowed_timings_only_is_a_combination():
    # IL synchronous, IA stationary, CA synchronous, CL following is D; with CA
    # following instead every timing is allowed somewhere, but not together.
    t, lateral = synthetic_roll(("synchronous", "stationary", "following", "following"))
    result, row = _row(t, lateral, AnalysisOptions())
    assert result.movement == "other"
    assert outside_reasons(row, {}) == [Reason("CA", "following in no A-F row", "")]
    row = {**row, "timing_CA": "synchronous", "timing_CL": "synchronous",
           "timing_IL": "stationary", "timing_IA": "synchronous"}
    assert outside_reasons(row, {}) == [Reason(ALL_LIMBS, COMBINATION_RULE, "")]


def test_every_reading_changes_only_its_settings():
    base = AnalysisOptions()
    assert reading_options("paper") == base
    assert reading_options("window_41.5ms").window_s == pytest.approx(base.window_s / 2)
    assert reading_options("crop_x2").crop_scale == 2.0
    assert reading_options("rate_50hz").resample_hz == 50.0
    authors = reading_options("authors_code")
    assert (authors.fit_method, authors.resample_hz, authors.timing_convention,
            authors.undetermined_timing) == ("logit", 60.0, "code", "fit_midpoint")
    assert reading_options("authors_code_loose") == replace(authors, f_rule="loose")
    assert set(LABELLING_READINGS) | set(SENSITIVITY_READINGS) == set(READINGS)
    assert not set(LABELLING_READINGS) & set(SENSITIVITY_READINGS)
    with pytest.raises(ValueError, match="unknown reading"):
        reading_options("wider")


def test_fifty_hz_is_every_second_sample():
    from infantroll.analysis.pipeline import analysed_series

    record = synthetic_evaluation(["B"])
    t, lateral = analysed_series(record, 0)
    t50, lateral50 = analysed_series(record, 0, options=reading_options("rate_50hz"))
    np.testing.assert_allclose(t50, t[::2], atol=1e-12)
    for key, series in lateral.items():
        np.testing.assert_allclose(lateral50[key], series[::2], atol=1e-9)


def test_longer_crop_takes_more_samples_up_to_the_episode():
    record = synthetic_evaluation(["B"])
    rows = {name: analyze_episode(record, 0, options=reading_options(name))
            for name in ("paper", "crop_x1.5", "crop_x2")}
    n = rows["paper"]["n_samples"]
    assert rows["crop_x1.5"]["n_samples"] == min(round(1.5 * n), record.length[0] + 1)
    assert rows["crop_x2"]["n_samples"] == record.length[0] + 1
    with pytest.raises(ValueError, match="crop_scale"):
        AnalysisOptions(crop_scale=0.5)


def _run_folder(root, name, seed, age, specs, **kw):
    run = root / name
    save_evaluation(run / "eval" / f"body{age:g}_act{age:g}", synthetic_evaluation(specs, **kw),
                    {})
    (run / "config.toml").write_text(
        f"seed = {seed}\n\n[env]\nbody_age = {age}\nactuation_age = {age}\n")
    return run


def test_relabel_rolls_of_run_folders(tmp_path):
    runs = [_run_folder(tmp_path, "age9_seed3", 3, 9.0, ["A", "B", None, "C"]),
            _run_folder(tmp_path, "age6_seed4", 4, 6.0, ["D", "noise"],
                        directions=["right", "left"])]
    rolls, reasons = relabel_rolls(runs, ("paper", "code"))
    assert len(rolls) == 5  # successful episodes only
    nine = rolls[rolls["run"] == "age9_seed3"]
    assert nine["paper"].tolist() == ["A", "B", "C"]
    assert nine["seed"].unique().tolist() == [3]
    six = rolls[rolls["run"] == "age6_seed4"].set_index("episode")
    assert six.loc[0, "paper"] == "D"
    assert six.loc[1, "paper"] == ""  # the noise torso is excluded
    shares = reading_shares(rolls, ("paper", "code")).set_index(["reading", "age"])
    assert shares.loc[("paper", 9.0), "n_rolls"] == 3
    assert shares.loc[("paper", 9.0), "share_AF"] == 1.0
    assert shares.loc[("paper", 6.0), "seeds"] == "4"
    # The code's wording reads B's and D's following CL as leading: no A-F row.
    assert shares.loc[("code", 9.0), "n_other"] == 1
    assert reasons[["run", "episode", "reading", "limb", "rule"]].values.tolist() == [
        ["age9_seed3", 1, "code", "CL", "leading in no A-F row"],
        ["age6_seed4", 0, "code", "CL", "leading in no A-F row"]]
    assert reason_counts(reasons)["count"].tolist() == [1, 1]


def test_shares_give_the_samples_each_crop_analysed(tmp_path):
    record = synthetic_evaluation(["A", "C"])
    run = _run_folder(tmp_path, "age9_seed0", 0, 9.0, ["A", "C"])
    rolls, _ = relabel_rolls([run], ("paper", "crop_x2"))
    shares = reading_shares(rolls, ("paper", "crop_x2")).set_index("reading")
    assert shares.loc["paper", "median_samples"] == 45  # side-lying at 0.445 s, 100 Hz
    # Twice the crop would be 90 samples; the episode ends at the full roll before that.
    assert shares.loc["crop_x2", "median_samples"] == record.length[0] + 1 < 90
    assert rolls["crop_x2_samples"].tolist() == [record.length[0] + 1] * 2


def test_paper_reading_equals_the_pipeline(tmp_path):
    record = synthetic_evaluation(["A", "B", "C", "D", "E", "F"], seed=2)
    table = episode_table(record, embodiment="body9_act9")
    rows, _ = relabel_record(record, reading_options("paper"))
    assert [r["movement"] for r in rows] == table["movement"].tolist()


def test_reason_counts_order_readings_then_count():
    reasons = pd.DataFrame([
        {"reading": r, "age": 9.0, "actions": "deterministic", "movement": "other",
         "limb": limb, "rule": "leading in no A-F row", "fit_reason": ""}
        for r, limb in (("code", "CL"), ("paper", "IA"), ("paper", "CL"), ("paper", "CL"))])
    counts = reason_counts(reasons)
    assert counts[["reading", "limb", "count"]].values.tolist() == [
        ["paper", "CL", 2], ["paper", "IA", 1], ["code", "CL", 1]]
    assert list(READINGS)[:2] == ["paper", "code"]


def test_paper_and_code_readings_equal_analyze_on_the_shipped_policy(tmp_path):
    # An independent check on real trajectories: the labels analyze wrote.
    from infantroll.analysis.pipeline import analyze_run
    from infantroll.report.demo import install_shipped_run
    from infantroll.rollouts.evaluate import evaluate

    run = install_shipped_run(tmp_path / "age9_seed0")
    evaluate(run, 6)
    episodes = pd.read_parquet(analyze_run(run) / "episodes.parquet")
    rolls, _ = relabel_rolls([run], ("paper", "code", "authors_undetermined"))
    merged = rolls.merge(episodes, on=["embodiment", "episode"])
    assert len(merged) == int(episodes["success"].sum()) >= 4
    inc = merged["included"].astype(bool)
    assert (merged.loc[inc, "paper"] == merged.loc[inc, "movement"]).all()
    assert (merged.loc[inc, "code"] == merged.loc[inc, "movement_code_timing"]).all()
    assert (merged.loc[~inc, "paper"] == "").all()
    # The authors' reading uses every fit's midpoint: it never leaves a roll undetermined.
    assert not (merged["authors_undetermined"] == "undetermined").any()
