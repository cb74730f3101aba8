"""sag: Search-Approach-Grasp on a quadruped manipulator, kinematically-decoupled impedance."""

import os as _os

# MuJoCo picks its OpenGL backend when it is first imported: headless EGL unless the user chose.
_os.environ.setdefault("MUJOCO_GL", "egl")
# Single-threaded BLAS: our matrices are tiny (threads only cost), and with OpenBLAS's thread
# pool competing with the renderer's threads on 2 cores, identical mission runs were measured
# to diverge (from the first ground-force QP on); with one thread they are bit-identical.
# Must be set before numpy is first imported, which importing sag_app first ensures.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
_os.environ.setdefault("OMP_NUM_THREADS", "1")

__version__ = "0.1.0"

from sag_app._proxsuite import select_portable_build as _select_portable_build  # noqa: E402

# before anything else imports proxsuite: its AVX builds round depending on the heap layout
_select_portable_build()
