"""kill -9 of a pool worker while it writes a checkpoint: the job is retried, resumes from
the checkpoint before, and the study's results equal an uninterrupted one's bit for bit."""

import pandas as pd
import pytest

from infantroll.atomic import FAULT_ENV, FAULT_ONCE_ENV
from infantroll.experiments import run_experiment
from infantroll.experiments.jobs import expand_jobs, read_state
from infantroll.experiments.spec import spec_from_dict
from infantroll.train.provenance import read_meta

from .conftest import RUNS, VALUES, quiet, result_files


@pytest.mark.slow
def test_a_worker_killed_mid_checkpoint_is_resumed_and_counted_once(baseline, tmp_path,
                                                                     monkeypatch):
    monkeypatch.setenv(FAULT_ENV, "kill:age9_seed0/checkpoints/step_000000256.state.npz")
    monkeypatch.setenv(FAULT_ONCE_ENV, str(tmp_path / "fired"))
    spec = spec_from_dict(VALUES)
    exp = run_experiment(spec, tmp_path / "exp", backend="local", workers=2, console=quiet())
    assert (tmp_path / "fired").is_file()  # the fault did strike
    killed = next(j for j in expand_jobs(spec, exp) if j.job_id == "age9_seed0")
    history = read_state(killed)["history"]
    assert history[-1]["status"] == "done" and history[-1]["train_mode"] == "resumed"
    resumed = read_meta(killed.run_dir)["resumed_at"]
    assert [(r["checkpoint"], r["exact"]) for r in resumed] == [("step_000000128.zip", True)]
    runs = pd.read_csv(exp / "results" / "runs.csv")
    assert sorted(runs["run"]) == list(RUNS) and set(runs["status"]) == {"done"}
    assert result_files(exp / "results") == result_files(baseline / "results")
    # The same command again: nothing to run, nothing counted twice.
    monkeypatch.delenv(FAULT_ENV)
    run_experiment(spec, exp, backend="local", workers=2, console=quiet())
    assert len(pd.read_csv(exp / "results" / "runs.csv")) == len(RUNS)
