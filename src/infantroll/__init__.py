"""infantroll: a simulated infant learns to roll over, measured like infant-motor studies.

Importing the package registers the Gymnasium environment ``infantroll/Roll-v0``.
"""

import ctypes.util as _ctypes_util
import os as _os

# MuJoCo picks its OpenGL backend when it is first imported. Without a display only
# offscreen EGL or OSMesa can work, and naming a backend whose library is missing makes
# `import mujoco` itself fail, so pick one that is installed, or disable rendering (which
# then fails with a message saying what to install). A value the user set always wins.
if not _os.environ.get("DISPLAY") and "MUJOCO_GL" not in _os.environ:
    if _ctypes_util.find_library("EGL"):
        _os.environ["MUJOCO_GL"] = "egl"
    elif _ctypes_util.find_library("OSMesa"):
        _os.environ["MUJOCO_GL"] = "osmesa"
    else:
        _os.environ["MUJOCO_GL"] = "disable"

from importlib import metadata as _metadata  # noqa: E402

import gymnasium as _gym  # noqa: E402

try:  # pyproject.toml holds the version; an installed package's metadata carries it
    __version__ = _metadata.version("infantroll")
except _metadata.PackageNotFoundError:  # run from a source tree without installing
    __version__ = "unknown"

if "infantroll/Roll-v0" not in _gym.registry:
    _gym.register(id="infantroll/Roll-v0", entry_point="infantroll.env.roll:RollEnv")
