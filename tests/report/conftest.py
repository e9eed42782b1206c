import io

import pytest

from infantroll.experiments.spec import save_spec
from infantroll.experiments.synthetic import synthetic_spec, synthetic_tables


@pytest.fixture(scope="session")
def tables():
    return synthetic_tables(seed=2)


@pytest.fixture(scope="session")
def synthetic_exp(tmp_path_factory, tables):
    """An experiment folder holding a spec and synthetic tables (nothing trained)."""
    exp = tmp_path_factory.mktemp("synthetic_exp")
    save_spec(exp / "experiment.toml", synthetic_spec())
    (exp / "tables").mkdir()
    for name, frame in tables.items():
        buf = io.BytesIO()
        frame.to_parquet(buf, index=False)
        (exp / "tables" / f"{name}.parquet").write_bytes(buf.getvalue())
    return exp
