import numpy as np
import pandas as pd

from infantroll.analysis.conditions import infant_groups
from infantroll.report import claims, measures, reproduction


def _with_movements(tables, movements):
    """``tables`` with every pattern roll of model ``run`` given ``movements[run]`` in turn."""
    ep = tables["episodes"].copy()
    for run, labels in movements.items():
        idx = ep.index[(ep["run"] == run) & ep["matched"] & ep["included"].astype(bool)]
        ep.loc[idx, "movement"] = [labels[i % len(labels)] for i in range(len(idx))]
    return dict(tables, episodes=ep)


def _pattern_models(tables):
    rolls = measures.pattern_rolls(tables, "deterministic")
    groups = set(infant_groups(tables["conditions"]).values())
    runs = measures.main_runs(tables)
    return sorted(set(rolls["run"]) & set(runs.loc[runs["condition"].isin(groups), "run"]))


def test_other_and_undetermined_are_no_patterns(tables):
    models = _pattern_models(tables)
    assert len(models) >= 4
    # One model only A, one A and B, the rest only other/undetermined.
    movements = {m: ["other", "undetermined"] for m in models}
    movements[models[0]] = ["A"]
    movements[models[1]] = ["A", "B", "other"]
    u = measures.unique_patterns(_with_movements(tables, movements), "movement", "deterministic")
    assert u is not None and (u.k, u.n) == (1, len(models))
    assert u.none_named == len(models) - 2
    assert int(u.named[models[1]]) == 2
    # Counting the labels instead: the "other/undetermined" models show two labels each.
    assert int(u.labels[models[2]]) == 2 and int((u.labels == 1).sum()) == 1


def test_the_two_tables_print_one_verdict(tables):
    models = _pattern_models(tables)
    # Every model one A-F pattern: the share is 100 %, far above 20 %.
    t = _with_movements(tables, {m: ["C", "other"] for m in models})
    rows = [r for r in reproduction.unique_pattern_rows(t)
            if "unique movement pattern" in r.finding]
    found = claims.few_single_pattern(t)
    assert {r.verdict for r in rows} == {found.verdict} == {"not reproduced"}


def test_laterality_counts_each_action_mode(tables):
    ep = tables["episodes"].copy()
    rolled = ep.index[ep["matched"] & ep["success"].astype(bool)
                      & ep["direction"].isin(["left", "right"])]
    ep.loc[rolled, "direction"] = "left"
    one_sided = dict(tables, episodes=ep)
    lat = measures.laterality(one_sided, "deterministic")
    assert lat is not None and lat.k == lat.n and lat.verdict == "consistent"
    # One roll of one model to the other side: that model's |LI| < 1, and 100 % lies
    # outside the Wilson interval of (n - 1)/n.
    ep.loc[rolled[0], "direction"] = "right"
    lat = measures.laterality(dict(tables, episodes=ep), "deterministic")
    assert lat is not None and lat.k == lat.n - 1 and lat.verdict == "not reproduced"
    assert measures.laterality(dict(tables, episodes=ep), "sampled") is None  # none sampled


def test_velocity_trend_uses_every_rolling_age(tables):
    ep = tables["episodes"].copy()
    # TR velocity = age / 2 exactly: a rising trend, slope 0.5 per month.
    ep["v_TR"] = ep["train_body_age"] / 2 + np.where(ep["episode"] % 2, 0.01, -0.01)
    t = measures.velocity_trend(dict(tables, episodes=ep), "deterministic")
    assert t.trend is not None and t.trend.ages == tuple(sorted(t.per_age.index))
    assert len(t.trend.ages) == pd.Series(measures.pattern_rolls(
        dict(tables, episodes=ep), "deterministic")["train_body_age"]).nunique()
    assert abs(t.trend.slope - 0.5) < 1e-3 and t.verdict == "consistent"
    # Flat: the interval holds zero.
    ep["v_TR"] = 5.0 + np.random.default_rng(0).normal(0, 1, len(ep))
    assert measures.velocity_trend(dict(tables, episodes=ep), "deterministic").verdict \
        == "undecided"
