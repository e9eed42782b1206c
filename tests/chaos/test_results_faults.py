"""The results folder under faults: a full disk or a killed driver while it syncs, a
damaged parquet, two drivers, and a merge with a side that resumed a run."""

import json
import os
import shutil
import subprocess
import sys

import pandas as pd
import pytest
from typer.testing import CliRunner

from infantroll.atomic import FAULT_ENV, FAULT_ONCE_ENV
from infantroll.cli import app
from infantroll.experiments.results import ResultsCorrupt, load_results, merge_results

from .conftest import RUNS, VALUES, result_files

pytestmark = pytest.mark.slow  # the session's baseline study trains two runs


def _spec(folder):
    import tomli_w

    path = folder / "chaos.toml"
    path.write_text(tomli_w.dumps(VALUES))
    return path


def _run(spec, exp):
    return CliRunner().invoke(app, ["experiment", "run", str(spec), "--out", str(exp),
                                    "--backend", "inline"])


def _counted(results):
    runs = pd.read_csv(results / "runs.csv")
    return sorted(runs["run"]), set(runs["status"])


def test_a_full_disk_in_the_results_sync_is_one_line_and_the_rerun_finishes(
        baseline, finished_copy, tmp_path, monkeypatch):
    shutil.rmtree(finished_copy / "results")
    spec = _spec(tmp_path)
    monkeypatch.setenv(FAULT_ENV, "enospc:/results/runs/")
    failed = _run(spec, finished_copy)
    assert failed.exit_code == 2
    errors = [line for line in failed.output.splitlines() if line.startswith("error:")]
    assert len(errors) == 1 and "No space left on device" in errors[0]
    assert "run the same command again" in errors[0]
    # No run is taken for a good one: none has its run.json, the file written last.
    assert not list((finished_copy / "results" / "runs").glob("*/run.json"))
    monkeypatch.delenv(FAULT_ENV)
    assert _run(spec, finished_copy).exit_code == 0
    assert _counted(finished_copy / "results") == (list(RUNS), {"done"})
    assert result_files(finished_copy / "results") == result_files(baseline / "results")


def test_a_driver_killed_mid_export_is_finished_by_the_same_command(
        baseline, finished_copy, tmp_path):
    shutil.rmtree(finished_copy / "results")
    cmd = [sys.executable, "-m", "infantroll", "experiment", "run", str(_spec(tmp_path)),
           "--out", str(finished_copy), "--backend", "inline"]
    env = {**os.environ, FAULT_ENV: "kill:/results/runs/age9", FAULT_ONCE_ENV:
           str(tmp_path / "fired")}
    assert subprocess.run(cmd, env=env, capture_output=True, check=False).returncode == -9
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    assert again.returncode == 0, again.stderr
    assert _counted(finished_copy / "results") == (list(RUNS), {"done"})
    assert result_files(finished_copy / "results") == result_files(baseline / "results")


def test_a_damaged_results_parquet_is_refused_then_re_exported(baseline, finished_copy,
                                                               tmp_path):
    path = finished_copy / "results" / "runs" / RUNS[0] / "episodes.parquet"
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ResultsCorrupt, match="episodes.parquet differs from the sha256"):
        load_results(finished_copy / "results")
    report = CliRunner().invoke(app, ["report", str(finished_copy / "results"), "--out",
                                      str(tmp_path / "report")])
    assert report.exit_code == 2 and len(report.output.strip().splitlines()) == 1
    # A folder exported before the hashes: the parquet's schema is the check.
    meta_path = path.parent / "run.json"
    meta = json.loads(meta_path.read_text())
    meta.pop("sha256")
    meta_path.write_text(json.dumps(meta))
    with pytest.raises(ResultsCorrupt, match="does not read"):
        load_results(finished_copy / "results")
    assert _run(_spec(tmp_path), finished_copy).exit_code == 0
    assert result_files(finished_copy / "results") == result_files(baseline / "results")


def test_a_merge_with_a_side_that_resumed_a_run_counts_it_once(baseline, tmp_path):
    resumed = tmp_path / "resumed"
    shutil.copytree(baseline / "results", resumed)
    meta_path = resumed / "runs" / RUNS[0] / "run.json"
    meta = json.loads(meta_path.read_text())
    meta.update(attempts=2, host="elsewhere", total_s=meta["total_s"] * 2)  # costs only
    meta_path.write_text(json.dumps(meta))
    merged = merge_results(baseline / "results", resumed, tmp_path / "merged")
    assert _counted(merged) == (list(RUNS), {"done"})
    assert result_files(merged) == result_files(baseline / "results")
