"""The MuJoCo twin of the bin task: scene description from the SDFs, MJCF, backend, cross-check.

MuJoCo picks its GL backend when `mujoco` is first imported; headless machines need EGL, so it
is the default here (import this package before `mujoco` for it to apply).
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
