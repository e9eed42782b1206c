import io
import json
import os
import signal
import subprocess
import sys
import time

import pandas as pd
import pytest
from rich.console import Console

from infantroll.experiments import RESULT_TABLES, ExperimentFailed, load_tables, run_experiment
from infantroll.experiments.cohorts import plan_cohorts
from infantroll.experiments.jobs import Job, JobResult, expand_jobs, read_state, write_state
from infantroll.experiments.progress import ProgressView
from infantroll.experiments.runner import (
    check_no_orphans,
    claim_folder,
    schedule,
    training_first,
)
from infantroll.experiments.spec import spec_from_dict
from infantroll.report import write_report
from infantroll.runfolder import RunError
from infantroll.train.provenance import read_meta

from .helpers import TINY_EVALUATION, fake_run_folder, shrunk_quick, tiny_values, write_spec

QUICK_JOBS = ["age3_seed0", "age9_seed0", "age9_alpha0.04_seed0", "age9_lr0.001_seed0"]


def quiet() -> Console:
    return Console(file=open(os.devnull, "w"), force_terminal=False)


@pytest.fixture(scope="module")
def local_quick(tmp_path_factory):
    """The quick preset, shrunk, run once with the local process pool."""
    folder = tmp_path_factory.mktemp("local")
    spec = write_spec(folder / "quick.toml", shrunk_quick())
    return run_experiment(spec, folder / "exp", backend="local", workers=2, console=quiet())


@pytest.mark.slow
def test_quick_preset_runs_end_to_end_locally(local_quick):
    tables = load_tables(local_quick)
    runs = tables["runs"]
    assert list(runs["run"]) == QUICK_JOBS and set(runs["status"]) == {"done"}
    assert set(runs["role"]) == {"main", "sweep"}
    grid = tables["grid"]
    assert len(grid[grid["run"] == "age3_seed0"]) == 4  # 2 x 2 embodiments
    episodes = tables["episodes"]
    assert episodes["single_model"].sum() == 3 and episodes["pattern_set"].any()
    assert set(tables["sweep"]["parameter"]) == {"alpha", "lr"}
    assert not tables["learning_curves"].empty
    status = json.loads((local_quick / "status.json").read_text())
    assert status["done"] == 4 and status["failures"] == []
    assert (local_quick / "experiment.toml").is_file()


@pytest.mark.slow
def test_report_from_real_tables(local_quick):
    out = write_report(local_quick)
    for name in ("report.md", "report.html"):
        assert (out / name).stat().st_size > 1000
    pngs = sorted((out / "figures").glob("*.png"))
    # The nine paper figures plus the JSD intervals.
    assert len(pngs) == 10 and all(p.stat().st_size > 0 for p in pngs)
    md = (out / "report.md").read_text()
    assert "classified rolls" in md and "Timing tuples (IL, IA, CA, CL)" in md


@pytest.mark.slow
def test_rerun_skips_finished_jobs(local_quick):
    before = {j: read_state_file(local_quick, j) for j in QUICK_JOBS}
    run_experiment(local_quick / "experiment.toml", local_quick, backend="local",
                   console=quiet())
    after = {j: read_state_file(local_quick, j) for j in QUICK_JOBS}
    assert all(after[j]["history"] == before[j]["history"] for j in QUICK_JOBS)
    assert all(after[j]["finished"] == before[j]["finished"] for j in QUICK_JOBS)


def read_state_file(exp, job):
    return json.loads((exp / "jobs" / f"{job}.json").read_text())


@pytest.fixture(scope="module")
def ray_address(tmp_path_factory):
    """A real single-node Ray cluster (`ray start --head`), stopped after the module."""
    pytest.importorskip("ray")
    import secrets
    import socket

    folder = tmp_path_factory.mktemp("ray")
    token = folder / "token"
    token.write_text(secrets.token_hex(32))
    # Ray 2.5x+ needs an auth token on both sides; a private one keeps ~/.ray untouched.
    previous_token = os.environ.get("RAY_AUTH_TOKEN_PATH")
    os.environ["RAY_AUTH_TOKEN_PATH"] = str(token)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    log = open(folder / "ray.log", "w")
    head = subprocess.Popen(
        # This interpreter's Ray, not whichever `ray` is first on PATH: its workers
        # must import the infantroll under test.
        [sys.executable, "-m", "ray.scripts.scripts", "start", "--head", "--block",
         f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
         "--disable-usage-stats", f"--temp-dir={folder / 'tmp'}"],
        stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        _wait_for_head(f"127.0.0.1:{port}", head, folder / "ray.log")
        yield f"127.0.0.1:{port}"
    finally:
        _stop(head, log, previous_token)


def _wait_for_head(address, head, log_path, timeout=90.0):
    """Connect once as a driver (and disconnect): the head accepts jobs from then on."""
    import ray

    deadline = time.monotonic() + timeout
    while True:
        assert head.poll() is None, f"ray start failed: {log_path.read_text()[-2000:]}"
        try:
            ray.init(address=address, log_to_driver=False)
            ray.shutdown()
            return
        except Exception:
            assert time.monotonic() < deadline, "the Ray head did not come up"
            time.sleep(1.0)


def _stop(head, log, previous_token):
    os.killpg(head.pid, signal.SIGKILL)  # the whole process group of this cluster only
    head.wait()
    log.close()
    if previous_token is None:
        os.environ.pop("RAY_AUTH_TOKEN_PATH", None)
    else:
        os.environ["RAY_AUTH_TOKEN_PATH"] = previous_token


@pytest.mark.slow
def test_ray_backend_gives_the_same_tables_as_local(local_quick, ray_address, tmp_path):
    spec = write_spec(tmp_path / "quick.toml", shrunk_quick())
    exp = run_experiment(spec, tmp_path / "exp", backend="ray", address=ray_address,
                         console=quiet())
    ray_tables, local_tables = load_tables(exp), load_tables(local_quick)
    assert set(load_tables(exp)["jobs"]["status"]) == {"done"}
    for name in RESULT_TABLES:
        pd.testing.assert_frame_equal(ray_tables[name], local_tables[name], obj=name)


@pytest.mark.slow
def test_killed_runner_resumes_without_redoing_finished_jobs(tmp_path):
    spec = write_spec(tmp_path / "tiny.toml", tiny_values(ages=(3, 6, 9)))
    exp = tmp_path / "exp"
    cmd = [sys.executable, "-m", "infantroll", "experiment", "run", str(spec), "--out",
           str(exp), "--backend", "local", "--workers", "1"]
    runner = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                              start_new_session=True)
    first = exp / "jobs" / "age3_seed0.json"
    deadline = time.monotonic() + 120
    while not (first.is_file() and json.loads(first.read_text())["status"] == "done"):
        assert runner.poll() is None, "the runner ended before it could be killed"
        assert time.monotonic() < deadline
        time.sleep(0.1)
    os.killpg(runner.pid, signal.SIGKILL)  # runner and its pool, as a crash would
    runner.wait()
    done_state = json.loads(first.read_text())
    finished = read_meta(exp / "runs" / "age3_seed0")["finished"]

    run_experiment(spec, exp, backend="local", workers=2, console=quiet())
    assert json.loads(first.read_text())["history"] == done_state["history"]
    assert read_meta(exp / "runs" / "age3_seed0")["finished"] == finished
    tables = load_tables(exp)
    assert list(tables["runs"]["run"]) == ["age3_seed0", "age6_seed0", "age9_seed0"]
    assert set(tables["runs"]["status"]) == {"done"}
    assert set(tables["episodes"]["run"]) == set(tables["runs"]["run"])


def test_a_failing_job_is_reported_and_does_not_stop_the_others(tmp_path):
    spec = spec_from_dict(tiny_values(retries=1))
    exp = tmp_path / "exp"
    broken = exp / "runs" / "age3_seed0"
    broken.parent.mkdir(parents=True)
    broken.write_text("a file where the run folder should be")
    with pytest.raises(ExperimentFailed) as info:
        run_experiment(spec, exp, backend="inline", console=quiet())
    assert list(info.value.failures) == ["age3_seed0"]
    assert "FileExistsError" in info.value.failures["age3_seed0"]
    tables = load_tables(exp)
    runs = tables["runs"].set_index("run")
    assert runs.loc["age3_seed0", "status"] == "failed"
    assert runs.loc["age9_seed0", "status"] == "done"
    job = tables["jobs"].set_index("run").loc["age3_seed0"]
    assert job["attempts"] == 2 and "FileExistsError" in job["error"]
    status = json.loads((exp / "status.json").read_text())
    assert status["failures"][0]["job"] == "age3_seed0"
    assert "Traceback" in read_state(expand_jobs(spec, exp)[0])["traceback"]


def test_a_folder_holding_another_experiment_is_refused(tmp_path):
    claim_folder(tmp_path, spec_from_dict(tiny_values()))
    with pytest.raises(ValueError, match="another experiment.*timesteps"):
        claim_folder(tmp_path, spec_from_dict(tiny_values(total_timesteps=512)))


def test_backend_settings_are_checked_before_anything_runs(tmp_path):
    spec = spec_from_dict(tiny_values())
    with pytest.raises(ValueError, match="backend"):
        run_experiment(spec, tmp_path, backend="slurm")
    with pytest.raises(ValueError, match="workers"):
        run_experiment(spec, tmp_path, workers=0)
    with pytest.raises(ValueError, match="address"):
        run_experiment(spec, tmp_path, address="10.0.0.1:6379")
    assert not (tmp_path / "experiment.toml").exists()


def test_evaluation_plan_with_grid_in_the_spec(tmp_path):
    spec = spec_from_dict(tiny_values(evaluation=TINY_EVALUATION))
    assert len(expand_jobs(spec, tmp_path)[0].evaluations) == 4


def test_a_job_still_run_by_an_orphaned_worker_is_not_started_twice(tmp_path):
    job = expand_jobs(spec_from_dict(tiny_values(ages=(3,))), tmp_path)[0]
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        write_state(job, status="running", pid=sleeper.pid, host=os.uname().nodename)
        with pytest.raises(RunError, match=rf"age3_seed0 \(pid {sleeper.pid}\)"):
            check_no_orphans([job])
    finally:
        sleeper.kill()
        sleeper.wait()
    check_no_orphans([job])  # that process is gone: the job may run again


class _TwoSlots:
    """A fake two-slot backend: records the order jobs start in; each ends on the next wait."""

    def __init__(self) -> None:
        self.started: list[str] = []
        self._flight: list[tuple[int, Job, int]] = []

    def slots(self) -> int:
        return 2

    def submit(self, job: Job, attempt: int) -> int:
        self.started.append(job.job_id)
        self._flight.append((len(self.started), job, attempt))
        return len(self.started)

    def wait(self, timeout: float) -> list[tuple[int, JobResult]]:
        handle, job, attempt = self._flight.pop(0)  # the oldest ends first
        return [(handle, JobResult(job.job_id, ok=True, attempt=attempt))]

    def running(self) -> int:
        return len(self._flight)

    def close(self) -> None:
        pass


def test_jobs_with_training_left_are_queued_before_finished_ones(tmp_path):
    # Training is the long part: a rerun whose early conditions only need evaluating
    # starts the training first and evaluates on the other workers meanwhile.
    jobs = expand_jobs(spec_from_dict(tiny_values(ages=(9, 6, 3), seeds=[0, 1])), tmp_path)
    for job in jobs[:4]:
        fake_run_folder(job, status="finished", timesteps=256)
    fake_run_folder(jobs[4])  # interrupted: training left
    order = [j.job_id for j in training_first(jobs)]
    assert order == [j.job_id for j in jobs[4:] + jobs[:4]]


def test_a_cohorts_members_are_queued_as_soon_as_their_leader_ends(tmp_path, monkeypatch):
    # Members finish (evaluate, land in the results folder) before the next cohort
    # trains, so a study stopped between sittings has whole conditions, not leaders only.
    spec = spec_from_dict(tiny_values(ages=(1, 3, 9), seeds=[0, 1, 2]))
    jobs = expand_jobs(spec, tmp_path / "exp")
    plan = plan_cohorts(jobs, 3)
    assert [len(c) for c in plan.cohorts] == [3, 3, 3]
    monkeypatch.setattr("infantroll.experiments.runner.write_state", lambda *a, **k: {})
    backend = _TwoSlots()
    with ProgressView(len(jobs), console=Console(file=io.StringIO()), live=False) as view:
        schedule(plan.first, backend, retries=0, view=view)
    first, second, third = plan.cohorts
    assert sorted(backend.started) == sorted(j.job_id for j in jobs)
    at = {job: i for i, job in enumerate(backend.started)}
    # the first two leaders start at once (two slots); every member of theirs starts
    # before the third cohort trains
    assert at[first[0]] == 0 and at[second[0]] == 1
    assert max(at[m] for m in first[1:] + second[1:]) < at[third[0]]


def test_a_curve_without_training_episodes_has_no_first_70_timestep():
    from infantroll.experiments.tables import first_learned
    from infantroll.train.progress import first_reaching

    curve = pd.DataFrame({"run": ["a"], "timesteps": [2048], "episodes": [0]})
    assert first_reaching(curve) is None
    assert first_learned(curve, ["a", "b"]).isna().all()


@pytest.mark.slow
def test_a_run_that_finishes_no_training_episode_lands_in_the_results(tmp_path):
    # 2048 steps on 8 envs is 256 steps per env, shorter than one episode: progress.csv
    # has no success column, and the results sync once died on it (KeyError).
    spec = spec_from_dict({"name": "noepisode", "seeds": [0], "timesteps": 2048,
                           "preset": "fast", "conditions": [{"body_age": 9}],
                           "evaluation": {"episodes": 1}})
    exp = run_experiment(spec, tmp_path / "exp", backend="inline", console=quiet())
    curve = pd.read_csv(exp / "runs" / "age9_seed0" / "progress.csv")
    assert "recent_success" not in curve and int(curve["episodes"].iloc[-1]) == 0
    runs = pd.read_csv(exp / "results" / "runs.csv")
    assert list(runs["run"]) == ["age9_seed0"] and list(runs["status"]) == ["done"]
    assert runs["first_70_timestep"].isna().all()
