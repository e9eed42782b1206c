"""Reports: the study report of an experiment folder (``infantroll report EXP_DIR``).

:func:`write_report` writes every paper figure (PNG and PDF) plus ``report.md`` and
``report.html`` into ``EXP_DIR/report/``. (``infantroll.report.demo`` holds the
separate ``infantroll demo`` report.)
"""

from infantroll.report.study import build_report, write_report

__all__ = ["build_report", "write_report"]
