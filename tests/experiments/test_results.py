import hashlib
import json
import os
import shutil

import pandas as pd
import pytest
from rich.console import Console
from typer.testing import CliRunner

from infantroll.cli import app
from infantroll.experiments import load_tables, run_experiment
from infantroll.experiments import runner as runner_module
from infantroll.experiments.results import (
    RUNS_CSV_COLUMNS,
    ResultsMismatch,
    claim_results,
    folder_size,
    load_results,
    merge_results,
    stored_runs,
    update_results,
)
from infantroll.experiments.spec import spec_from_dict
from infantroll.experiments.synthetic import synthetic_spec, write_synthetic_results
from infantroll.report import write_report
from infantroll.report.claims import findings
from infantroll.train.progress import first_reaching

from .helpers import TINY_EVALUATION, tiny_values

DERIVED = ("runs", "conditions", "grid", "patterns", "jsd", "sweep")
#: A small synthetic study (two ages, a sweep, a single model) to split and merge.
SPEC = synthetic_spec(ages=(6, 9))


def quiet() -> Console:
    return Console(file=open(os.devnull, "w"), force_terminal=False)


# -- a real tiny study -----------------------------------------------------------------
@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    """Two tiny jobs run inline, recording what the results folder held at each update."""
    folder = tmp_path_factory.mktemp("tiny_results")
    # Both action modes and pattern episodes at 9 months only, as `reproduction` has.
    spec = spec_from_dict(tiny_values(evaluation={**TINY_EVALUATION, "actions": "both",
                                                  "pattern_ages": [9]}))
    seen: list[list[str]] = []
    real_update = runner_module.update_results

    def recording_update(results):
        seen.append(sorted(stored_runs(results)))
        return real_update(results)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(runner_module, "update_results", recording_update)
        exp = run_experiment(spec, folder / "exp", backend="inline", console=quiet())
    return exp, seen


@pytest.mark.slow  # trains and evaluates two tiny runs
def test_results_are_written_as_each_job_finishes(tiny_study):
    exp, seen = tiny_study
    # The runner's hook ran after each job: first one run, then both.
    assert seen == [["age3_seed0"], ["age3_seed0", "age9_seed0"]]
    results = exp / "results"
    runs = pd.read_csv(results / "runs.csv")
    assert tuple(runs.columns[:len(RUNS_CSV_COLUMNS)]) == RUNS_CSV_COLUMNS
    assert list(runs["run"]) == ["age3_seed0", "age9_seed0"]
    assert list(runs["body_age"]) == [3, 9] and set(runs["preset"]) == {"paper"}
    assert set(runs["status"]) == {"done"} and (runs["eval_episodes"] == 1).all()
    assert runs["wall_s"].gt(0).all() and runs["cpu_s"].gt(0).all()
    for run in ("age3_seed0", "age9_seed0"):
        saved = (exp / "runs" / run / "config.toml").read_text()
        assert (results / "runs" / run / "config.toml").read_text() == saved
    names = {p.name for p in results.rglob("*")}
    assert not names & {"model.zip", "trajectories.npz", "checkpoints"}
    assert folder_size(results) < 300_000


@pytest.mark.slow  # trains and evaluates two tiny runs
def test_report_renders_the_same_claims_without_the_run_folders(tiny_study, tmp_path):
    exp, _ = tiny_study
    copy = tmp_path / "exp"
    shutil.copytree(exp, copy)
    # The experiment's own tables come from the run folders; the results hold the rest.
    from_runs = findings(load_tables(copy))
    shutil.rmtree(copy / "runs")
    shutil.rmtree(copy / "tables")
    _, tables = load_results(copy / "results")
    assert findings(tables) == from_runs
    out = write_report(copy / "results")
    md = (out / "report.md").read_text()
    assert out == copy / "results" / "report"
    for finding in from_runs:
        assert finding.ours.replace("|", "\\|") in md


@pytest.mark.slow  # trains and evaluates two tiny runs
def test_the_reproduction_document_renders_from_real_tiny_results(tiny_study, tmp_path):
    from infantroll.report.reproduction import write_reproduction

    exp, _ = tiny_study
    _, tables = load_results(exp / "results")
    ep = tables["episodes"]
    nine = ep[(ep["run"] == "age9_seed0") & ep["matched"]]
    assert sorted(nine["actions"].unique()) == ["deterministic", "sampled"]
    assert not ep[(ep["run"] == "age3_seed0") & (ep["actions"] == "sampled")].size
    md = write_reproduction(exp / "results", tmp_path / "r.md").read_text()
    assert "--markdown" in md and "successful models (>= 75 %" in md
    assert "strength milestones of the body model, 3 mo" in md


def test_runs_csv_first_70_timestep_is_the_bench_function(whole):
    _, tables = load_results(whole)
    runs = pd.read_csv(whole / "runs.csv").set_index("run")
    for run, curve in tables["learning_curves"].groupby("run"):
        first = first_reaching(curve)
        got = runs.loc[run, "first_70_timestep"]
        assert (pd.isna(got) and first is None) or got == first
    assert runs["first_70_timestep"].notna().any() and runs["first_70_timestep"].isna().any()


# -- merging ---------------------------------------------------------------------------
def _with_seeds(spec, seeds):
    values = spec.to_dict()
    values["seeds"] = list(seeds)
    for c in values["conditions"]:
        c["seeds"] = list(seeds)
    values["sweep"]["seeds"] = list(seeds)
    return spec_from_dict(values)


def _half(whole, folder, seeds):
    shutil.copytree(whole, folder)
    spec = SPEC
    (folder / "experiment.toml").write_text(_with_seeds(spec, seeds).to_toml())
    for stored in stored_runs(folder).values():
        if stored.meta["seed"] not in seeds:
            shutil.rmtree(stored.path)  # its summary CSVs go stale: merge does not read them
    return folder


@pytest.fixture(scope="module")
def whole(tmp_path_factory):
    return write_synthetic_results(tmp_path_factory.mktemp("whole") / "res", SPEC, seed=3)


def test_two_halves_merge_into_the_tables_of_the_whole_study(whole, tmp_path):
    a = _half(whole, tmp_path / "a", [0, 1])
    b = _half(whole, tmp_path / "b", [0, 2])  # seed 0 in both: kept once
    assert len(stored_runs(a)) + len(stored_runs(b)) > len(stored_runs(whole))
    merged = merge_results(a, b, tmp_path / "c")
    assert sorted(stored_runs(merged)) == sorted(stored_runs(whole))
    for name in ("runs.csv", "grid.csv", "conditions.csv", "experiment.toml"):
        assert (merged / name).read_text() == (whole / name).read_text(), name
    _, got = load_results(merged)
    _, want = load_results(whole)
    for name in DERIVED:
        pd.testing.assert_frame_equal(got[name], want[name], check_exact=True)


def test_merging_into_one_of_the_halves(whole, tmp_path):
    a = _half(whole, tmp_path / "a", [0, 1])
    b = _half(whole, tmp_path / "b", [0, 2])
    merge_results(a, b, a)
    assert (a / "runs.csv").read_text() == (whole / "runs.csv").read_text()


def _one_line_refusal(a, b, out, match):
    with pytest.raises(ResultsMismatch, match=match) as info:
        merge_results(a, b, out)
    assert "\n" not in str(info.value)


def test_incompatible_merges_are_refused_in_one_line(whole, tmp_path):
    a = _half(whole, tmp_path / "a", [0])
    other = tmp_path / "other"
    shutil.copytree(a, other)
    values = SPEC.to_dict()
    values["total_timesteps"] = 40_960
    (other / "experiment.toml").write_text(spec_from_dict(values).to_toml())
    _one_line_refusal(a, other, tmp_path / "c1", r"specs differ in \['total_timesteps'\]")

    fast = tmp_path / "fast"
    shutil.copytree(a, fast)
    values = SPEC.to_dict()
    values["preset"] = "fast"
    for c in values["conditions"]:
        c["preset"] = "fast"
    del values["sweep"]  # its lr values are named after the paper preset's
    (fast / "experiment.toml").write_text(spec_from_dict(values).to_toml())
    _one_line_refusal(a, fast, tmp_path / "c2", "presets differ")

    versions = tmp_path / "versions"
    shutil.copytree(a, versions)
    held = json.loads((versions / "versions.json").read_text())
    held["versions"]["torch"] = "0.0.1"
    (versions / "versions.json").write_text(json.dumps(held))
    _one_line_refusal(a, versions, tmp_path / "c3", "versions differ .*torch")

    conflict = tmp_path / "conflict"
    shutil.copytree(a, conflict)
    path = conflict / "runs" / "age9_seed0" / "episodes.parquet"
    episodes = pd.read_parquet(path)
    episodes.loc[0, "success"] = not episodes.loc[0, "success"]
    episodes.to_parquet(path, index=False)
    # Altered behind run.json's back: refused as damaged, naming the file.
    _one_line_refusal(a, conflict, tmp_path / "c4", "episodes.parquet differs from the sha256")
    # Another valid result of the same run (its hash recorded): a conflicting duplicate.
    meta = json.loads((path.parent / "run.json").read_text())
    meta["sha256"]["episodes.parquet"] = hashlib.sha256(path.read_bytes()).hexdigest()
    (path.parent / "run.json").write_text(json.dumps(meta))
    _one_line_refusal(a, conflict, tmp_path / "c4", "run age9_seed0 is in both")

    busy = tmp_path / "busy"
    busy.mkdir()
    (busy / "x").write_text("")
    _one_line_refusal(a, whole, busy, "is not empty")
    assert not (tmp_path / "c1").exists() and not (tmp_path / "c4").exists()


def test_merge_command_refuses_with_one_line(whole, tmp_path):
    a = _half(whole, tmp_path / "a", [0])
    b = tmp_path / "b"
    shutil.copytree(a, b)
    values = SPEC.to_dict()
    values["name"] = "another"
    (b / "experiment.toml").write_text(spec_from_dict(values).to_toml())
    result = CliRunner().invoke(app, ["experiment", "merge", str(a), str(b), "--out",
                                      str(tmp_path / "c")])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: cannot merge")
    ok = CliRunner().invoke(app, ["experiment", "merge", str(a), str(whole), "--out",
                                  str(tmp_path / "d")])
    assert ok.exit_code == 0, ok.output
    assert len(stored_runs(tmp_path / "d")) == len(stored_runs(whole))


def test_a_results_folder_takes_more_seeds_of_its_study_but_no_other_study(tmp_path):
    spec = spec_from_dict(tiny_values(seeds=[0]))
    claim_results(tmp_path, spec)
    wider = claim_results(tmp_path, spec_from_dict(tiny_values(seeds=[1, 2])))
    assert [c.seeds for c in wider.conditions] == [(0, 1, 2), (0, 1, 2)]
    with pytest.raises(ResultsMismatch, match="specs differ in"):
        claim_results(tmp_path, spec_from_dict(tiny_values(total_timesteps=512)))
    with pytest.raises(ResultsMismatch, match="other versions"):
        claim_results(tmp_path, spec, versions={"torch": "0.0.1"})
    update_results(tmp_path)  # no runs yet: every planned run is missing
    runs = pd.read_csv(tmp_path / "runs.csv")
    assert list(runs["status"]) == ["missing"] * 6


@pytest.mark.slow  # trains and evaluates two tiny runs
def test_an_experiment_folder_without_results_gets_them_from_its_run_folders(tiny_study,
                                                                              tmp_path):
    from infantroll.report.study import results_of

    exp, _ = tiny_study
    copy = tmp_path / "exp"
    shutil.copytree(exp, copy)
    shutil.rmtree(copy / "results")  # as made before results folders existed
    assert results_of(copy) == (copy / "results").resolve()
    assert ((copy / "results" / "runs.csv").read_text()
            == (exp / "results" / "runs.csv").read_text())


@pytest.mark.slow  # trains and evaluates two tiny runs (the fixture)
def test_a_new_experiment_folder_does_not_rerun_what_its_results_folder_holds(tiny_study,
                                                                             tmp_path):
    # Another machine, or a sitting whose run folders are gone: only the results remain.
    import io
    import json

    exp, _ = tiny_study
    results = tmp_path / "results"
    shutil.copytree(exp / "results", results)
    shutil.rmtree(results / "runs" / "age9_seed0")  # this one is to run again
    spec = spec_from_dict(tiny_values(evaluation={**TINY_EVALUATION, "actions": "both",
                                                  "pattern_ages": [9]}))
    out = io.StringIO()
    new = run_experiment(spec, tmp_path / "exp", backend="inline", results=results,
                         console=Console(file=out, width=300))
    assert "2 jobs, 1 already done (1 of them only in" in out.getvalue()
    assert "1 to run" in out.getvalue()
    assert not (new / "runs" / "age3_seed0").exists() and (new / "runs" / "age9_seed0").is_dir()
    status = json.loads((new / "status.json").read_text())
    assert status["in_results_only"] == ["age3_seed0"] and status["not_done"] == []
    runs = pd.read_csv(results / "runs.csv")
    assert set(runs["status"]) == {"done"} and len(runs) == 2


def test_a_results_folder_in_the_repository_is_not_ignored_by_git():
    # The root .gitignore keeps run folders (runs/) out; a study's results keep theirs.
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    if not (root / ".git").exists():
        pytest.skip("not a git checkout")
    for path in ("results/reproduction/runs/age9_seed0/run.json",
                 "results/other/runs.csv"):
        ignored = subprocess.run(["git", "check-ignore", "-q", path], cwd=root, check=False)
        assert ignored.returncode == 1, f"{path} is ignored by git"
    assert subprocess.run(["git", "check-ignore", "-q", "runs/x/model.zip"], cwd=root,
                          check=False).returncode == 0


def test_version_pairs_names_each_differing_package_once_sorted():
    from infantroll.experiments.versions import version_pairs

    a = {"torch": "2.13.0", "mujoco": "4.1.0", "infantroll": "0.1.0"}
    b = {"torch": "2.13.0", "mujoco": "4.2.0", "infantroll": "0.6.0", "numpy": "2.4.6"}
    assert version_pairs(a, b) == [("infantroll", "0.1.0", "0.6.0"),
                                   ("mujoco", "4.1.0", "4.2.0"), ("numpy", "-", "2.4.6")]
    assert version_pairs(a, a) == []
