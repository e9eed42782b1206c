"""Which document ``infantroll report FOLDER --markdown FILE`` writes, by the study's name.

A study with a document of its own is named in :data:`DOCUMENT_WRITERS`; every other
study gets the reproduction document (:mod:`infantroll.report.reproduction`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from infantroll.report.reproduction import write_reproduction
from infantroll.report.toward_infants import write_toward_infants

#: A document writer: (results or experiment folder, Markdown file) -> the file.
Writer = Callable[[Path, Path], Path]
#: Study name -> its document's writer.
DOCUMENT_WRITERS: Mapping[str, Writer] = MappingProxyType({
    "toward_infants": write_toward_infants,
    "toward_infants_quick": write_toward_infants,
})


def document_writer(study: str) -> Writer:
    """The writer of ``study``'s document (the reproduction document by default)."""
    return DOCUMENT_WRITERS.get(study, write_reproduction)


def write_document(folder: Path | str, markdown: Path | str) -> Path:
    """Write the document of the study in ``folder`` (results or experiment folder).

    Raises
    ------
    FileNotFoundError
        If ``folder`` is neither a results nor an experiment folder.
    """
    from infantroll.experiments.spec import read_spec_file
    from infantroll.report.study import results_of
    from infantroll.runfolder import SPEC_FILE

    results = results_of(folder)
    name = read_spec_file(results / SPEC_FILE).name
    return document_writer(name)(Path(folder), Path(markdown))
