import os

# MuJoCo reads MUJOCO_GL when first imported: headless EGL for the offscreen renderer.
os.environ.setdefault("MUJOCO_GL", "egl")
