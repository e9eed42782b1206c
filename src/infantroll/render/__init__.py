"""Headless rendering: replay videos, key frames like the paper's Fig. 1, body pictures.

Importing this package does not import ``mujoco``: every entry point first calls
:func:`check_gl`, which can still choose the OpenGL backend (EGL, falling back to
OSMesa) as long as ``mujoco`` has not been imported; see :mod:`infantroll.render.gl`.
"""

from infantroll.render.body import render_body_png
from infantroll.render.episode import (
    KeyFrame,
    RenderResult,
    key_frames,
    render_episode,
)
from infantroll.render.gl import RenderError, check_gl, gl_error_message
from infantroll.render.run import render_run

__all__ = [
    "KeyFrame",
    "RenderError",
    "RenderResult",
    "check_gl",
    "gl_error_message",
    "key_frames",
    "render_body_png",
    "render_episode",
    "render_run",
]
