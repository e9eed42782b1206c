import pytest

from infantroll.analysis.pipeline import analyze_run
from infantroll.report.demo import install_shipped_run
from infantroll.rollouts.evaluate import evaluate


@pytest.fixture(scope="session")
def shipped_run(tmp_path_factory):
    """The shipped 9-month policy, evaluated on two episodes and analysed (real labels)."""
    run = install_shipped_run(tmp_path_factory.mktemp("inspector") / "run")
    evaluate(run, 2)
    analyze_run(run)
    return run


@pytest.fixture(scope="session")
def recording(shipped_run):
    from infantroll.inspector import Recording

    rec = Recording(shipped_run)
    yield rec
    rec.close()
