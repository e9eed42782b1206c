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
from infantroll.runfolder import SPEC_FILE

Writer = Callable[[Path, Path], Path]
#: Study name -> writer(folder, markdown) of its document.
DOCUMENTS: Mapping[str, Writer] = MappingProxyType({
    "reproduction": write_reproduction,
    **{name: write_milestones for name in LADDER_STUDIES},
})


def study_name(folder: Path | str) -> str:
    """The ``name`` of a results or experiment folder's ``experiment.toml`` ("" if none)."""
    path = Path(folder) / SPEC_FILE
    if not path.is_file():
        return ""
    return str(tomllib.loads(path.read_text(encoding="utf-8")).get("name", ""))


def write_document(folder: Path | str, markdown: Path | str) -> Path:
    """Write the document of the study in ``folder`` to ``markdown`` (:data:`DOCUMENTS`)."""
    writer = DOCUMENTS.get(study_name(folder), write_reproduction)
    return writer(Path(folder), Path(markdown))
