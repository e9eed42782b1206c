import numpy as np
import pandas as pd

from infantroll.analysis.conditions import main_conditions, start_conditions
from infantroll.figures.switches import start_panel


def _conditions():
    rows = []
    for start, switches in (("supine", ""), ("prone", "prone start")):
        for age, share, dur in ((3.0, 0.0, np.nan), (9.0, 1.0 if start == "supine" else 0.5,
                                                      0.5 if start == "supine" else 1.2)):
            rows.append({"condition": f"age{age:g}_{start}", "role": "main",
                         "train_body_age": age, "train_actuation_age": age, "start": start,
                         "switches": switches, "share_successful_models": share,
                         "duration_s_median": dur})
    rows.append({"condition": "age9_motor50ms", "role": "main", "train_body_age": 9.0,
                 "train_actuation_age": 9.0, "start": "supine",
                 "switches": "motor delay 50 ms", "share_successful_models": 0.0,
                 "duration_s_median": np.nan})
    return pd.DataFrame(rows)


def test_start_panel_has_one_line_per_start_and_skips_other_switches():
    conditions = _conditions()
    rows = start_conditions(conditions)
    assert set(rows["condition"]) == {"age3_supine", "age9_supine", "age3_prone", "age9_prone"}
    fig = start_panel(conditions)
    success, duration = fig.axes
    lines = {line.get_label(): line for line in success.get_lines()}
    np.testing.assert_allclose(lines["prone start"].get_ydata(), [0.0, 50.0])
    np.testing.assert_allclose(lines["supine start"].get_ydata(), [0.0, 100.0])


def test_paper_figures_use_only_the_papers_task():
    rows = main_conditions(_conditions())
    assert rows["condition"].tolist() == ["age3_supine", "age9_supine"]
