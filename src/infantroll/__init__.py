"""infantroll: a simulated infant learns to roll over, measured like infant-motor studies.

Importing the package registers the Gymnasium environments ``infantroll/Roll-v0`` (the
paper's supine-to-prone roll), ``infantroll/RollProne-v0`` (the roll from prone),
``infantroll/HeadLift-v0`` (prone head lift) and ``infantroll/Sit-v0`` (unsupported
sitting): one body, observation and action space (docs/tasks.md, :data:`ENV_KWARGS`).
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

#: Each registered id's RollConfig settings (the rest at their defaults): a milestone
#: task's start, its hold and an episode long enough for it (docs/tasks.md).
ENV_KWARGS: dict[str, dict[str, object]] = {
    "infantroll/Roll-v0": {},
    "infantroll/RollProne-v0": {"start": "prone"},
    "infantroll/HeadLift-v0": {"task": "head_lift", "start": "prone", "hold_s": 1.0,
                               "max_steps": 500},
    "infantroll/Sit-v0": {"task": "sit", "start": "seated", "hold_s": 10.0,
                          "max_steps": 1200},
}
for _env_id, _kwargs in ENV_KWARGS.items():
    if _env_id not in _gym.registry:
        _gym.register(id=_env_id, entry_point="infantroll.env.roll:RollEnv", kwargs=_kwargs)
