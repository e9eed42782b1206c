"""The committed documents of a study, by the study's name (``infantroll report --markdown``).

:data:`DOCUMENTS` maps a study name (the ``name`` of its ``experiment.toml``) to the
function that writes its document; a study without an entry gets the reproduction
document, as every study did before the others existed.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path
from types import MappingProxyType

from infantroll.report.milestones import LADDER_STUDIES, write_milestones
from infantroll.report.reproduction import write_reproduction
from infantroll.report.toward_infants import write_toward_infants
from infantroll.runfolder import SPEC_FILE

#: A document writer: (results or experiment folder, Markdown file) -> the file.
Writer = Callable[[Path, Path], Path]
#: Study name -> writer(folder, markdown) of its document.
DOCUMENTS: Mapping[str, Writer] = MappingProxyType({
    "reproduction": write_reproduction,
    **{name: write_milestones for name in LADDER_STUDIES},
    "toward_infants": write_toward_infants,
    "toward_infants_quick": write_toward_infants,
})


def study_name(folder: Path | str) -> str:
    """The ``name`` of a results or experiment folder's ``experiment.toml`` ("" if none)."""
    path = Path(folder) / SPEC_FILE
    if not path.is_file():
        return ""
    return str(tomllib.loads(path.read_text(encoding="utf-8")).get("name", ""))


def document_writer(study: str) -> Writer:
    """The writer of ``study``'s document (the reproduction document by default)."""
    return DOCUMENTS.get(study, write_reproduction)


def write_document(folder: Path | str, markdown: Path | str) -> Path:
    """Write the document of the study in ``folder`` to ``markdown`` (:data:`DOCUMENTS`)."""
    return document_writer(study_name(folder))(Path(folder), Path(markdown))
