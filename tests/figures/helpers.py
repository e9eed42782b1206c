"""Checks that a saved figure is a real, non-blank image."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.image import imread

from infantroll.figures import save_figure


def assert_image(fig: Figure, stem: Path) -> None:
    """Save ``fig`` as PNG and PDF and check both files are non-empty images."""
    assert isinstance(fig, Figure)
    png, pdf = save_figure(fig, stem)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 1000
    pixels = imread(png)[..., :3]
    assert pixels.shape[0] > 100 and pixels.shape[1] > 100
    assert np.ptp(pixels) > 0.5  # something was drawn on the white canvas
