"""sag: Search-Approach-Grasp on a quadruped manipulator, kinematically-decoupled impedance."""

import os as _os

# MuJoCo picks its OpenGL backend when it is first imported: headless EGL unless the user chose.
_os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
