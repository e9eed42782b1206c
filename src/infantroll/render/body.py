"""Pictures of the infant at given body ages (``infantroll body --png``, docs/ages.png)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from infantroll.render.gl import check_gl
from infantroll.render.images import compose_row, write_png

if TYPE_CHECKING:
    import mujoco

#: View of the supine infant from its right side, towards the head, looking down.
_AZIMUTH_DEG = 120.0
_ELEVATION_DEG = -30.0
#: Camera distance per metre of standing height of the tallest infant in the picture.
_DISTANCE_PER_HEIGHT = 1.45


def _month_label(age: float) -> str:
    return f"{age:g} month" + ("" if age == 1 else "s")


def _free_camera(lookat: np.ndarray, distance: float) -> mujoco.MjvCamera:
    import mujoco

    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.lookat[:] = lookat
    camera.distance = distance
    camera.azimuth = _AZIMUTH_DEG
    camera.elevation = _ELEVATION_DEG
    return camera


def _lying(body_age: float, actuation_age: float | None) -> tuple[mujoco.MjModel, mujoco.MjData]:
    import mujoco

    from infantroll.body import build_model
    from infantroll.body.pose import place_lying

    model = build_model(body_age, actuation_age)
    data = mujoco.MjData(model)
    place_lying(model, data, "supine")  # ends with mj_forward
    return model, data


def _render_lying(models: list[tuple[mujoco.MjModel, mujoco.MjData]], width: int,
                  height: int) -> list[np.ndarray]:
    from infantroll import constants as C
    from infantroll.body import body_stats
    from infantroll.render.scene import FrameRenderer

    # One distance for all panels, so that the row shows how much the infant grows.
    tallest = max(body_stats(model).standing_height for model, _ in models)
    images = []
    for model, data in models:
        lookat = data.subtree_com[model.body(C.ROOT_BODY).id]
        with FrameRenderer(model, width, height) as frames:
            images.append(frames.render(data, _free_camera(lookat, _DISTANCE_PER_HEIGHT
                                                           * tallest)))
    return images


def render_body_png(path: Path | str, body_age: float, actuation_age: float | None = None, *,
                    ages: Sequence[float] | None = None, width: int = 640,
                    height: int = 480) -> Path:
    """Render the infant lying supine to a PNG, alone or as a labelled row of ages.

    Parameters
    ----------
    path
        PNG file to write (folders are created).
    body_age
        Months; the infant drawn when ``ages`` is None.
    actuation_age
        Months; strength only, so it does not change the picture (accepted for the CLI).
    ages
        Body ages to draw side by side, e.g. ``(1, 3, 6, 9)``; replaces ``body_age``. All
        panels use one camera distance, so their sizes compare.
    width, height
        Size of each panel in pixels (even, at most 1280x960).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        An age outside the growth tables, or a bad size.
    RenderError
        No OpenGL backend works here.
    """
    check_gl()  # before mujoco is imported, so that a fallback backend can still be set
    ages = (body_age,) if ages is None else tuple(ages)
    if not ages:
        raise ValueError("ages=() is empty; give at least one body age, e.g. (1, 3, 6, 9)")
    models = [_lying(age, actuation_age) for age in ages]
    images = _render_lying(models, width, height)
    captions = [_month_label(model_age) for model_age in ages]
    return write_png(Path(path), compose_row(images, captions))
