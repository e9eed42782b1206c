import pytest

from infantroll.experiments.synthetic import synthetic_tables


@pytest.fixture(scope="session")
def tables():
    """Small synthetic experiment tables (4 ages x 3 seeds, grid, sweep, one model)."""
    return synthetic_tables(seed=1)
