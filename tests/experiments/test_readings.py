"""write_readings and tools/readings.py: the reading files of an experiment's run folders."""

import importlib.util
import json
from pathlib import Path

import pandas as pd
import pytest

from infantroll.analysis.readings import READINGS
from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.experiments.readings import reading_runs, sittings, write_readings
from infantroll.rollouts.records import save_evaluation

TOOL = Path(__file__).resolve().parents[2] / "tools" / "readings.py"


def _experiment(root: Path) -> Path:
    for name, seed, age, specs in (("age9_seed16", 16, 9.0, ["B", "A", "D"]),
                                   ("age9_seed17", 17, 9.0, ["C", None]),
                                   ("age6_seed2", 2, 6.0, ["A"])):
        run = root / "runs" / name
        save_evaluation(run / "eval" / f"body{age:g}_act{age:g}",
                        synthetic_evaluation(specs, seed=seed), {})
        (run / "config.toml").write_text(
            f"seed = {seed}\n\n[env]\nbody_age = {age}\nactuation_age = {age}\n")
    # Still training: a config but no evaluation yet.
    (root / "runs" / "age9_seed18").mkdir()
    (root / "runs" / "age9_seed18" / "config.toml").write_text("seed = 18\n")
    (root / "runs" / "age3_seed0").mkdir()
    return root


def test_reading_runs_splits_readable_from_unfinished(tmp_path):
    runs, skipped = reading_runs(_experiment(tmp_path))
    assert [p.name for p in runs] == ["age6_seed2", "age9_seed16", "age9_seed17"]
    assert [p.name for p in skipped] == ["age9_seed18"]


def test_write_readings_files_and_coverage(tmp_path):
    exp = _experiment(tmp_path / "exp")
    runs, skipped = reading_runs(exp)
    out = write_readings(tmp_path / "results", runs, commit="abc123",
                         readings=("paper", "code", "crop_x2"), skipped=skipped)
    shares = pd.read_csv(out / "shares.csv")
    assert list(shares.columns[:6]) == ["reading", "age", "actions", "n_runs", "seeds",
                                        "n_rolls"]
    assert {"share_AF", "share_other", "share_undetermined", "n_A", "n_F",
            "n_undetermined_fits"} <= set(shares.columns)
    paper9 = shares[(shares["reading"] == "paper") & (shares["age"] == 9.0)].iloc[0]
    assert (paper9["n_rolls"], paper9["n_runs"], paper9["seeds"]) == (4, 2, "16-17")
    assert paper9["share_AF"] == 1.0
    reasons = pd.read_csv(out / "reasons.csv")
    assert list(reasons.columns) == ["reading", "age", "actions", "movement", "limb", "rule",
                                     "fit_reason", "count"]
    # B and D: their following CL is leading in the code's wording.
    code = reasons[reasons["reading"] == "code"]
    assert code[["limb", "rule", "count"]].values.tolist() == [
        ["CL", "leading in no A-F row", 2]]
    rolls = pd.read_csv(out / "rolls.csv", keep_default_na=False)
    assert len(rolls) == 5
    coverage = json.loads((out / "coverage.json").read_text())
    assert coverage["commit"] == "abc123"
    assert coverage["runs"] == ["age6_seed2", "age9_seed16", "age9_seed17"]
    assert coverage["skipped"] == ["age9_seed18"]
    assert coverage["readings"] == {"paper": {}, "code": {"timing_convention": "code"},
                                    "crop_x2": {"crop_scale": 2.0}}


def test_tool_writes_into_the_results_folder(tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("readings_tool", TOOL)
    assert spec is not None and spec.loader is not None
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    exp = _experiment(tmp_path / "exp")
    assert tool.main([str(exp), "--results", str(tmp_path / "res"),
                      "--runs", "age9_seed*", "--readings", "paper", "window_41.5ms"]) == 0
    shares = pd.read_csv(tmp_path / "res" / "readings" / "shares.csv")
    assert shares["reading"].unique().tolist() == ["paper", "window_41.5ms"]
    assert shares["age"].unique().tolist() == [9.0]
    assert "from 2 runs (1 not readable)" in capsys.readouterr().out
    assert tool.main([str(tmp_path / "empty")]) == 2
    assert set(READINGS) >= {"paper", "window_41.5ms"}


def _files(folder: Path) -> dict[str, str]:
    return {name: (folder / "readings" / name).read_text()
            for name in ("shares.csv", "reasons.csv", "rolls.csv")}


def test_runs_added_in_a_later_sitting_give_the_files_of_one_measurement(tmp_path):
    exp = _experiment(tmp_path / "exp")
    runs, _ = reading_runs(exp)
    readings = ("paper", "code", "authors_code")
    once = write_readings(tmp_path / "once", runs, commit="c1", readings=readings).parent
    # Two sittings: the 9-month runs first, the 6-month run added later.
    nine, six = [p for p in runs if "age9" in p.name], [p for p in runs if "age6" in p.name]
    later = tmp_path / "later"
    write_readings(later, nine, commit="c1", readings=readings,
                   skipped=[exp / "runs" / "age6_seed2"])
    write_readings(later, six, commit="c2", readings=readings, add=True)
    assert _files(later) == _files(once)
    coverage = json.loads((later / "readings" / "coverage.json").read_text())
    assert coverage["runs"] == ["age6_seed2", "age9_seed16", "age9_seed17"]
    assert coverage["seeds_by_age"] == {"6": "2", "9": "16-17"}
    assert coverage["skipped"] == []  # read now
    assert coverage["commit"] == "c2"
    assert coverage["earlier"] == [{"commit": "c1", "runs": ["age9_seed16", "age9_seed17"]}]
    assert sittings(coverage) == [("c1", ["age9_seed16", "age9_seed17"]), ("c2", ["age6_seed2"])]


def test_adding_a_run_read_before_or_other_readings_is_refused(tmp_path):
    exp = _experiment(tmp_path / "exp")
    runs, _ = reading_runs(exp)
    write_readings(tmp_path / "res", runs[:1], commit="c1", readings=("paper",))
    before = _files(tmp_path / "res")
    with pytest.raises(ValueError, match="already holds the readings of age6_seed2"):
        write_readings(tmp_path / "res", runs[:2], commit="c2", readings=("paper",),
                       add=True)
    with pytest.raises(ValueError, match="other readings or analysis settings"):
        write_readings(tmp_path / "res", runs[1:], commit="c2", readings=("code",),
                       add=True)
    assert _files(tmp_path / "res") == before  # nothing written
    # Without earlier readings, add simply writes them.
    write_readings(tmp_path / "new", runs, commit="c1", readings=("paper",), add=True)
    assert len(pd.read_csv(tmp_path / "new" / "readings" / "rolls.csv")) == 5
