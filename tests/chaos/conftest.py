"""The study every chaos test faults: two runs of a few seconds each, and its baseline."""

import os
import shutil
from pathlib import Path

import pytest
from rich.console import Console

from infantroll.experiments import run_experiment
from infantroll.experiments.presets import chaos_values
from infantroll.experiments.spec import spec_from_dict

#: The built-in ``chaos`` spec: two runs, four checkpoints each, one evaluation episode.
VALUES = chaos_values()
RUNS = ("age3_seed0", "age9_seed0")


def quiet() -> Console:
    return Console(file=open(os.devnull, "w"), force_terminal=False)


def result_files(results: Path) -> dict[str, bytes]:
    """Every compact file of every run but run.json (costs, host, times), by path.

    A temporary file a kill left half-written (``.NAME.XXXX.tmp``) is no file of the run:
    nothing reads it.
    """
    return {p.relative_to(results).as_posix(): p.read_bytes()
            for p in sorted((results / "runs").rglob("*"))
            if p.is_file() and p.name != "run.json" and not p.name.startswith(".")}


@pytest.fixture(scope="session")
def baseline(tmp_path_factory) -> Path:
    """The study run once, uninterrupted (inline backend): its experiment folder."""
    folder = tmp_path_factory.mktemp("baseline")
    return run_experiment(spec_from_dict(VALUES), folder / "exp", backend="inline",
                          console=quiet())


@pytest.fixture()
def finished_copy(baseline, tmp_path) -> Path:
    """A copy of the finished baseline study, to damage."""
    exp = tmp_path / "exp"
    shutil.copytree(baseline, exp)
    return exp
