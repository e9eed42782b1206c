"""Shared look of the paper figures and the PNG + PDF save helper.

Figures are built on :class:`matplotlib.figure.Figure` directly (no pyplot), so making
many of them keeps no global state and needs no display.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import LinearSegmentedColormap, to_hex, to_rgb
from matplotlib.figure import Figure

#: The paper's age ramp: grey at 1 month to orange at 9 months.
AGE_GREY = "#9a9a9a"
AGE_ORANGE = "#f28e2b"
SELECTED = AGE_ORANGE
#: Real-infant studies: K16 dark grey, K21 and S24 light grey (paper Fig. 4).
STUDY_COLORS = {"MIMo": AGE_ORANGE, "K16": "#4a4a4a", "K21": "#b5b5b5", "S24": "#b5b5b5"}
#: Fig. 6b highlights the ipsilateral leg and the torso.
PART_COLORS = {"TR": "#1f77b4", "IL": AGE_ORANGE}
OTHER_PART = "#c8c8c8"
AGE_CMAP = LinearSegmentedColormap.from_list("age", ["#f2f2f2", AGE_GREY, AGE_ORANGE])
FORMATS: tuple[str, ...] = ("png", "pdf")


def age_color(age: float, lo: float = 1.0, hi: float = 9.0) -> str:
    """Colour of an age on the grey-to-orange ramp."""
    f = float(np.clip((age - lo) / (hi - lo), 0.0, 1.0)) if hi > lo else 1.0
    grey, orange = np.array(to_rgb(AGE_GREY)), np.array(to_rgb(AGE_ORANGE))
    return to_hex(grey + f * (orange - grey))


def new_figure(width: float, height: float) -> Figure:
    """A figure with constrained layout, sized in inches."""
    return Figure(figsize=(width, height), layout="constrained")


def no_data(ax: Axes, text: str = "no data") -> None:
    """Mark an empty panel instead of failing (e.g. no successful episode yet)."""
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes,
            color="0.4", fontsize=9, wrap=True)
    ax.set_xticks([])
    ax.set_yticks([])


def age_label(age: float) -> str:
    """``9 mo``."""
    return f"{age:g} mo"


def save_figure(fig: Figure, stem: Path | str, *, dpi: int = 150,
                formats: Iterable[str] = FORMATS) -> list[Path]:
    """Write ``fig`` as ``<stem>.png`` and ``<stem>.pdf``.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure.
    stem : pathlib.Path or str
        Path without suffix; parent folders are created.
    dpi : int
        Raster resolution of the PNG.
    formats : iterable of str
        File types to write.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in formats:
        path = stem.with_name(f"{stem.name}.{fmt}")
        fig.savefig(path, dpi=dpi, metadata=_metadata(fmt))
        paths.append(path)
    return paths


def _metadata(fmt: str) -> dict[str, str | None]:
    # No creation date: the same tables give byte-identical PDFs.
    return {"CreationDate": None} if fmt == "pdf" else {}
