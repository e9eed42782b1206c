"""Offscreen frames of the infant's scene with ``mujoco.Renderer``.

Imports ``mujoco``, so the rest of :mod:`infantroll.render` imports this module only
after :func:`infantroll.render.gl.check_gl` has picked the backend.
"""

from __future__ import annotations

from types import TracebackType

import mujoco
import numpy as np

from infantroll.render.gl import RenderError, active_backend, gl_error_message


def scene_cameras(model: mujoco.MjModel) -> tuple[str, ...]:
    """Names of the cameras defined in ``model``, in model order."""
    return tuple(model.camera(i).name for i in range(model.ncam))


def check_camera(model: mujoco.MjModel, camera: str) -> str:
    """Return ``camera`` or raise ``ValueError`` naming the scene's cameras."""
    allowed = scene_cameras(model)
    if camera not in allowed:
        raise ValueError(f"camera={camera!r} is not a camera of the scene; allowed: "
                         f"{' | '.join(allowed)}")
    return camera


def check_size(model: mujoco.MjModel, width: int, height: int) -> tuple[int, int]:
    """Return ``(width, height)`` or raise ``ValueError``.

    Sizes must be even (H.264 in yuv420p) and fit the model's offscreen buffer.
    """
    max_w, max_h = model.vis.global_.offwidth, model.vis.global_.offheight
    for name, value, limit in (("width", width, max_w), ("height", height, max_h)):
        if isinstance(value, bool) or not isinstance(value, int | np.integer) or not (
                2 <= value <= limit and value % 2 == 0):
            raise ValueError(f"{name}={value!r} is not allowed; expected an even integer in "
                             f"[2, {limit}] (the offscreen buffer is {max_w}x{max_h})")
    return int(width), int(height)


class FrameRenderer:
    """Frames of one model at one size, from any recorded state.

    Rendering works on a private ``MjData``, so replaying recorded ``qpos`` never
    disturbs the environment that produced them.

    Parameters
    ----------
    model
        The compiled scene.
    width, height
        Frame size in pixels (see :func:`check_size`).
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int) -> None:
        width, height = check_size(model, width, height)
        self.model = model
        self.data = mujoco.MjData(model)
        try:
            self._renderer = mujoco.Renderer(model, height=height, width=width)
        except (ImportError, RuntimeError, mujoco.FatalError) as exc:
            # check_gl() passed, so this is a context that failed at full size.
            raise RenderError(gl_error_message({active_backend(): str(exc)})) from exc
        # Sites are analysis markers and torque-sensor anchors, not part of the infant.
        self._options = mujoco.MjvOption()
        self._options.sitegroup[:] = 0

    def render(self, data: mujoco.MjData, camera: str | mujoco.MjvCamera) -> np.ndarray:
        """RGB frame (height, width, 3) of ``data`` seen from ``camera``."""
        self._renderer.update_scene(data, camera=camera, scene_option=self._options)
        return self._renderer.render()

    def render_qpos(self, qpos: np.ndarray, camera: str | mujoco.MjvCamera) -> np.ndarray:
        """RGB frame of the state with joint positions ``qpos`` (velocities zero)."""
        self.data.qpos[:] = qpos
        # mj_forward also places the cameras that track the infant's centre of mass.
        mujoco.mj_forward(self.model, self.data)
        return self.render(self.data, camera)

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
