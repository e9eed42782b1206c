"""Reports: the study report of a results or experiment folder, or one run's report.

:func:`write_report` writes every paper figure (PNG and PDF) plus ``report.md`` and
``report.html`` into ``EXP_DIR/report/``; :func:`write_run_report` writes a run's
evaluations and sensitivity figure into ``RUN_DIR/report/``; :func:`write_folder_report`
(``infantroll report FOLDER``) picks the one that fits the folder.
(``infantroll.report.demo`` holds the separate ``infantroll demo`` report.)
"""

from pathlib import Path

from infantroll.report.run import RUN_MARKERS, is_run_folder, write_run_report
from infantroll.report.study import build_report, write_report
from infantroll.runfolder import SPEC_FILE

__all__ = ["build_report", "write_folder_report", "write_report", "write_run_report"]


def write_folder_report(folder: Path | str, out: Path | str | None = None) -> Path:
    """The study report of a results or experiment folder, else a run folder's report.

    ``out`` (study reports only): the report folder, default ``folder/report``.

    Raises
    ------
    FileNotFoundError
        If ``folder`` is neither; the message says what each would hold.
    """
    folder = Path(folder)
    if (folder / SPEC_FILE).is_file():
        return write_report(folder, out=out)
    if is_run_folder(folder):
        return write_run_report(folder)
    raise FileNotFoundError(f"{folder} is neither a results or experiment folder (no "
                            f"{SPEC_FILE}; run "
                            "`infantroll experiment run SPEC --out DIR`) nor a run folder "
                            f"(none of {', '.join(RUN_MARKERS)}; run `infantroll train`)")
