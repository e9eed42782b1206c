"""``infantroll report --markdown``: the document is chosen by the study's name."""

from infantroll.experiments.synthetic import write_synthetic_ladder
from infantroll.report.documents import DOCUMENTS, document_writer, study_name, write_document
from infantroll.report.milestones import write_milestones
from infantroll.report.reproduction import write_reproduction
from infantroll.report.toward_infants import write_toward_infants


def test_each_study_has_its_writer():
    assert DOCUMENTS["reproduction"] is write_reproduction
    assert DOCUMENTS["milestones"] is write_milestones
    assert DOCUMENTS["milestones_quick"] is write_milestones
    assert document_writer("toward_infants") is write_toward_infants
    assert document_writer("toward_infants_quick") is write_toward_infants
    assert document_writer("any other study") is write_reproduction


def _no_static_check(monkeypatch):
    """The body model's static head lift is body --validate's (tests/body); 0 mm here."""
    from infantroll.report import milestones

    monkeypatch.setattr(milestones, "static_head_lift",
                        lambda ages: dict.fromkeys(map(float, ages), 0.0))


def test_a_ladder_folder_gets_the_milestone_document(tmp_path, monkeypatch):
    _no_static_check(monkeypatch)
    folder = write_synthetic_ladder(tmp_path / "milestones", {("head_lift", 6.0): 4})
    assert study_name(folder) == "milestones" and study_name(tmp_path) == ""
    md = write_document(folder, tmp_path / "m.md").read_text()
    assert md.startswith("# The milestone ladder")


def test_a_study_without_its_own_gets_the_reproduction_document(synthetic_exp, tmp_path):
    out = write_document(synthetic_exp, tmp_path / "doc.md")
    assert out.read_text().startswith("# Reproduction of the paper's findings: synthetic")


def test_the_cli_dispatches_on_the_study(tmp_path, monkeypatch):
    _no_static_check(monkeypatch)
    from typer.testing import CliRunner

    from infantroll.cli import app

    folder = write_synthetic_ladder(tmp_path / "milestones", {})
    result = CliRunner().invoke(app, ["report", str(folder), "--markdown",
                                      str(tmp_path / "out.md")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out.md").read_text().startswith("# The milestone ladder")
