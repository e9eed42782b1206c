"""``infantroll report RUN_DIR``: one run's evaluations and analysis sensitivity.

The study report (:mod:`infantroll.report.study`) needs an experiment folder; a run
trained with ``infantroll train`` and analysed with ``infantroll analyze RUN
--sensitivity`` gets this smaller report instead: what the run is, each evaluation's
success, and the sensitivity figure and table of ``analysis/sensitivity.csv``. It is
written to ``RUN_DIR/report/`` (``report.md``, ``report.html``, ``figures/``) and reads
only files already in the run folder, so it can be rebuilt at any time.
"""

from __future__ import annotations

import json
from pathlib import Path

from infantroll.analysis.evaluations import non_roll_reason
from infantroll.atomic import atomic_write_text
from infantroll.report.claims import pct
from infantroll.report.document import Document, Heading, Paragraph
from infantroll.report.sensitivity import sensitivity_section
from infantroll.rollouts.records import actions_of
from infantroll.runfolder import (
    ANALYSIS_DIR,
    CONFIG_FILE,
    EVAL_DIR,
    REPORT_DIR,
    REPORT_HTML_FILE,
    REPORT_MD_FILE,
    SENSITIVITY_FILE,
    SUMMARY_FILE,
)
from infantroll.train.config import load_config
from infantroll.train.provenance import run_status

#: What makes a folder a run folder: any of these (an analysed evaluation suffices).
RUN_MARKERS: tuple[str, ...] = (CONFIG_FILE, EVAL_DIR, ANALYSIS_DIR)


def is_run_folder(path: Path) -> bool:
    """Whether ``path`` holds a run's config, evaluations or analysis."""
    return any((path / marker).exists() for marker in RUN_MARKERS)


def _overview(doc: Document, run_dir: Path) -> None:
    if not (run_dir / CONFIG_FILE).is_file():
        doc.add(Paragraph(f"No {CONFIG_FILE}: only the evaluations and analysis found here "
                          "are reported."))
        return
    config = load_config(run_dir / CONFIG_FILE)
    status = run_status(run_dir)
    state = "finished" if status.finished else "not finished"
    doc.add(Paragraph(
        f"Preset {config.preset}, seed {config.seed}, body {config.env.body_age:g} months, "
        f"actuation {config.env.resolved_actuation_age:g} months; {status.timesteps} of "
        f"{config.total_timesteps} timesteps trained ({state})."
        + ("" if config.env.task == "roll" else
           f" Task {config.env.task}, {config.env.start} start, hold {config.env.hold_s:g} s "
           "(docs/tasks.md).")))


def _evaluation_folders(run_dir: Path) -> list[Path]:
    return sorted(p.parent for p in (run_dir / EVAL_DIR).glob(f"*/{SUMMARY_FILE}"))


def _evaluations(doc: Document, run_dir: Path) -> None:
    doc.add(Heading("Evaluations"))
    folders = _evaluation_folders(run_dir)
    if not folders:
        doc.add(Paragraph(f"No evaluations: run `infantroll evaluate {run_dir}`."))
        return
    rows, tasks = [], set()
    for folder in folders:
        summary = json.loads((folder / SUMMARY_FILE).read_text())
        tasks.add(summary.get("task", "roll"))  # only a milestone task's summary names it
        side = (summary.get("side_lying_s") or {}).get("median")
        rows.append((folder.name, summary.get("actions", actions_of(folder.name)),
                     str(summary.get("episodes", "n/a")), pct(summary.get("success_fraction")),
                     "n/a" if side is None else f"{side:.2f} s"))
    success = "rolled" if tasks == {"roll"} else "succeeded"
    doc.table(("embodiment", "actions", "episodes", success, "median time to side-lying"),
              rows)


def build_run_report(run_dir: Path) -> Document:
    """The run report; its figure is written into ``run_dir/report/figures/``."""
    doc = Document(f"infantroll run report: {run_dir.name}")
    _overview(doc, run_dir)
    _evaluations(doc, run_dir)
    reason = non_roll_reason(run_dir)
    if reason:  # a milestone task: its evaluations are its results
        doc.add(Heading("Roll analyses"))
        doc.add(Paragraph(f"Not made: {reason}."))
        return doc
    path = run_dir / ANALYSIS_DIR / SENSITIVITY_FILE
    sensitivity_section(doc, [path] if path.is_file() else [], run_dir / REPORT_DIR,
                        f"run `infantroll analyze {run_dir} --sensitivity`, then rebuild "
                        "the report.")
    return doc


def write_run_report(run_dir: Path | str) -> Path:
    """Write ``report.md`` and ``report.html`` (and the sensitivity figure) of a run.

    Returns
    -------
    pathlib.Path
        ``run_dir/report``.

    Raises
    ------
    FileNotFoundError
        If ``run_dir`` holds none of a run's files, or nothing to report (no
        evaluation and no sensitivity table).
    """
    run_dir = Path(run_dir).resolve()
    if not is_run_folder(run_dir):
        raise FileNotFoundError(f"{run_dir} is not a run folder (none of "
                                f"{', '.join(RUN_MARKERS)}); train one with "
                                "`infantroll train --out DIR`")
    if not (_evaluation_folders(run_dir) or (run_dir / ANALYSIS_DIR / SENSITIVITY_FILE).is_file()):
        raise FileNotFoundError(f"{run_dir} has no evaluation to report (no "
                                f"{EVAL_DIR}/*/{SUMMARY_FILE}); run `infantroll evaluate "
                                f"{run_dir}` first")
    doc = build_run_report(run_dir)
    out = run_dir / REPORT_DIR
    atomic_write_text(out / REPORT_MD_FILE, doc.markdown())
    atomic_write_text(out / REPORT_HTML_FILE, doc.html())
    return out
