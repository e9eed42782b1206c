"""Still images: PNG files, captions, and labelled rows of panels (the 1x4 strip)."""

from __future__ import annotations

import functools
import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from infantroll.atomic import atomic_write_bytes

_Font = ImageFont.FreeTypeFont | ImageFont.ImageFont
#: Panel background where a key frame was never reached, and the caption band colours.
_MISSING_RGB = (225, 225, 225)
_BAND_RGB = (255, 255, 255)
_TEXT_RGB = (20, 20, 20)
_GAP_PX = 4


@functools.cache
def font(size: int) -> _Font:
    """DejaVu Sans (shipped with matplotlib, so Greek rho renders) at ``size`` px."""
    try:
        import matplotlib

        path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
        return ImageFont.truetype(str(path), size)
    except (ImportError, OSError):
        return ImageFont.load_default(size)


def write_png(path: Path, image: np.ndarray | Image.Image) -> Path:
    """Write an RGB array or image to ``path`` atomically and return the path."""
    if isinstance(image, np.ndarray):
        image = Image.fromarray(np.ascontiguousarray(image, dtype=np.uint8))
    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=False)
    atomic_write_bytes(Path(path), buffer.getvalue())
    return Path(path)


def _text_px(height: int) -> int:
    """Caption size that stays legible from thumbnails (120 px) to full frames (960 px)."""
    return max(10, round(height / 20))


def overlay_text(frame: np.ndarray, text: str) -> np.ndarray:
    """``frame`` with ``text`` on a translucent box in its top-left corner."""
    image = Image.fromarray(frame).convert("RGBA")
    layer = Image.new("RGBA", image.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    size = _text_px(frame.shape[0])
    pad = max(2, size // 3)
    box = draw.textbbox((pad, pad), text, font=font(size))
    draw.rectangle((box[0] - pad, box[1] - pad, box[2] + pad, box[3] + pad),
                   fill=(255, 255, 255, 170))
    draw.text((pad, pad), text, font=font(size), fill=(*_TEXT_RGB, 255))
    return np.asarray(Image.alpha_composite(image, layer).convert("RGB"))


def _fitting_font(draw: ImageDraw.ImageDraw, text: str, width: int, size: int) -> _Font:
    """The largest font up to ``size`` px at which ``text`` fits in ``width`` px."""
    while size > 6 and draw.textlength(text, font=font(size)) > width:
        size -= 1
    return font(size)


def _missing_panel(width: int, height: int, note: str) -> Image.Image:
    panel = Image.new("RGB", (width, height), _MISSING_RGB)
    draw = ImageDraw.Draw(panel)
    draw.text((width / 2, height / 2), note, anchor="mm", fill=_TEXT_RGB,
              font=_fitting_font(draw, note, width - 8, _text_px(height)))
    return panel


def compose_row(panels: Sequence[np.ndarray | None], captions: Sequence[str], *,
                missing_note: str = "not reached") -> Image.Image:
    """Panels side by side, each captioned underneath (the layout of the paper's Fig. 1).

    Parameters
    ----------
    panels
        RGB arrays of one common shape; None draws a grey panel with ``missing_note``.
    captions
        One line of text per panel.
    missing_note
        Text on the grey stand-in for a missing panel.
    """
    if len(panels) != len(captions) or not panels:
        raise ValueError(f"{len(panels)} panels need as many captions (got {len(captions)})")
    shapes = {p.shape for p in panels if p is not None}
    if len(shapes) != 1:
        raise ValueError(f"panels must share one shape and at least one must exist: {shapes}")
    height, width = next(iter(shapes))[:2]
    size = _text_px(height)
    band = 2 * size
    sheet = Image.new("RGB", (len(panels) * width + (len(panels) - 1) * _GAP_PX,
                              height + band), _BAND_RGB)
    draw = ImageDraw.Draw(sheet)
    for i, (panel, caption) in enumerate(zip(panels, captions, strict=True)):
        left = i * (width + _GAP_PX)
        image = (_missing_panel(width, height, missing_note) if panel is None
                 else Image.fromarray(panel))
        sheet.paste(image, (left, 0))
        draw.text((left + width / 2, height + band / 2), caption, anchor="mm",
                  fill=_TEXT_RGB, font=_fitting_font(draw, caption, width - 8, size))
    return sheet
