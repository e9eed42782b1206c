import pandas as pd
import pytest

from infantroll.analysis.sensitivity import (
    VARIANTS,
    analysis_variants,
    write_sensitivity,
)
from infantroll.analysis.synthetic import synthetic_evaluation
from infantroll.rollouts.records import save_evaluation
from infantroll.runfolder import SENSITIVITY_FILE


@pytest.fixture()
def run_dir(tmp_path):
    run = tmp_path / "run"
    save_evaluation(run / "eval" / "body9_act9", synthetic_evaluation(["B", "B", "A", "C"]), {})
    return run


def test_variants_change_one_setting_each():
    variants = analysis_variants()
    assert variants[0][0] == "default"
    assert len(variants) == 1 + sum(len(v) for _, v in VARIANTS)
    names = [v[0] for v in variants]
    for expected in ("window_s=0.05", "window_s=0.12", "threshold_mm_s=250",
                     "threshold_mm_s=350", "timing_convention=code", "f_rule=loose",
                     "fit_method=logit", "resample_hz=60"):
        assert expected in names


def test_sensitivity_table_rows_and_known_answers(run_dir):
    path = write_sensitivity(run_dir)
    assert path == run_dir / "analysis" / SENSITIVITY_FILE
    table = pd.read_csv(path)
    assert len(table) == len(analysis_variants()) * 2  # support and movement, one embodiment
    movement = table[table["kind"] == "movement"].set_index("variant")
    assert movement.loc["default", "share_B"] == 0.5
    # B needs CL following; the authors' code calls a late CL leading, so B becomes other.
    assert movement.loc["timing_convention=code", "share_B"] == 0.0
    assert movement.loc["timing_convention=code", "share_other"] == 0.5
    # Clean synthetic rolls keep their labels under the authors' fit and at 60 Hz.
    assert movement.loc["fit_method=logit", "share_B"] == 0.5
    assert movement.loc["resample_hz=60", "share_A"] == 0.25
    for col in ("jsd_K16_older", "jsd_K16_older_low", "jsd_K16_older_high", "few_rolls"):
        assert col in table
    assert table["is_default"].sum() == 2
