import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.report.reproduction import (
    bootstrap_models,
    duration_rows,
    grid_effects,
    grid_row,
    success_rows,
    velocity_rows,
    wilson,
    write_reproduction,
)


def hand_wilson(k, n, z=1.959963984540054):
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def test_wilson_interval_of_3_of_8_is_the_textbook_one():
    low, high = wilson(3, 8)
    want = hand_wilson(3, 8)
    assert low == pytest.approx(want[0], abs=1e-12) and high == pytest.approx(want[1], abs=1e-12)
    assert (round(low, 4), round(high, 4)) == (0.1368, 0.6943)
    assert all(math.isnan(x) for x in wilson(0, 0))


def _runs(age, successful, n):
    return pd.DataFrame({"run": [f"age{age}_seed{i}" for i in range(n)],
                         "condition": f"age{age}", "role": "main", "switches": "",
                         "status": "done", "seed": range(n), "train_body_age": float(age),
                         "train_actuation_age": float(age),
                         "successful_model": [i < successful for i in range(n)]})


def test_success_row_states_the_share_and_its_wilson_interval():
    (row,) = success_rows({"runs": _runs(1, 3, 8)})
    assert row.ours == "3/8 (38 %); first 4 seeds 3/4" and row.interval == "14 %-69 %"
    assert row.verdict == "consistent"  # the paper: a fraction of 1-month models roll
    (none,) = success_rows({"runs": _runs(1, 0, 8)})
    # 0/8: the interval 0-32 % still holds small fractions, so nothing is decided.
    assert none.verdict == "undecided" and none.interval == "0 %-32 %"


def _episodes(rolls_per_model):
    """Successful matched episodes: side-lying at 0.5 s, full roll at 0.7 s + 10 ms * i."""
    rows = [{"run": run, "episode": i, "actions": "deterministic", "matched": True,
             "success_set": True, "pattern_set": False, "success": True,
             "t_side_lying": 0.5, "t_success": 0.7 + 0.01 * i}
            for run, n in rolls_per_model.items() for i in range(n)]
    return pd.DataFrame(rows, columns=["run", "episode", "actions", "matched",
                                       "success_set", "pattern_set", "success",
                                       "t_side_lying", "t_success"])


def test_durations_of_one_rolling_model_get_no_interval_over_models():
    runs = _runs(1, 1, 8)
    (row,) = duration_rows({"runs": runs, "episodes": _episodes({"age1_seed0": 3})})
    assert "3 rolls of 1 model" in row.ours and "min 700 ms" in row.ours
    assert row.interval.count("none over models (one model rolled)") == 2
    (row,) = duration_rows({"runs": runs, "episodes": _episodes({"age1_seed0": 3,
                                                                 "age1_seed1": 2})})
    assert "5 rolls of 2 models" in row.ours and "none over models" not in row.interval


def test_velocities_of_one_rolling_model_get_no_interval_over_models():
    def pattern(rolls):
        return pd.DataFrame([{"run": run, "episode": i, "matched": True, "pattern_set": True,
                              "included": True, "actions": "sampled", "v_TR": v, "v_CA": v,
                              "v_CL": v}
                             for run, vs in rolls.items() for i, v in enumerate(vs)])

    runs = _runs(6, 1, 4)
    (row,) = velocity_rows({"runs": runs, "episodes": pattern({"age6_seed0": [5.0, 6.0]})})
    assert row.ours.startswith("TR 5.50 (-0.26)")
    assert row.interval.count("none over models (one model rolled)") == 3
    assert row.verdict == "TR undecided, CA undecided, CL undecided"
    (row,) = velocity_rows({"runs": runs, "episodes": pattern({"age6_seed0": [5.0, 6.0],
                                                               "age6_seed1": [5.5]})})
    # Both models' rolls average 5.5: the interval is 5.5, the paper's means lie outside.
    assert "none over models" not in row.interval
    assert row.verdict.startswith("TR not reproduced, CA not reproduced")


def _grid(models, success):
    rows = []
    for m in models:
        for body in (1.0, 3.0, 6.0, 9.0):
            for act in (1.0, 3.0, 6.0, 9.0):
                rows.append({"run": m, "body_age": body, "actuation_age": act,
                             "success_rate": success(m, body, act)})
    return pd.DataFrame(rows)


def test_grid_statistic_is_actuation_minus_body_effect_with_a_model_bootstrap():
    models = [f"age9_seed{i}" for i in range(6)]
    # Success rises with actuation age only: effect 8/9, body effect 0.
    grid = _grid(models, lambda m, b, a: a / 9.0)
    effects = grid_effects(grid)
    assert np.allclose(effects["actuation_effect"], 8 / 9)
    assert np.allclose(effects["body_effect"], 0.0)
    row = grid_row({"grid": grid, "runs": _runs(9, 6, 6)})
    assert row.ours.startswith("+0.89") and row.interval == "+0.89 to +0.89"
    assert row.verdict == "consistent"
    # Body size only: the statistic is negative and the claim is not reproduced.
    body_only = grid_row({"grid": _grid(models, lambda m, b, a: b / 9.0 - 0.01 * int(m[-1])),
                          "runs": _runs(9, 6, 6)})
    assert body_only.verdict == "not reproduced"


def test_model_bootstrap_resamples_models():
    values = np.array([0.0, 1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 1.0])
    low, high = bootstrap_models(len(values), lambda idx: float(values[idx].mean()))
    assert 0.1 < low < 0.5 < high < 0.9
    assert bootstrap_models(1, lambda idx: 2.0) == (2.0, 2.0)


def test_model_bootstrap_leaves_out_resamples_without_data():
    # Only models 0 and 1 have data (values 1 and 3): a resample of the other six alone
    # has none. The interval is then the one of the resamples with data, inside [1, 3].
    data = [np.array([1.0]), np.array([3.0])] + [np.array([])] * 6

    def pooled_mean(idx):
        chosen = [data[i] for i in idx if len(data[i])]
        return float(np.concatenate(chosen).mean()) if chosen else float("nan")

    low, high = bootstrap_models(len(data), pooled_mean)
    assert 1.0 <= low < 2.0 < high <= 3.0
    # A statistic with no data in most resamples: no interval.
    assert all(np.isnan(bootstrap_models(30, lambda idx: 1.0 if idx[0] == 0 else np.nan)))


def test_the_document_regenerates_from_a_results_folder(synthetic_exp, tmp_path):
    out = tmp_path / "reproduction.md"
    md = write_reproduction(synthetic_exp, out).read_text()
    assert f"`infantroll report {synthetic_exp} --markdown {out}`" in md.splitlines()[2]
    for text in ("successful models (>= 75 %", "time to side-lying / full roll, 9 mo",
                 "normalised velocity (1/s; ours minus paper in brackets), 6 mo (",
                 "actuation age vs body age",
                 "JSD support, MIMo 9 mo vs K16 older", "bits", "exactly one unique movement",
                 "absolute laterality index 1", "The paper's qualitative claims", "## Cost"):
        assert text in md, text
    again = CliRunner().invoke(app, ["report", str(synthetic_exp), "--markdown", str(out)])
    assert again.exit_code == 0, again.output
    assert out.read_text() == md  # the command at its top regenerates it


def test_the_document_names_fig6_rule_and_prints_both_rows(seed1_wins, seed1_wins_rule_none):
    from infantroll.experiments.synthetic import synthetic_spec
    from infantroll.report.reproduction import reproduction_document

    spec = synthetic_spec(seeds=2, ages=(6, 9))  # the rule is the default
    text = reproduction_document(spec, seed1_wins, milestones=False).markdown()
    evaluation = next(line for line in text.splitlines() if line.startswith("- evaluation"))
    assert evaluation.endswith("with 60 episodes (fixed in advance); Fig. 6's verdict model "
                               "by the rule lowest_successful_seed (the lowest seed "
                               "successful at the trained embodiment): age9_seed1, from its "
                               "pattern episodes")
    rows = [line for line in text.splitlines() if line.startswith("| 6a |")]
    assert len(rows) == 2 and "age9_seed1's 20 pattern episodes" in rows[0]
    assert "(the seed fixed in advance)" in rows[1] and rows[1].endswith("| - |")
    none = replace(spec, evaluation=replace(spec.evaluation, single_model_rule="none"))
    plain = reproduction_document(none, seed1_wins_rule_none, milestones=False).markdown()
    assert "Fig. 6's verdict model" not in plain
    assert sum(line.startswith("| 6a |") for line in plain.splitlines()) == 1
