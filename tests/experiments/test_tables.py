"""Fig. 6's rule in the tables: which model it picks and the rows it adds."""

from dataclasses import replace

import pandas as pd
import pytest

from infantroll.experiments.synthetic import synthetic_spec, synthetic_tables, with_success
from infantroll.experiments.tables import rule_model_flags, rule_model_run


def _spec(rule="lowest_successful_seed"):
    spec = synthetic_spec(seeds=2, ages=(6, 9))  # small: the rule needs two 9-month seeds
    return replace(spec, evaluation=replace(spec.evaluation, single_model_rule=rule))


def _runs(successful):
    """A runs table of the single model's condition (age9) with these flags, seed order."""
    return pd.DataFrame({"run": [f"age9_seed{i}" for i in range(len(successful))],
                         "condition": "age9", "seed": range(len(successful)),
                         "successful_model": successful})


def test_the_rule_picks_the_lowest_successful_seed():
    assert rule_model_run(_spec(), _runs([False, True, True])) == "age9_seed1"
    assert rule_model_run(_spec(), _runs([True, False, True])) == "age9_seed0"


def test_a_run_without_results_is_passed_over_not_counted_as_successful():
    assert rule_model_run(_spec(), _runs([None, float("nan"), True])) == "age9_seed2"


def test_other_conditions_do_not_count():
    runs = pd.concat([_runs([False, False]),
                      _runs([True]).assign(run="age6_seed0", condition="age6")])
    assert rule_model_run(_spec(), runs) is None


def test_no_successful_model_picks_none_and_flags_every_run_false():
    runs = _runs([False, False, False])
    assert rule_model_run(_spec(), runs) is None
    flags = rule_model_flags(_spec(), runs)
    assert flags.notna().all() and not flags.any()


def test_rule_none_picks_nothing_and_leaves_the_flags_missing():
    runs = _runs([False, True])
    assert rule_model_run(_spec("none"), runs) is None
    assert rule_model_flags(_spec("none"), runs).isna().all()
    assert list(rule_model_flags(_spec(), runs)) == [False, True]


SEED1_WINS = {"age9_seed0": False, "age9_seed1": True}


@pytest.fixture(scope="module")
def synthetic():
    return synthetic_tables(_spec(), seed=2)


@pytest.fixture(scope="module")
def seed1_wins(synthetic):
    return with_success(_spec(), synthetic, SEED1_WINS)


def test_seed0_failing_and_seed1_succeeding_puts_seed1_in_the_rule_scope(seed1_wins):
    tables = seed1_wins
    runs = tables["runs"].set_index("run")
    assert not runs.at["age9_seed0", "successful_model"]
    assert list(runs.index[runs["rule_model"].astype(bool)]) == ["age9_seed1"]
    patterns = tables["patterns"]
    rule = patterns[patterns["scope"] == "rule_model"]
    assert set(rule["group"]) == {"age9_seed1"}
    # The rule's rows are that model's pattern episodes, counted as the condition rows are.
    ep = tables["episodes"]
    mine = ep[ep["pattern_set"] & (ep["run"] == "age9_seed1") & ep["included"].astype(bool)]
    counts = rule.set_index(["kind", "pattern"])["count"]
    for kind in ("support", "movement"):
        want = mine[kind].value_counts()
        assert {p: int(counts[(kind, p)]) for p in want.index} == want.to_dict()
        assert counts[kind].sum() == len(mine)


def test_the_rule_changes_no_number_of_the_other_tables(synthetic, seed1_wins):
    """The fixed seed's rows and every other table are those of rule "none"."""
    ruled, plain = seed1_wins, with_success(_spec("none"), synthetic, SEED1_WINS)
    assert set(plain["patterns"]["scope"]) == {"condition", "single_model"}
    kept = ruled["patterns"][ruled["patterns"]["scope"] != "rule_model"]
    pd.testing.assert_frame_equal(kept.reset_index(drop=True), plain["patterns"])
    pd.testing.assert_frame_equal(ruled["runs"].drop(columns="rule_model"),
                                  plain["runs"].drop(columns="rule_model"))
    for name in ("episodes", "conditions", "grid", "jsd", "actuation"):
        pd.testing.assert_frame_equal(ruled[name], plain[name])


def test_every_model_failing_gives_no_rule_rows(synthetic):
    tables = with_success(_spec(), synthetic, {"age9_seed0": False, "age9_seed1": False})
    assert "rule_model" not in set(tables["patterns"]["scope"])
    assert not tables["runs"]["rule_model"].any()
