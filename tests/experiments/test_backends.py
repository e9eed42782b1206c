import os
import signal
import sys
import time

import pytest

from infantroll.experiments.backends import InlineBackend, LocalBackend, import_ray, make_backend
from infantroll.experiments.jobs import expand_jobs, read_state
from infantroll.experiments.spec import spec_from_dict

from .helpers import tiny_values


def test_make_backend_checks_its_arguments():
    with pytest.raises(ValueError, match="expected one of"):
        make_backend("slurm")
    with pytest.raises(ValueError, match="workers"):
        make_backend("local", workers=0)
    with pytest.raises(ValueError, match="--address only applies"):
        make_backend("local", address="auto")
    assert make_backend("local", workers=3).slots() == 3
    assert isinstance(make_backend("inline"), InlineBackend)


def test_missing_ray_gives_an_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # makes `import ray` fail
    with pytest.raises(ValueError, match=r"pip install -e '\.\[cluster\]'"):
        import_ray()


def test_a_worker_that_dies_comes_back_as_a_failed_result(tmp_path):
    spec = spec_from_dict(tiny_values(ages=(3,), total_timesteps=100_000, checkpoint_every=50_000))
    job = expand_jobs(spec, tmp_path)[0]
    backend = LocalBackend(workers=1)
    try:
        handle = backend.submit(job, 1)
        deadline = time.monotonic() + 60
        while read_state(job).get("status") != "running":
            assert time.monotonic() < deadline
            time.sleep(0.1)
        os.kill(read_state(job)["pid"], signal.SIGKILL)  # our own pool worker
        results = []
        while not results:
            results = backend.wait(5.0)
        (got, result), = results
        assert got == handle and not result.ok
        assert "worker lost" in result.error and "BrokenProcessPool" in result.error
        assert backend.running() == 0
    finally:
        backend.close()


def test_ray_missing_is_an_error_before_anything_is_written(monkeypatch, tmp_path):
    from infantroll.experiments import run_experiment

    monkeypatch.setitem(sys.modules, "ray", None)
    spec = spec_from_dict(tiny_values(ages=(3,)))
    with pytest.raises(ValueError, match="the ray backend needs Ray"):
        run_experiment(spec, tmp_path / "exp", backend="ray")
    assert not (tmp_path / "exp").exists()


def test_resource_plan_fits_workers_to_cores_and_jobs():
    from infantroll.experiments.backends import plan_resources

    plan = plan_resources(n_jobs=90, cores=2)
    assert (plan.workers, plan.blas_threads) == (2, 1)
    assert "2 worker(s) on 2 usable core(s)" in plan.describe()
    few = plan_resources(n_jobs=1, cores=4)  # spare cores go to the one job's BLAS
    assert (few.workers, few.blas_threads) == (1, 4)
    forced = plan_resources(n_jobs=9, workers=3, cores=2)
    assert forced.workers == 3 and "share" in forced.describe()
