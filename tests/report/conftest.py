from dataclasses import replace

import pytest

from infantroll.experiments.results import load_results
from infantroll.experiments.synthetic import (
    synthetic_spec,
    synthetic_tables,
    with_success,
    write_synthetic_results,
)
from infantroll.report.toward_baseline import compare

from .toward_data import baseline_spec, own_spec, slow, toward_spec


@pytest.fixture(scope="session")
def tables():
    return synthetic_tables(seed=2)


@pytest.fixture(scope="session")
def synthetic_exp(tmp_path_factory):
    """A compact results folder of synthetic runs (nothing trained, no run folders)."""
    return write_synthetic_results(tmp_path_factory.mktemp("synthetic_results"), seed=2)


def fig6_spec(rule="lowest_successful_seed"):
    """A small synthetic spec (6 and 9 months, two seeds) with Fig. 6's rule ``rule``."""
    spec = synthetic_spec(seeds=2, ages=(6, 9))
    return replace(spec, evaluation=replace(spec.evaluation, single_model_rule=rule))


@pytest.fixture(scope="session")
def fig6_tables():
    """Synthetic tables of :func:`fig6_spec` (made with the rule; success not yet forced)."""
    return synthetic_tables(fig6_spec(), seed=2)


SEED1_WINS = {"age9_seed0": False, "age9_seed1": True}


@pytest.fixture(scope="session")
def seed1_wins(fig6_tables):
    """The single model's seed 0 fails and seed 1 succeeds at the trained embodiment."""
    return with_success(fig6_spec(), fig6_tables, SEED1_WINS)


@pytest.fixture(scope="session")
def seed1_wins_rule_none(fig6_tables):
    """As :func:`seed1_wins`, with the rule "none" (the fixed seed only)."""
    return with_success(fig6_spec("none"), fig6_tables, SEED1_WINS)


@pytest.fixture(scope="session")
def every_model_fails(fig6_tables):
    """No 9-month model of :func:`fig6_spec` is successful."""
    return with_success(fig6_spec(), fig6_tables, {"age9_seed0": False, "age9_seed1": False})


# -- the toward_infants studies of toward_data --------------------------------------
@pytest.fixture(scope="session")
def toward_folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("toward")
    base = write_synthetic_results(root / "baseline", baseline_spec(), seed=3)
    study = write_synthetic_results(root / "toward", toward_spec(), seed=3, adjust=slow)
    return study, base


@pytest.fixture(scope="session")
def toward_loaded(toward_folders):
    study, base = toward_folders
    return (*load_results(study), *load_results(base))


@pytest.fixture(scope="session")
def toward_comparisons(toward_loaded):
    return compare(*toward_loaded, n_resamples=400)


@pytest.fixture(scope="session")
def toward_own(tmp_path_factory):
    folder = write_synthetic_results(tmp_path_factory.mktemp("toward_own") / "toward", own_spec(),
                                     seed=5, adjust=slow)
    return load_results(folder)
