import numpy as np
import pytest

from infantroll.experiments.presets import reproduction_sweep_values
from infantroll.experiments.spec import spec_from_dict
from infantroll.experiments.synthetic import synthetic_tables, write_synthetic_results
from infantroll.report.document import Document
from infantroll.report.intervals import wilson
from infantroll.report.sweep import SWEEP_FOLDER, sweep_beside, sweep_rows, sweep_section

BUDGET = 1_000_000


@pytest.fixture(scope="module")
def sweep_spec():
    return spec_from_dict({**reproduction_sweep_values(), "seeds": [0, 1, 2]})


@pytest.fixture(scope="module")
def sweep_tables(sweep_spec):
    return synthetic_tables(sweep_spec, seed=3)


def test_every_swept_value_gets_a_row_with_its_models(sweep_tables):
    rows = sweep_rows(sweep_tables, BUDGET)
    # Five alphas and five learning rates; the selected point is in both lists.
    assert [r[0] for r in rows].count("alpha") == 5
    assert [r[0] for r in rows].count("learning rate") == 5
    assert sum("(selected)" in r[1] for r in rows) == 2
    assert all(r[2].startswith(tuple(f"{k}/3 " for k in range(4))) for r in rows)


def test_a_row_is_the_wilson_share_and_the_median_time_with_never_as_the_budget(
        sweep_tables):
    runs = sweep_tables["runs"].copy()
    condition = "age9_alpha0.04"
    of = runs["condition"] == condition
    # A known answer: one model successful, one reached 70 % at 300k, two never did.
    runs.loc[of, "successful_model"] = [True, False, False]
    runs.loc[of, "first_70_timestep"] = [300_000.0, np.nan, np.nan]
    tables = {**sweep_tables, "runs": runs}
    row = next(r for r in sweep_rows(tables, BUDGET) if r[:2] == ("alpha", "0.04"))
    low, high = wilson(1, 3)
    assert row[2] == "1/3 = 33 %"
    assert row[3] == f"{100 * low:.0f} %-{100 * high:.0f} %"
    # Median of 300k, 1000k, 1000k: the budget, a lower bound; one of three reached.
    assert row[4] == "1000k (1/3 reached)"


def test_the_sweep_beside_the_reproduction_is_read_and_shown_with_its_claims(tmp_path):
    main = tmp_path / "reproduction"
    assert sweep_beside(main) is None  # the document then says the sweep is not covered
    spec = spec_from_dict({**reproduction_sweep_values(), "seeds": [0]})
    write_synthetic_results(tmp_path / SWEEP_FOLDER, spec)
    found = sweep_beside(main)
    assert found is not None and found[0].to_dict() == spec.to_dict()
    assert len(found[1]["runs"]) == 9 and found[2].endswith(f"{SWEEP_FOLDER}/")
    doc = Document("t")
    sweep_section(doc, *found)
    md = doc.markdown()
    assert "## Fig. 7: the hyperparameter sweep" in md
    assert "alpha = 0.02 is the highest value with > 90 % successful models" in md
    assert "| learning rate | 0.001 |" in md and "| alpha | 0.02 (selected) |" in md


def test_a_partial_sweep_says_how_much_is_done_and_names_the_values_not_run(tmp_path):
    spec = spec_from_dict({**reproduction_sweep_values(), "seeds": [0, 1]})
    tables = synthetic_tables(spec, seed=3)
    runs = tables["runs"].copy()
    # Half the sweep done: alpha 0.06 and 0.08 not started, alpha 0.04 at one of two seeds.
    # runs.csv lists the runs not done yet too, without results, as "missing".
    keep = ~runs["condition"].isin(["age9_alpha0.06", "age9_alpha0.08"]) & ~(
        (runs["condition"] == "age9_alpha0.04") & (runs["seed"] == 1))
    runs.loc[~keep, "status"] = "missing"
    runs["successful_model"] = runs["successful_model"].astype(object)
    runs.loc[~keep, ["successful_model", "first_70_timestep"]] = float("nan")
    partial = {**tables, "runs": runs}
    planned = {c.name: len(c.seeds) for c in spec.all_conditions()}
    rows = {r[1]: r for r in sweep_rows(partial, BUDGET, planned) if r[0] == "alpha"}
    assert rows["0.06"][2] == "none of 2 planned run yet" and rows["0.06"][3] == "n/a"
    assert rows["0.04"][2].endswith("(1 of 2 planned)")
    assert "planned" not in rows["0.01"][2]
    doc = Document("t")
    sweep_section(doc, spec, partial, "results/reproduction_sweep/")
    md = doc.markdown()
    assert f"**Incomplete: {int(keep.sum())} of the {spec.n_runs} planned runs" in md
    assert "| alpha | 0.08 | none of 2 planned run yet |" in md
