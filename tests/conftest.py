import os

# Rendering tests need an offscreen GL backend, chosen when mujoco is first imported.
os.environ.setdefault("MUJOCO_GL", "egl")
