from infantroll.report.documents import DOCUMENT_WRITERS, document_writer, write_document
from infantroll.report.reproduction import write_reproduction
from infantroll.report.toward_infants import write_toward_infants


def test_each_study_gets_its_document_writer():
    assert document_writer("toward_infants") is write_toward_infants
    assert document_writer("toward_infants_quick") is write_toward_infants
    assert document_writer("reproduction") is write_reproduction
    assert document_writer("any other study") is write_reproduction
    assert set(DOCUMENT_WRITERS) == {"toward_infants", "toward_infants_quick"}


def test_a_study_without_its_own_gets_the_reproduction_document(synthetic_exp, tmp_path):
    out = write_document(synthetic_exp, tmp_path / "doc.md")
    assert out.read_text().startswith("# Reproduction of the paper's findings: synthetic")
