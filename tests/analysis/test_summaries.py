import numpy as np
import pandas as pd
import pytest

from infantroll.analysis.reference import real_infant_distribution
from infantroll.analysis.summaries import (
    condition_summary,
    jsd_table,
    laterality_index,
    model_summary,
    pattern_counts,
    pattern_distribution,
)


def test_laterality_index():
    assert laterality_index(["left"] * 3) == 1.0
    assert laterality_index(["right", "right"]) == -1.0
    assert laterality_index(["left", "left", "left", "right"]) == 0.5
    assert np.isnan(laterality_index([]))
    with pytest.raises(ValueError, match="'up'"):
        laterality_index(["left", "up"])


def _episodes(run, embodiment, rows):
    """rows: (success, t_side_lying, direction, included, support, movement, v_TR)."""
    cols = ["success", "t_side_lying", "direction", "included", "support", "movement", "v_TR"]
    frame = pd.DataFrame(rows, columns=cols)
    frame.insert(0, "run", run)
    frame.insert(1, "embodiment", embodiment)
    frame["classified"] = frame["included"]
    for limb in ("IA", "CA", "IL", "CL"):
        frame[f"v_{limb}"] = np.nan
    return frame


@pytest.fixture()
def episodes():
    nan = np.nan
    a = _episodes("s1", "body9_act9", [
        (True, 0.4, "left", True, "TS", "A", 5.0),
        (True, 0.6, "left", True, "TS", "B", 7.0),
        (True, 0.5, "left", False, "IA", "C", 100.0),   # excluded: must not count
        (False, nan, None, False, None, None, nan),
    ])
    b = _episodes("s2", "body9_act9", [
        (True, 0.3, "right", True, "IA", "C", 6.0),
        (True, 0.3, "right", True, "IA", "C", 6.0),
    ])
    c = _episodes("s3", "body6_act6", [
        (False, nan, None, False, None, None, nan),
        (True, 0.9, "left", True, "NS", "other", 4.0),
    ])
    return pd.concat([a, b, c], ignore_index=True)


def test_model_summary(episodes):
    models = model_summary(episodes).set_index("run")
    s1 = models.loc["s1"]
    assert s1.n_episodes == 4 and s1.n_success == 3 and s1.success_rate == 0.75
    assert s1.successful_model  # 75 % is on the line and counts (paper: at least 30 of 40)
    assert s1.n_included == 2
    assert s1.duration_s_median == pytest.approx(0.5) and s1.duration_s_n == 3
    assert s1.v_TR_mean == pytest.approx(6.0) and s1.v_TR_sd == pytest.approx(np.sqrt(2))
    assert s1.laterality_index == 1.0
    assert (s1.n_unique_support, s1.n_unique_movement, s1.n_unique_patterns) == (1, 2, 2)
    assert models.loc["s2"].laterality_index == -1.0
    assert models.loc["s3"].success_rate == 0.5 and not models.loc["s3"].successful_model


def test_condition_summary(episodes):
    cond = condition_summary(episodes).set_index("embodiment")
    nine = cond.loc["body9_act9"]
    assert nine.n_models == 2 and nine.share_successful_models == 1.0
    assert nine.mean_abs_laterality == 1.0 and nine.share_abs_laterality_one == 1.0
    assert nine.share_one_movement_pattern == 0.5
    assert nine.duration_s_n == 5
    assert nine.v_TR_mean == pytest.approx(6.0)
    six = cond.loc["body6_act6"]
    assert six.n_models == 1 and six.share_successful_models == 0.0


def test_pattern_distribution(episodes):
    dist = pattern_distribution(episodes, "movement", by=["embodiment"])
    nine = dist[dist.embodiment == "body9_act9"].set_index("pattern")
    assert list(nine.index) == ["A", "B", "C", "D", "E", "F", "other", "undetermined"]
    assert nine.loc["C", "count"] == 2 and nine.loc["C", "share"] == 0.5
    assert (nine["kind"] == "movement").all()
    dropped = pattern_distribution(episodes, "movement", drop_other=True)
    assert "other" not in set(dropped.pattern)
    assert dropped["share"].sum() == pytest.approx(1.0)


def test_pattern_counts_rejects_unknown_labels():
    with pytest.raises(ValueError, match="'Z'"):
        pattern_counts(["A", "Z"], "movement")
    with pytest.raises(ValueError, match="kind"):
        pattern_counts(["A"], "posture")


def test_jsd_table_reproduces_the_authors_numbers():
    # MIMo 9-month "adapted" support counts of the authors (docs/reference.md#authors-figure-data);
    # their JSD against K16 older was 0.146 in nats.
    counts = {"TS": 168, "IA": 56, "IAb": 0, "IL": 8, "ILb": 58, "NS": 42}
    labels = [p for p, n in counts.items() for _ in range(n)]
    frame = pd.DataFrame({"support": labels, "movement": "A", "included": True})
    table = jsd_table(frame, base=np.e).set_index(["kind", "study", "infant_group"])
    assert table.loc[("support", "K16", "older"), "jsd"] == pytest.approx(0.146, abs=5e-4)
    assert table.loc[("support", "K21", "older"), "jsd"] == pytest.approx(0.126, abs=5e-4)
    assert (table["base"] == np.e).all()
    assert table.loc[("support", "K16", "older"), "n_model"] == 332


def test_jsd_table_base_two_and_missing_rolls(episodes):
    table = jsd_table(episodes, by=["embodiment"])
    assert (table["base"] == 2.0).all()
    assert table["jsd"].dropna().between(0, 1).all()
    # The 6-month group only has an "other" movement: nothing to compare in A-F.
    six = table[(table.embodiment == "body6_act6") & (table.kind == "movement")]
    assert six["jsd"].isna().all() and (six["n_model"] == 0).all()
    identical = pd.DataFrame({
        "included": True, "movement": "A",
        "support": [p for p, v in real_infant_distribution("K21", "older", "support").items()
                    for _ in range(int(round(v * 10)))],
    })
    k21 = jsd_table(identical).set_index(["kind", "study"]).loc[("support", "K21"), "jsd"]
    assert k21 == pytest.approx(0.0, abs=1e-6)


def test_missing_grouping_column_raises(episodes):
    with pytest.raises(ValueError, match="grouping columns"):
        model_summary(episodes, by=["seed"])


def test_jsd_table_has_intervals_and_flags_few_rolls(episodes):
    table = jsd_table(episodes, by=("embodiment",))
    for col in ("jsd_low", "jsd_high", "few_rolls"):
        assert col in table
    assert table["few_rolls"].all()  # a handful of rolls per embodiment
    ok = table.dropna(subset=["jsd"])
    assert (ok["jsd_low"] <= ok["jsd_high"]).all()


def test_reference_counts_are_the_ones_implied_by_n():
    from infantroll.analysis.reference import real_infant_distribution
    from infantroll.analysis.summaries import reference_counts

    support = reference_counts(real_infant_distribution("K16", "younger", "support"), 86)
    assert support.tolist() == [54, 28, 0, 1, 0, 3, 0]
    movement = reference_counts(real_infant_distribution("K21", "older", "movement"), 129)
    assert movement.tolist() == [11, 20, 18, 17, 8, 8, 47]  # the rest: K21's "other"


def test_timing_tuples_shares_and_cross_check():
    from infantroll.analysis.pipeline import episode_table
    from infantroll.analysis.summaries import (
        timing_cross_check,
        timing_shares,
        timing_tuples,
    )
    from infantroll.analysis.synthetic import synthetic_evaluation

    table = episode_table(synthetic_evaluation(["B", "B", "A"]), embodiment="body9_act9")
    tuples = timing_tuples(table)
    assert tuples["stationary/stationary/synchronous/following"]["count"] == 2
    assert tuples["stationary/stationary/synchronous/synchronous"]["share"] == pytest.approx(1 / 3)
    code = timing_tuples(table, swap=True)
    assert code["stationary/stationary/synchronous/leading"]["count"] == 2
    shares = timing_shares(table)
    assert shares["CL"]["following"] == pytest.approx(2 / 3)
    assert shares["IA"]["stationary"] == 1.0
    assert set(shares["CA"]) == {"stationary", "leading", "synchronous", "following",
                                 "undetermined"}
    cross = timing_cross_check(table, window_s=0.083).set_index("limb")
    assert cross.loc["CA", "n_fit"] == 3 and cross.loc["IA", "n_stationary"] == 3
    assert cross.loc["CL", "agreement"] == 1.0
