"""Which OpenGL backend can render headless here, and one clear message when none can.

MuJoCo reads ``MUJOCO_GL`` once, when ``mujoco`` is first imported, and PyOpenGL binds
its platform library at the same moment; neither can be switched later in that process.
:func:`check_gl` therefore works in one of two ways:

* ``mujoco`` **not yet imported** (the ``infantroll render`` and ``infantroll body --png``
  commands): each backend is tried in a short subprocess, the requested one first, then
  EGL, then OSMesa, and ``MUJOCO_GL`` is set to the first that creates a context. This
  is a real fallback, logged as a warning when it changes the backend.
* ``mujoco`` **already imported** (tests, notebooks, ``infantroll demo`` after its
  evaluation): a context is created in this process. If that fails, the other backends
  are probed in subprocesses only to name the one to rerun with.

Either way a failure is a :class:`RenderError` whose one-line message names
``MUJOCO_GL`` and the Debian packages to install.
"""

from __future__ import annotations

import ctypes.util
import functools
import logging
import os
import subprocess
import sys
from collections.abc import Mapping

_log = logging.getLogger(__name__)

#: Backends that need no display, in the order they are tried.
HEADLESS_BACKENDS = ("egl", "osmesa")
#: Debian/Ubuntu packages that provide each backend (what ``.ci/run`` installs).
DEBIAN_PACKAGES = {"egl": "libegl1 libegl-mesa0 libgl1-mesa-dri", "osmesa": "libosmesa6"}
#: Shared library each backend loads, as ``ctypes.util.find_library`` names it.
_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa"}
_PROBE_CODE = ("import mujoco; r = mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), "
               "16, 16); r.render(); r.close()")
_PROBE_TIMEOUT_S = 60.0
_REASON_CHARS = 160


class RenderError(RuntimeError):
    """Frames cannot be rendered on this machine (no working OpenGL backend)."""


def requested_backend() -> str:
    """The backend ``MUJOCO_GL`` asks for; unset or empty means GLFW, as in MuJoCo."""
    return os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"


def backend_environment(backend: str, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """A copy of ``base`` (default ``os.environ``) that selects ``backend``.

    ``PYOPENGL_PLATFORM`` is set along with ``MUJOCO_GL`` because MuJoCo refuses a
    backend whose PyOpenGL platform was already fixed to another one.
    """
    env = dict(os.environ if base is None else base)
    env["MUJOCO_GL"] = backend
    if backend in HEADLESS_BACKENDS:
        env["PYOPENGL_PLATFORM"] = backend
    else:
        env.pop("PYOPENGL_PLATFORM", None)
    return env


def probe_backend(backend: str) -> str | None:
    """Try to create a GL context with ``backend`` in a fresh Python process.

    Returns
    -------
    str or None
        None if it works, else a short reason.
    """
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE_CODE], capture_output=True,
                              text=True, timeout=_PROBE_TIMEOUT_S,
                              env=backend_environment(backend), check=False)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return _shorten(f"probe did not finish: {exc}")
    if proc.returncode == 0:
        return None
    return _failure_reason(backend, proc.stderr)


def _failure_reason(backend: str, stderr: str) -> str:
    """Missing library if that is the cause (the traceback hides it), else the last line."""
    library = _LIBRARY.get(backend)
    if library is not None and ctypes.util.find_library(library) is None:
        return f"lib{library} not found"
    lines = [line.strip() for line in stderr.splitlines() if line.strip()]
    return _shorten(lines[-1] if lines else "no error output")


def _shorten(text: str) -> str:
    text = " ".join(text.split())
    return text if len(text) <= _REASON_CHARS else text[: _REASON_CHARS - 3] + "..."


def active_backend() -> str:
    """The backend the imported ``mujoco`` actually uses (``MUJOCO_GL`` may have changed since).

    Read from the module of ``mujoco.GLContext`` (``mujoco.egl``, ``mujoco.osmesa``,
    ``mujoco.glfw``); the ``MUJOCO_GL`` value if rendering is disabled or its backend
    failed to import.
    """
    import mujoco

    context_cls = getattr(mujoco, "GLContext", None)
    module = getattr(context_cls, "__module__", "") or ""
    name = module.rsplit(".", 1)[-1]
    return name if module.startswith("mujoco.") and name != "gl_context" else requested_backend()


def _probe_in_process() -> str | None:
    """Render one tiny frame with the backend ``mujoco`` was imported with."""
    import warnings

    import mujoco

    try:
        # A whole Renderer, not just a GLContext: GLFW without a display "creates" a
        # context with only a warning, and the failure surfaces in mjr_makeContext.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            renderer = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16)
        renderer.render()
        renderer.close()
    except Exception as exc:  # backends raise ImportError, RuntimeError, FatalError, ...
        return _shorten(f"{type(exc).__name__}: {exc}")
    return None


def _mujoco_imported() -> bool:
    return "mujoco" in sys.modules


def gl_error_message(failures: Mapping[str, str], working: str | None = None) -> str:
    """One line: what failed, and either the backend to rerun with or what to install.

    Parameters
    ----------
    failures
        Backend -> reason, for each backend that was tried and failed.
    working
        A backend that works in a fresh process but cannot be switched to in this one.
    """
    tried = "; ".join(f"MUJOCO_GL={name} failed ({why})" for name, why in failures.items())
    if working is not None:
        return (f"cannot render: {tried}. MUJOCO_GL={working} works on this machine, but "
                f"mujoco fixes its backend when first imported: rerun with "
                f"MUJOCO_GL={working} set in the environment (or import infantroll before "
                f"mujoco, which picks EGL when there is no display)")
    return (f"cannot render headless: {tried}. Install EGL (Debian/Ubuntu: apt-get install "
            f"{DEBIAN_PACKAGES['egl']}) and set MUJOCO_GL=egl, or OSMesa (apt-get install "
            f"{DEBIAN_PACKAGES['osmesa']}) and set MUJOCO_GL=osmesa")


def _check_in_process() -> str:
    active = active_backend()
    failure = _probe_in_process()
    if failure is None:
        return active
    others = {b: probe_backend(b) for b in HEADLESS_BACKENDS if b != active}
    working = next((b for b, why in others.items() if why is None), None)
    failures = {active: failure} | {b: why for b, why in others.items() if why}
    raise RenderError(gl_error_message(failures, working))


def _candidates(requested: str) -> list[str]:
    return [requested] + [b for b in HEADLESS_BACKENDS if b != requested]


@functools.cache
def check_gl() -> str:
    """Make sure frames can be rendered and return the OpenGL backend in use.

    The result is cached per process (the backend cannot change once chosen); call
    ``check_gl.cache_clear()`` to check again.

    Returns
    -------
    str
        ``"egl"``, ``"osmesa"`` or ``"glfw"`` (a desktop with a display).

    Raises
    ------
    RenderError
        No backend works, or only one that this process can no longer switch to.
    """
    if _mujoco_imported():
        return _check_in_process()
    requested = requested_backend()
    failures: dict[str, str] = {}
    for backend in _candidates(requested):
        failure = probe_backend(backend)
        if failure is None:
            if backend != requested:
                _log.warning("MUJOCO_GL=%s cannot render (%s); falling back to MUJOCO_GL=%s",
                             requested, failures[requested], backend)
                os.environ.update(backend_environment(backend))
            return backend
        failures[backend] = failure
    raise RenderError(gl_error_message(failures))
