import re

import pandas as pd
import pytest

from infantroll.experiments.spec import spec_from_dict
from infantroll.report import write_report
from infantroll.report.document import Document
from infantroll.report.study import _overview, preset_caveat


@pytest.fixture(scope="module")
def report(synthetic_exp):
    return write_report(synthetic_exp)


def test_report_writes_every_figure_as_png_and_pdf(report):
    for fmt in ("png", "pdf"):
        files = sorted((report / "figures").glob(f"*.{fmt}"))
        assert [f.stem for f in files] == [
            "fig2a_success", "fig2b_durations", "fig2c_velocities", "fig3_cross_embodiment",
            "fig4_jsd_intervals", "fig4_patterns", "fig5_unique_patterns",
            "fig6a_single_model", "fig6b_actuation", "fig7_sweep"]
        assert all(f.stat().st_size > 0 for f in files)


def test_markdown_states_findings_next_to_the_papers_claims(report):
    md = (report / "report.md").read_text()
    assert "## Findings next to the paper's claims" in md
    assert "| 2a | Increasingly older bodies reach higher success rates |" in md
    assert re.search(r"max 0\.\d+ nats", md)
    assert "![" in md and "figures/fig4_patterns.png" in md
    assert "wall time of the paper grid" in md
    assert "None: every planned run finished." in md
    assert "Not the paper's training set-up" not in md  # the synthetic spec is `paper`


def test_html_has_the_same_content(report):
    md = (report / "report.md").read_text()
    html = (report / "report.html").read_text()
    headings = re.findall(r"^#{2,4} (.+)$", md, flags=re.M)
    assert headings and all(h.replace("&", "&amp;").replace("'", "&#x27;") in html
                            for h in headings)
    assert html.count("<img ") == md.count("![") == 10  # 9 paper figures + JSD intervals


def test_report_needs_an_experiment_folder(tmp_path):
    with pytest.raises(FileNotFoundError, match="experiment run"):
        write_report(tmp_path)


def test_report_shows_timing_sources_tuples_and_jsd_intervals(report):
    md = (report / "report.md").read_text()
    assert "## Timing labels: sources, cross-check, and why rolls are 'other'" in md
    assert "Timing tuples (IL, IA, CA, CL), paper convention:" in md
    assert "authors' code convention" in md
    assert "95 % interval (bits)" in md
    assert "pattern episodes deterministic" in md
    assert "## Sensitivity of the pattern conclusions" in md


def test_a_report_off_the_papers_ppo_settings_says_so():
    assert preset_caveat({"paper"}) is None
    text = preset_caveat({"paper", "fast"})
    assert text.startswith("Not the paper's training set-up: runs used the PPO preset(s) fast.")
    assert "lowers a success rate" in text
    assert "lowers" not in preset_caveat({"another"})


def test_the_overview_names_the_single_model_or_says_there_is_none(report):
    md = (report / "report.md").read_text()
    assert "single model (Fig. 6): age9 seed 0 with 60 episodes" in md
    spec = spec_from_dict({"name": "plain", "seeds": 1, "conditions": [{"body_age": 9}]})
    doc = Document("plain")
    _overview(doc, spec, {"runs": pd.DataFrame({"status": ["done"]})})
    text = doc.markdown()
    assert "no single-model evaluation (Fig. 6)" in text
    assert "seed None" not in text and "with 0 episodes" not in text
