"""The files of a compact results folder: its errors, JSON and parquet, and its wholeness.

The shared ground of :mod:`~infantroll.experiments.results` and the modules it is made
of (:mod:`~infantroll.experiments.versions`, :mod:`~infantroll.experiments.stored`,
:mod:`~infantroll.experiments.merge`); the layout is in ``docs/results.md``.
"""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from infantroll.atomic import atomic_write_text
from infantroll.runfolder import RUN_FILE, RUNS_DIR, SPEC_FILE, VERSIONS_FILE


class ResultsMismatch(ValueError):
    """Two results (or a results folder and an experiment) that may not be combined."""


class ResultsCorrupt(ResultsMismatch):
    """A results folder with a file missing, truncated, altered or unreadable.

    Such a file is never read as if it were fine.
    """


# -- small helpers ---------------------------------------------------------------------
def _float32(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with 64-bit float columns stored as 32-bit (7 significant digits).

    Every quantity in an episode table (seconds, 1/s, rho, R²) is far coarser than
    that, and it takes a study's folder from about 10 MB to a few.
    """
    out = frame.copy()
    for col in out.columns:
        if out[col].dtype == np.float64:
            out[col] = out[col].astype(np.float32)
    return out


def _parquet_bytes(frame: pd.DataFrame) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    # Neither pandas' schema metadata nor column statistics: for a run's few hundred
    # episodes they are half the file, and these tables read back the same without them
    # (plain columns, a range index).
    table = pa.Table.from_pandas(frame, preserve_index=False).replace_schema_metadata(None)
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", write_statistics=False)
    return buf.getvalue()


def _write_json(path: Path, value: Any) -> None:
    atomic_write_text(path, json.dumps(value, indent=2, sort_keys=True, default=str) + "\n")


def _read_json(path: Path) -> dict[str, Any]:
    """The JSON object in ``path``; {} if there is no such file.

    Raises
    ------
    ResultsCorrupt
        If the file is there but holds no JSON object (a damaged copy, not a missing one).
    """
    try:
        text = Path(path).read_text()
    except FileNotFoundError:
        return {}
    try:
        value = json.loads(text)
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise _corrupt(Path(path), f"not JSON: {err}") from None
    if not isinstance(value, dict):
        raise _corrupt(Path(path), "not a JSON object")
    return value


def _corrupt(path: Path, why: str) -> ResultsCorrupt:
    """The one-line error for an unreadable file of a results folder."""
    fix = "restore it (git checkout, or the copy it came from)"
    if path.parent.parent.name == RUNS_DIR:  # a run's file: that run can be made again
        fix += f", or delete {path.parent} so that the study makes that run again"
    return ResultsCorrupt(f"{path} is unreadable ({why}); {fix}")


def check_whole(results: Path | str) -> None:
    """Refuse a folder holding stored runs but not the files that say what they are.

    Without ``experiment.toml`` or ``versions.json`` a folder of runs would be taken for
    a new one and get this environment's spec or versions written over the truth.

    Raises
    ------
    ResultsCorrupt
        Naming the missing file.
    """
    results = Path(results)
    if not any((results / RUNS_DIR).glob(f"*/{RUN_FILE}")):
        return
    for name in (SPEC_FILE, VERSIONS_FILE):
        if not (results / name).is_file():
            raise ResultsCorrupt(f"{results} holds runs ({RUNS_DIR}/*/{RUN_FILE}) but no "
                                 f"{name}; restore it (git checkout, or the copy it came "
                                 "from) before reading or extending these results")


def is_results_folder(path: Path | str) -> bool:
    """True if ``path`` holds compact results (a spec and a ``runs/`` of run.json files)."""
    path = Path(path)
    return (path / SPEC_FILE).is_file() and (path / VERSIONS_FILE).is_file()

