"""infantroll: a simulated infant learns to roll over, measured like infant-motor studies.

Importing the package registers the Gymnasium environment ``infantroll/Roll-v0``.
"""

import os as _os

# MuJoCo picks its OpenGL backend when it is first imported; on a machine without a
# display only offscreen EGL (or OSMesa) can work, so default to EGL there. A value the
# user set is never overridden.
if not _os.environ.get("DISPLAY"):
    _os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as _gym  # noqa: E402

__version__ = "0.1.0"

if "infantroll/Roll-v0" not in _gym.registry:
    _gym.register(id="infantroll/Roll-v0", entry_point="infantroll.env.roll:RollEnv")
