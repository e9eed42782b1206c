"""MP4 output: which recorded samples become frames, and an atomic H.264 writer."""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from infantroll.atomic import current_umask

#: imageio-ffmpeg settings: H.264 in yuv420p plays everywhere (browsers, slides) but
#: needs even frame sizes; quality 7 of 10 keeps a 5 s clip at a few hundred kB.
_CODEC = "libx264"
_PIXEL_FORMAT = "yuv420p"
_QUALITY = 7


def check_fps(fps: float, sample_rate: float) -> float:
    """Return ``fps`` or raise ``ValueError`` unless ``0 < fps <= sample_rate``.

    A higher frame rate than the control rate would only repeat frames.
    """
    number = isinstance(fps, int | float) and not isinstance(fps, bool)
    if not (number and math.isfinite(fps) and 0 < fps <= sample_rate):
        raise ValueError(f"fps={fps!r} is not allowed; expected 0 < fps <= {sample_rate:g} "
                         "(the control rate)")
    return float(fps)


def frame_indices(n_samples: int, sample_rate: float, fps: float) -> np.ndarray:
    """Samples shown by a real-time video: frame ``k`` shows the sample at ``k / fps`` s.

    With 100 Hz samples at 25 fps that is every 4th sample, ``ceil(n_samples / 4)``
    frames, so the video lasts as long as the episode did.
    """
    check_fps(fps, sample_rate)
    if n_samples < 1:
        raise ValueError(f"n_samples={n_samples!r}; expected at least one sample")
    step = sample_rate / fps
    # The epsilon keeps float noise (e.g. 100 / 30) from dropping the last frame.
    last = math.floor((n_samples - 1) / step + 1e-9)
    return np.rint(np.arange(last + 1) * step).astype(int)


def write_mp4(path: Path, frames: Iterable[np.ndarray], fps: float) -> int:
    """Encode RGB ``frames`` (uint8, one even-sized shape) to ``path``; return their count.

    The file appears only once complete (temporary sibling, then rename), so a killed
    render never leaves a truncated video behind.
    """
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.fchmod(fd, 0o666 & ~current_umask())  # readable as the umask says, not mkstemp's 0600
    os.close(fd)
    count = 0
    try:
        # macro_block_size=2: keep the requested size (the default 16 would rescale it).
        writer = imageio.get_writer(tmp, format="FFMPEG", mode="I", fps=fps, codec=_CODEC,
                                    pixelformat=_PIXEL_FORMAT, quality=_QUALITY,
                                    macro_block_size=2, ffmpeg_log_level="error")
        with writer:  # not "as": imageio's stub types __enter__ as its base reader-writer
            for frame in frames:
                writer.append_data(frame)
                count += 1
        if count == 0:
            raise ValueError(f"no frames to write to {path}")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return count
