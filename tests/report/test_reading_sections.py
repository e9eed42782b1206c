"""The re-measured readings section: absent ("not yet measured") and present."""

import pandas as pd

from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.experiments.readings import write_readings
from infantroll.report.document import Document
from infantroll.report.reading_sections import (
    NOT_MEASURED,
    load_measured_readings,
    measured_readings_section,
)
from infantroll.rollouts.records import save_evaluation


def _markdown(measured) -> str:
    doc = Document("t")
    measured_readings_section(doc, measured)
    return doc.markdown()


def test_absent_readings_say_not_yet_measured(tmp_path):
    assert load_measured_readings(tmp_path) is None
    md = _markdown(None)
    assert "Not yet measured: needs run folders." in md and NOT_MEASURED in md


def _results(tmp_path):
    runs = []
    for name, seed, specs in (("age9_seed16", 16, ["B", "A", "D"]), ("age9_seed17", 17, ["C"])):
        run = tmp_path / "runs" / name
        save_evaluation(run / "eval" / "body9_act9", synthetic_evaluation(specs, seed=seed), {})
        (run / "config.toml").write_text(
            f"seed = {seed}\n\n[env]\nbody_age = 9.0\nactuation_age = 9.0\n")
        runs.append(run)
    results = tmp_path / "results"
    write_readings(results, runs, commit="0123456789abcdef",
                   readings=("paper", "code", "window_41.5ms"))
    return results


def test_present_readings_show_shares_sensitivity_and_reasons(tmp_path):
    measured = load_measured_readings(_results(tmp_path))
    assert measured is not None
    assert isinstance(measured.shares, pd.DataFrame)
    md = _markdown(measured)
    assert "at commit 0123456789 " in md
    assert "9 mo seeds 16-17 (2 with rolls)" in md
    # paper: 4 rolls, all A-F, against the authors' 62 %.
    assert "| 9 mo | deterministic | paper | 4 | 4 (100.0 %) | 0 (0.0 %) | 0 (0.0 %) | 0 | 62 % |" \
        in md
    # code: B and D have CL leading in the code's wording.
    assert "| 9 mo | deterministic | code | 4 | 2 (50.0 %) | 2 (50.0 %) |" in md
    assert "| 9 mo | deterministic | window_41.5ms | window_s=0.0415 | 4 |" in md
    assert "| code | 9 mo | deterministic | other | CL | leading in no A-F row | - | 2 |" in md
