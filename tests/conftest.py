import os

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import rrl_bench  # noqa: E402,F401  (sets the GL backend before any simulator import)
