"""The report section on ``analysis/sensitivity.csv``, shared by study and run reports."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from infantroll.figures.sensitivity import sensitivity_figure
from infantroll.figures.style import save_figure
from infantroll.report.claims import pct
from infantroll.report.document import Document, Heading, Image, Paragraph
from infantroll.runfolder import FIGURES_DIR

FIGURE_KEY = "sensitivity"


def sensitivity_section(doc: Document, paths: Sequence[Path], out: Path, hint: str) -> list[Path]:
    """Figure and table from sensitivity tables, or ``hint`` where there are none.

    Parameters
    ----------
    doc : Document
        The report the section is added to.
    paths : sequence of pathlib.Path
        ``<run>/analysis/sensitivity.csv`` files; the run is named by its folder.
    out : pathlib.Path
        Report folder; the figure goes to ``out/figures/sensitivity.{png,pdf}``.
    hint : str
        What to do to get tables, said when ``paths`` is empty.

    Returns
    -------
    list of pathlib.Path
        The figure files written (none without tables).
    """
    table = (pd.concat([pd.read_csv(p).assign(run=p.parent.parent.name) for p in paths],
                       ignore_index=True) if paths else pd.DataFrame())
    return sensitivity_table_section(doc, table, out, hint)


def sensitivity_table_section(doc: Document, table: pd.DataFrame, out: Path,
                              hint: str) -> list[Path]:
    """:func:`sensitivity_section` from the runs' tables concatenated (column ``run``).

    The study report reads them from a results folder, where no run folders are.
    """
    doc.add(Heading("Sensitivity of the pattern conclusions"))
    if table.empty:
        doc.add(Paragraph(f"No sensitivity tables: {hint}"))
        return []
    written = save_figure(sensitivity_figure(table), out / FIGURES_DIR / FIGURE_KEY)
    doc.add(Image(f"{FIGURES_DIR}/{FIGURE_KEY}.png", "JSD against K16 older infants under "
                  "each analysis variant (one setting changed from the default per row), "
                  "with 95 % bootstrap bars."))
    movement = table[table["kind"] == "movement"]
    doc.table(("run", "embodiment", "variant", "rolls (A-F)", "other", "undetermined",
               "JSD K16 older"),
              [(r.run, r.embodiment, r.variant, f"{r.n_rolls} ({int(r.n_a_to_f)})",
                pct(r.share_other), pct(r.share_undetermined), _jsd(r.jsd_K16_older))
               for r in movement.itertuples()])
    return written


def _jsd(value: float) -> str:
    return "n/a" if pd.isna(value) else f"{value:.3f}"
