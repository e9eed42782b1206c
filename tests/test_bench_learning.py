"""bench/learning.py's seed-by-seed verdicts, where unfinished runs are censored."""

import importlib.util
import math
from pathlib import Path

import pandas as pd

_PATH = Path(__file__).resolve().parents[1] / "bench" / "learning.py"
_SPEC = importlib.util.spec_from_file_location("bench_learning", _PATH)
learning = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(learning)


def test_first_reaching_and_the_median_count_a_miss_as_latest():
    progress = pd.DataFrame({"timesteps": [100, 200, 300], "recent_success": [0.1, 0.7, 0.9]})
    assert learning.first_reaching(progress, 0.7) == 200
    assert learning.first_reaching(progress, 0.95) is None
    assert learning.median_first([300, None, 100]) == 300
    assert math.isinf(learning.median_first([None, None, 100]))


def test_later_is_undecided_until_the_censored_run_has_got_as_far():
    assert learning.later((400, 1000), (300, 1000)) is True
    assert learning.later((300, 1000), (300, 1000)) is False  # a tie is "no later"
    assert learning.later((None, 1000), (600, 1000)) is True   # never, against 600k
    assert learning.later((None, 500), (600, 1000)) is None    # stopped before 600k
    assert learning.later((800, 1000), (None, 400)) is None    # reference stopped at 400k
    assert learning.later((300, 1000), (None, 400)) is False
    assert learning.later((None, 1000), (None, 1000)) is None


def test_sign_test_is_two_sided_over_the_decided_seeds():
    assert learning.sign_test(0, 0) == 1.0
    assert math.isclose(learning.sign_test(0, 10), 2 * 0.5 ** 10)
    assert math.isclose(learning.sign_test(4, 6), 0.75390625)


def test_logrank_against_a_hand_computed_two_run_case():
    # x reaches at 1, y at 2: at t=1 both at risk, E_x = 1/2, V = 1/4, so Z = 1 and a
    # two-sided p of 2 * (1 - Phi(1)) = 0.3173.
    assert math.isclose(learning.logrank_p([(1, 10)], [(2, 10)]), 0.3173105, rel_tol=1e-5)
    # A run that never got there is censored at its last step, still at risk at t=2.
    assert math.isclose(learning.logrank_p([(None, 10)], [(2, 10)]), 0.3173105, rel_tol=1e-5)
    same = [(300, 1000), (400, 1000), (None, 1000)]
    assert math.isclose(learning.logrank_p(same, same), 1.0)


def test_miss_interval_is_the_exact_binomial_one():
    assert learning._miss_interval(0, 10) == "0%-31%"
    assert learning._miss_interval(2, 10) == "3%-56%"


def test_fisher_against_a_hand_computed_table():
    # 2 of 15 against 0 of 15: with 2 misses among 30 runs, P(both in one setting) =
    # C(15,2)/C(30,2) = 105/435 for either setting, so the two-sided p is 210/435.
    assert math.isclose(learning.fisher_p(2, 15, 0, 15), 210 / 435)
    assert learning.fisher_p(0, 10, 0, 10) == 1.0


def test_reference_table_rows_and_the_shipped_paper_reference(tmp_path):
    table = tmp_path / "ref.csv"
    table.write_text("# a comment\nseed,first_70_timestep,last_timestep\n"
                     "0,339000,\n1,,800000\n2,,\n")
    assert learning.read_reference(table) == [(0, 339000, 339000), (1, None, 800000),
                                              (2, None, 1_000_000)]
    rows = learning.read_reference(_PATH.parent / "learning_paper_reference.csv")
    # docs/learning.md: 34 plain `paper` seeds, all reached 70 %, median 397k
    assert [seed for seed, _, _ in rows] == list(range(34))
    assert all(first is not None for _, first, _ in rows)
    assert learning.median_first([first for _, first, _ in rows]) == 397_000


def test_a_cohort_run_is_its_own_setting(capsys):
    from infantroll.train import TrainConfig

    config = TrainConfig()
    assert learning.setting(config) == "paper"
    assert learning.setting(config, cohort=True) == "paper (cohort)"
    progress = pd.DataFrame({"timesteps": [100_000, 200_000], "recent_success": [0.2, 0.8]})
    run = learning.Run(Path("x"), progress, config, {"cohort": {"size": 2}})
    learning.summary([run], 0.7, "paper", [(0, 150_000, 150_000)])
    out = capsys.readouterr().out
    assert "| paper (cohort) | 0: 200k |" in out and "| paper | 0: 150k |" in out
    assert "paper (cohort): no later than paper on 0 of 1 shared seeds; later on seeds [0]" in out


def test_eval_is_read_at_the_trained_embodiment_not_the_first_of_a_grid(tmp_path):
    import json

    from infantroll.train import TrainConfig

    for name, rolled in (("body1_act1", 0), ("body9_act9", 38)):
        (tmp_path / "eval" / name).mkdir(parents=True)
        (tmp_path / "eval" / name / "summary.json").write_text(
            json.dumps({"rolled": rolled, "episodes": 40}))
    assert learning._eval(tmp_path, TrainConfig()) == "38/40"
    assert learning._eval(tmp_path / "none", TrainConfig()) == "-"
