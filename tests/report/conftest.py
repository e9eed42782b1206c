import pytest

from infantroll.experiments.synthetic import synthetic_tables, write_synthetic_results


@pytest.fixture(scope="session")
def tables():
    return synthetic_tables(seed=2)


@pytest.fixture(scope="session")
def synthetic_exp(tmp_path_factory):
    """A compact results folder of synthetic runs (nothing trained, no run folders)."""
    return write_synthetic_results(tmp_path_factory.mktemp("synthetic_results"), seed=2)
